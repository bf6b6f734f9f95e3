"""Every public call that takes an array, given arrays of the wrong length or shape.

Each case is a valid call; the walk replaces one array argument at a time by
wrong shapes (empty, one entry short, one long, a dimension more, a scalar,
ragged) and requires a named ``Exception`` or a result, never a pyo3
``PanicException`` (a ``BaseException``, which ``except Exception`` misses)
nor an abort.
"""

import numpy as np
import pytest
import suspctl

CAR = suspctl.QuarterCar4()
CAR2 = suspctl.QuarterCar2()
A, B, C = CAR.A, CAR.B, CAR.C
G, H = suspctl.zoh(A, B, 0.001)
Q4, R1 = np.diag([1.0, 1.0, 0.01, 0.01]), np.array([[1e-6]])
OGS = suspctl.design_ogs(CAR)
DVSC = suspctl.design_dvsc(CAR)
EMPC = suspctl.design_empc(CAR2, 2)
TABLE = suspctl.load_table(OGS.to_bytes())
X4, Y2 = np.array([0.01, 0.1, 0.001, 0.1]), np.array([0.01, 0.1])
# min u^2/2 + th'F'u, |u| <= 1, over the box |th_i| <= 1.
QP = tuple(
    np.array(v, dtype=float)
    for v in ([[1.0]], [0.0], [[1.0, 0.5]], [[1.0], [-1.0]], [1.0, 1.0], [[0.0, 0.0], [0.0, 0.0]], [[-1, 1], [-1, 1]])
)
MPQP = suspctl.solve_mpqp(*QP)


def wrong_shapes(v):
    """Arrays like ``v`` but of the wrong length or shape."""
    a = np.asarray(v, dtype=complex if np.iscomplexobj(v) else float)
    out = [np.zeros(0), np.zeros((0, 0)), np.float64(1.0), np.zeros(a.shape + (2,))]
    if a.ndim >= 1:
        out += [np.zeros((a.shape[0] + 1,) + a.shape[1:]), np.zeros((max(a.shape[0] - 1, 0),) + a.shape[1:])]
        out += [[[1.0], [1.0, 2.0]]]
    if a.ndim == 2:
        out += [np.zeros((a.shape[0], a.shape[1] + 1)), np.zeros(a.shape[0] * a.shape[1])]
    return out


# (name, function, arguments): each a valid call; ndarray arguments are mutated.
CASES = [
    ("zoh", suspctl.zoh, (A, B, 0.01)),
    ("dlqr", suspctl.dlqr, (G, H, Q4, R1)),
    ("lyap", suspctl.lyap, (-np.eye(4) + 0.1 * A / np.abs(A).max(), np.eye(4))),
    ("dlyap", suspctl.dlyap, (0.5 * np.eye(4), np.eye(4))),
    ("place", suspctl.place, (CAR2.A, CAR2.B, np.array([-2.0, -3.0]))),
    ("ctrb", suspctl.ctrb, (A, B)),
    ("obsv", suspctl.obsv, (A, C)),
    ("is_controllable", suspctl.is_controllable, (A, B)),
    ("is_observable", suspctl.is_observable, (A, C)),
    ("is_stabilisable", suspctl.is_stabilisable, (A, B, False)),
    ("ClippedLqr", suspctl.ClippedLqr, (np.ones((1, 4)),)),
    ("ClippedLqr.design", suspctl.ClippedLqr.design, (CAR, Q4, R1)),
    ("simulate x0", lambda x0: suspctl.simulate(CAR, suspctl.Passive(1500.0), x0, 20), (X4,)),
    ("simulate road", lambda r: suspctl.simulate(CAR, suspctl.Passive(1500.0), X4, 20, road=r), (np.zeros(21),)),
    ("simulate_table", lambda x0: suspctl.simulate_table(CAR, TABLE, x0, 20), (X4,)),
    ("design_ogs Q", lambda q: suspctl.design_ogs(CAR, Q=q), (Q4,)),
    ("design_dvsc poles", lambda p: suspctl.design_dvsc(CAR, poles=p), (np.array(DVSC.poles[0]),)),
    ("design_empc Q", lambda q: suspctl.design_empc(CAR2, 2, Q=q), (np.diag([1.0, 0.01]),)),
    ("design_empc state_box", lambda s: suspctl.design_empc(CAR2, 2, state_box=s), (np.array([0.1, 1.0]),)),
    ("solve_mpqp", suspctl.solve_mpqp, QP),
    ("MpqpSolution.evaluate", MPQP.evaluate, (np.zeros(2),)),
    ("OgsController.evaluate", OGS.evaluate, (X4,)),
    ("DvscController.evaluate", DVSC.evaluate, (X4,)),
    ("EmpcController.evaluate", EMPC.evaluate, (np.zeros(2),)),
    ("to_bytes W", lambda w: OGS.to_bytes(W=w), (np.eye(4),)),
    ("to_bytes V", lambda v: OGS.to_bytes(V=v), (np.eye(2),)),
    ("TableController.step", TABLE.step, (Y2,)),
    ("TableController.run", TABLE.run, (np.zeros((5, 2)),)),
    ("TableController.evaluate", TABLE.evaluate, (X4,)),
    ("TableController.reset", TABLE.reset, (X4,)),
    ("TableController.latency", lambda x: TABLE.latency(x, repeats=1), (np.zeros((3, 4)),)),
    ("wk_weighting", suspctl.wk_weighting, (np.array([1.0, 5.0]),)),
    ("frequency_response", lambda f: suspctl.frequency_response(CAR, suspctl.Passive(1500.0), f), (np.array([1.0]),)),
]


def mutations():
    for name, fn, args in CASES:
        for i, a in enumerate(args):
            if isinstance(a, np.ndarray):
                for j, bad in enumerate(wrong_shapes(a)):
                    yield pytest.param(fn, args[:i] + (bad,) + args[i + 1 :], id=f"{name}-arg{i}-{j}")


@pytest.mark.parametrize("name,fn,args", CASES, ids=[c[0] for c in CASES])
def test_the_valid_call_works(name, fn, args):
    fn(*args)


@pytest.mark.parametrize("fn,args", list(mutations()))
def test_a_wrong_shape_is_a_named_error_never_a_panic(fn, args):
    try:
        fn(*args)
    except BaseException as e:  # noqa: BLE001 - a PanicException is what this looks for
        assert isinstance(e, Exception), f"{type(e).__name__}: {e}"
        assert str(e), f"{type(e).__name__} without a message"
