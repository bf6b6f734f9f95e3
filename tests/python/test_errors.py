"""Every wrong input raises the documented exception with a message naming it."""

import numpy as np
import pytest
import suspctl

A2 = np.array([[0.0, 1.0], [0.0, 0.0]])
B2 = np.array([[0.0], [1.0]])


def test_exception_hierarchy():
    for e in (
        suspctl.DimensionError,
        suspctl.NonFiniteError,
        suspctl.InvalidInputError,
        suspctl.NotStabilisableError,
        suspctl.PoleRequestError,
    ):
        assert issubclass(e, ValueError)
    assert issubclass(suspctl.NumericalError, RuntimeError)


@pytest.mark.parametrize(
    "call,exc,name",
    [
        (lambda: suspctl.zoh(np.ones((2, 3)), B2, 0.01), suspctl.DimensionError, "A"),
        (lambda: suspctl.zoh(A2, np.ones((3, 1)), 0.01), suspctl.DimensionError, "B"),
        (lambda: suspctl.zoh(A2, B2, 0.0), suspctl.InvalidInputError, "dt"),
        (lambda: suspctl.zoh(A2, B2, float("nan")), suspctl.NonFiniteError, "dt"),
        (lambda: suspctl.zoh([[np.nan, 0], [0, 0]], B2, 0.01), suspctl.NonFiniteError, "A"),
        (lambda: suspctl.zoh(np.ones((2, 2, 2)), B2, 0.01), suspctl.DimensionError, "A"),
        (lambda: suspctl.dlqr(np.eye(2), B2, np.eye(3), 1.0), suspctl.DimensionError, "Q"),
        (lambda: suspctl.dlqr(np.eye(2), B2, np.eye(2), np.eye(2)), suspctl.DimensionError, "R"),
        (lambda: suspctl.dlqr(np.eye(2), [[0.0], [np.inf]], np.eye(2), 1.0), suspctl.NonFiniteError, "H"),
        (lambda: suspctl.dlqr(np.ones((2, 3)), B2, np.eye(2), 1.0), suspctl.DimensionError, "G"),
        (lambda: suspctl.dlqr(np.eye(2), B2, np.eye(2), -1.0), suspctl.InvalidInputError, "R"),
        (lambda: suspctl.dlqr(np.eye(2), B2, [[1.0, 2.0], [0.0, 1.0]], 1.0), suspctl.InvalidInputError, "Q"),
        (
            lambda: suspctl.dlqr(np.diag([2.0, 0.5]), [[0.0], [1.0]], np.eye(2), 1.0),
            suspctl.NotStabilisableError,
            "stabilisable",
        ),
        (lambda: suspctl.lyap(np.eye(2), np.eye(3)), suspctl.DimensionError, "Q"),
        (lambda: suspctl.lyap(A2, np.eye(2)), suspctl.NumericalError, "lyap"),
        (lambda: suspctl.dlyap(np.eye(2), np.eye(2)), suspctl.NumericalError, "dlyap"),
        (lambda: suspctl.dlyap([[np.nan]], [[1.0]]), suspctl.NonFiniteError, "A"),
        (lambda: suspctl.place(A2, B2, [-1.0, -1.0]), suspctl.PoleRequestError, "repeated"),
        (lambda: suspctl.place(A2, B2, [-1.0 + 1j, -2.0]), suspctl.PoleRequestError, "conjugate"),
        (lambda: suspctl.place(A2, B2, [-1.0]), suspctl.PoleRequestError, "poles"),
        (lambda: suspctl.place(A2, np.ones((2, 2)), [-1.0, -2.0]), suspctl.DimensionError, "B"),
        (lambda: suspctl.place(A2, [[1.0], [0.0]], [-1.0, -2.0]), suspctl.PoleRequestError, "controllable"),
        (lambda: suspctl.place(A2, B2, [np.nan, -2.0]), suspctl.NonFiniteError, "poles"),
        (lambda: suspctl.QuarterCar4(body_mass=-1.0), suspctl.InvalidInputError, "body_mass"),
        (lambda: suspctl.QuarterCar2(sample_time=float("nan")), suspctl.NonFiniteError, "sample_time"),
        (lambda: suspctl.QuarterCar4(f_min=4000.0), suspctl.InvalidInputError, "f_min"),
        (lambda: suspctl.damper_coefficient(np.nan, 0.0, 0.1, 14345, 800, 3000), suspctl.NonFiniteError, "u"),
        (lambda: suspctl.damper_coefficient(0.0, 0.0, np.inf, 14345, 800, 3000), suspctl.NonFiniteError, "rate"),
        (lambda: suspctl.damper_coefficient(0.0, 0.0, 0.1, 14345, 3000, 800), suspctl.InvalidInputError, "f_min"),
        (
            lambda: suspctl.damper_coefficient(0.0, 0.0, 0.1, -5.0, 800, 3000),
            suspctl.InvalidInputError,
            "spring_stiffness",
        ),
        (
            lambda: suspctl.simulate(suspctl.QuarterCar2(), suspctl.Passive(1500.0), [0.0, 0.0, 0.0], 10),
            suspctl.DimensionError,
            "x0",
        ),
        (
            lambda: suspctl.simulate(suspctl.QuarterCar2(), suspctl.Passive(1500.0), [np.nan, 0.0], 10),
            suspctl.NonFiniteError,
            "x0",
        ),
        (
            lambda: suspctl.simulate(suspctl.QuarterCar2(), suspctl.Passive(1500.0), [0.0, 0.0], 0),
            suspctl.InvalidInputError,
            "steps",
        ),
        (
            lambda: suspctl.simulate(suspctl.QuarterCar2(), suspctl.Passive(1500.0), [0.0, 0.0], 10, mode="hybrid"),
            suspctl.InvalidInputError,
            "mode",
        ),
        (
            lambda: suspctl.simulate(suspctl.QuarterCar2(), suspctl.Passive(100.0), [0.0, 0.0], 10, mode="semiactive"),
            suspctl.InvalidInputError,
            "passive",
        ),
        (
            lambda: suspctl.simulate(suspctl.QuarterCar2(), suspctl.ClippedLqr([[1.0, 2.0, 3.0]]), [0.0, 0.0], 10),
            suspctl.DimensionError,
            "x",
        ),
        (lambda: suspctl.ClippedLqr([[np.nan, 1.0]]), suspctl.NonFiniteError, "K"),
        (lambda: suspctl.ClippedLqr([[1.0, 2.0], [3.0, 4.0]]), suspctl.DimensionError, "K"),
        (lambda: suspctl.Passive(-5.0), suspctl.InvalidInputError, "f (passive damping"),
        (lambda: suspctl.Passive(np.nan), suspctl.NonFiniteError, "f (passive damping"),
        (
            lambda: suspctl.design_dvsc(suspctl.QuarterCar2(), poles=[1.0 + 2j, 1.0 - 2j]),
            suspctl.PoleRequestError,
            "left half-plane",
        ),
        (
            lambda: suspctl.design_dvsc(suspctl.QuarterCar2(), poles=[0.0, -1.0], time="discrete"),
            suspctl.PoleRequestError,
            "Re < 0",
        ),
        (
            lambda: suspctl.design_ogs(suspctl.QuarterCar2(), rho=[1e9, 1e10], rho_range=(1e9, 1e10)),
            suspctl.InvalidInputError,
            "rho",
        ),
        (
            lambda: suspctl.design_ogs(suspctl.QuarterCar2(), rho=[1e9, 1e10], cover=[[0.01, 0.1]]),
            suspctl.InvalidInputError,
            "cover",
        ),
        (lambda: suspctl.design_ogs(suspctl.QuarterCar2(), m=3, rho=[1e9, 1e10]), suspctl.InvalidInputError, "rho"),
        (lambda: suspctl.design_ogs(suspctl.QuarterCar2()).to_bytes(mode="hybrid"), suspctl.InvalidInputError, "mode"),
        (lambda: suspctl.design_ogs(suspctl.QuarterCar2()).to_bytes(dtype="f16"), suspctl.InvalidInputError, "dtype"),
    ],
)
def test_bad_input_raises_named_error(call, exc, name):
    with pytest.raises(exc) as info:
        call()
    assert name in str(info.value)


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError, match="model"):
        suspctl.simulate("car", suspctl.Passive(1500.0), [0.0, 0.0], 10)
    with pytest.raises(TypeError, match="law"):
        suspctl.simulate(suspctl.QuarterCar2(), 3.0, [0.0, 0.0], 10)
    with pytest.raises(TypeError, match="A"):
        suspctl.zoh("abc", B2, 0.1)


def test_diverging_simulation_is_a_numerical_error():
    # Positive feedback on the double integrator: the state blows up to inf.
    law = suspctl.ClippedLqr([[-1e12, -1e12]])
    car = suspctl.QuarterCar2(u_max=1e300)
    with pytest.raises(suspctl.NumericalError, match="diverged"):
        suspctl.simulate(car, law, [0.01, 0.1], 100000, mode="active")


def test_huge_cover_is_refused_quickly_with_the_reason():
    # Once an unbounded 80 s search: now every admissibility test is capped at
    # moas.max_steps samples and the answer names the cover and the remedy.
    import time

    t0 = time.perf_counter()
    with pytest.raises(suspctl.InvalidInputError, match="cover") as info:
        suspctl.design_ogs(suspctl.QuarterCar4(), cover=[[10, 10, 10, 10]])
    assert time.perf_counter() - t0 < 20.0, "the bounded search should end in seconds"
    assert "smaller states" in str(info.value) or "not possible" in str(info.value)
