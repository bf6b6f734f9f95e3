"""OGS regions checked independently with scipy's LP solver and by simulation."""

import numpy as np
import pytest
import suspctl
from scipy.optimize import linprog

MODELS = {"order2": suspctl.QuarterCar2(), "order4": suspctl.QuarterCar4()}


@pytest.fixture(scope="module", params=list(MODELS))
def case(request):
    model = MODELS[request.param]
    return model, suspctl.design_ogs(model)


def loop(model, k):
    G, H = model.discretize()
    return G - H @ k[None, :]


def lp_max(c, A, b, A_eq=None, b_eq=None):
    r = linprog(-c, A_ub=A, b_ub=b, A_eq=A_eq, b_eq=b_eq, bounds=[(None, None)] * len(c), method="highs")
    assert r.status == 0, r.message
    return -r.fun, r.x


def test_regions_are_invariant(case):
    model, ogs = case
    for (A, b), k in zip(ogs.regions, ogs.gains):
        Acl = loop(model, k)
        for j in range(len(b)):
            v, _ = lp_max(A[j] @ Acl, A, np.asarray(b))
            assert v <= b[j] + 1e-7, f"facet {j} not invariant: {v} > {b[j]}"


def chebyshev_centre(A, b):
    n = A.shape[1]
    c = np.zeros(n + 1)
    c[-1] = 1
    Ar = np.hstack([A, np.linalg.norm(A, axis=1)[:, None]])
    r, z = lp_max(c, Ar, b)
    assert r > 0
    return z[:n]


def sample(A, b, rng, count):
    """Points inside or on the polytope: random rays from the Chebyshev centre."""
    c = chebyshev_centre(A, b)
    d = rng.standard_normal((count, A.shape[1]))
    ad = d @ A.T
    slack = b - A @ c
    with np.errstate(divide="ignore"):
        t = np.where(ad > 0, slack / ad, np.inf).min(axis=1)
    frac = rng.uniform(0, 1, count)
    frac[: count // 10] = 1.0  # a tenth exactly on the boundary
    return c + (t * frac)[:, None] * d


def max_force(model, k, X, steps=500):
    Acl = loop(model, k)
    worst = np.zeros(len(X))
    x = X.T.copy()
    for _ in range(steps):
        worst = np.maximum(worst, np.abs(k @ x))
        x = Acl @ x
    return worst


def test_regions_are_admissible(case):
    model, ogs = case
    rng = np.random.default_rng(7)
    for (A, b), k in zip(ogs.regions, ogs.gains):
        X = sample(A, np.asarray(b), rng, 2000)
        assert np.all(A @ X.T <= np.asarray(b)[:, None] + 1e-9)
        assert max_force(model, k, X).max() <= 3000.0 * (1 + 1e-6)


def test_regions_are_maximal(case):
    # The centre of every facet, pushed 0.1 % outward, violates u_max at some step.
    model, ogs = case
    for (A, b), k in zip(ogs.regions, ogs.gains):
        b = np.asarray(b)
        n = A.shape[1]
        for j in range(len(b)):
            others = [i for i in range(len(b)) if i != j]
            c = np.zeros(n + 1)
            c[-1] = 1
            Ar = np.hstack([A[others], np.ones((len(others), 1))])
            _, z = lp_max(c, Ar, b[others], A_eq=np.hstack([A[j], [0.0]])[None, :], b_eq=[b[j]])
            x_out = z[:n] * 1.001
            assert A[j] @ x_out > b[j]
            assert max_force(model, k, x_out[None, :])[0] > 3000.0, f"facet {j} is not tight"


def test_paper_runs_start_in_region_1_and_switch(case):
    model, ogs = case
    assert ogs.evaluate(model.x0)[1] == 1
    for mode in ("active", "semiactive"):
        sim = suspctl.simulate(model, ogs, model.x0, 400, mode=mode)
        assert sim.region[0] == 1 and sim.region.max() > 1, sim.region
        if mode == "active":
            # Invariant regions: the active loop never leaves them nor saturates.
            assert np.all(sim.region >= 1)
            assert np.all(np.abs(sim.u_target) <= 3000.0 * (1 + 1e-9))
        else:
            assert np.all((sim.f >= 800) & (sim.f <= 3000))


def test_gain_norms_grow_geometrically(case):
    # eq. (9) with exponent 1/(m-1): log ||k_i|| evenly spaced.
    _, ogs = case
    logs = np.log(np.linalg.norm(ogs.gains, axis=1))
    assert np.allclose(np.diff(logs), (logs[-1] - logs[0]) / (len(logs) - 1), rtol=1e-6, atol=1e-9)
    # And each gain is the LQR gain of its weight (python-control).
    import control

    model = _model_of(ogs)
    G, H = model.discretize()
    Q = np.diag([1, 0.01]) if model.order == 2 else np.diag([1, 1, 0.01, 0.01])
    for rho, k in zip(ogs.rhos, ogs.gains):
        K, _, _ = control.dlqr(G, H, rho * Q, 1.0)
        assert np.allclose(K.ravel(), k, rtol=1e-8)


def _model_of(ogs):
    return MODELS["order2"] if ogs.gains.shape[1] == 2 else MODELS["order4"]


def test_outside_every_region_is_flagged():
    model = MODELS["order2"]
    ogs = suspctl.design_ogs(model)
    far = [1.0, 10.0]
    u, region = ogs.evaluate(far)
    assert region == 0
    assert u == pytest.approx(-np.sign(ogs.gains[0] @ far) * 3000.0)


def test_explicit_rhos_and_errors():
    model = MODELS["order2"]
    ogs = suspctl.design_ogs(model, rho=[1e9, 1e10, 1e11])
    assert ogs.rhos == [1e9, 1e10, 1e11] and ogs.report["regions"] == 3
    # Two weights are two weights (once read as a range when m != 2).
    assert suspctl.design_ogs(model, rho=[1e9, 1e11]).rhos == [1e9, 1e11]
    # A range spaces the weights between by eq. (9): gain norms in geometric progression.
    ranged = suspctl.design_ogs(model, m=4, rho_range=(1e9, 1e11))
    norms = np.linalg.norm(ranged.gains, axis=1)
    assert ranged.rhos[0] == 1e9 and ranged.rhos[-1] == 1e11
    assert np.allclose(norms[1:] / norms[:-1], (norms[-1] / norms[0]) ** (1 / 3), rtol=1e-6)
    with pytest.raises(suspctl.InvalidInputError, match="rho"):
        suspctl.design_ogs(model, rho=[1e10, 1e9, 1e11])
    with pytest.raises(suspctl.DimensionError, match="Q"):
        suspctl.design_ogs(model, Q=np.eye(3))
    with pytest.raises(suspctl.InvalidInputError, match="last_cover"):
        suspctl.design_ogs(model, last_cover=[[0.02, 0.2]])
    with pytest.raises(suspctl.InvalidInputError, match="cover"):
        suspctl.design_ogs(model, cover=[[0.01, 0.1, 0.0]])


def test_state_constraints_shrink_the_regions():
    model = MODELS["order2"]
    S = np.array([[1.0, 0.0], [-1.0, 0.0]])
    s = np.array([0.005, 0.005])
    ogs = suspctl.design_ogs(model, rho=[1e10, 1e11], state_constraints=(S, s))
    for A, b in ogs.regions:
        for x1 in (0.0051, -0.0051):
            assert not np.all(A @ np.array([x1, 0.0]) <= np.asarray(b))
