"""c2d, dlqr, lyap, dlyap and place against python-control and scipy, plus residuals."""

import control
import mpmath
import numpy as np
import pytest
import scipy.linalg as sla
import suspctl
from reference import RTOL, agree, dare_errors, dlyap_error, lyap_error, rel, riccati_residual
from scipy.optimize import linear_sum_assignment
from scipy.signal import cont2discrete
from systems import cases, system

DT = 0.01


def paper_models():
    return [suspctl.QuarterCar4(), suspctl.QuarterCar2()]


CASES = cases(60)


@pytest.mark.parametrize("seed,n,kind", CASES)
def test_c2d_matches_scipy(seed, n, kind):
    A, B, _ = system(seed, n, kind)
    G, H = suspctl.zoh(A, B, DT)
    Gs, Hs, *_ = cont2discrete((A, B, np.eye(n), np.zeros((n, 1))), DT, method="zoh")
    assert rel(G, Gs) < RTOL and rel(H, Hs) < RTOL
    # Identity: G = expm(A dt) independently of the augmented form.
    assert rel(G, sla.expm(A * DT)) < RTOL


@pytest.mark.parametrize("model", paper_models(), ids=["order4", "order2"])
def test_c2d_paper_models(model):
    G, H = suspctl.zoh(model.A, model.B, 0.01)
    Gc = control.c2d(control.ss(model.A, model.B, np.eye(model.order), 0), 0.01, method="zoh")
    assert rel(G, Gc.A) < RTOL and rel(H, Gc.B) < RTOL


def lqr_weights(n, seed):
    rng = np.random.default_rng(seed)
    L = rng.standard_normal((n, n))
    return L @ L.T + 0.1 * np.eye(n), np.array([[rng.uniform(0.1, 10.0)]])


def dlqr_agrees(G, H, Q, R, K, S, Kc, Sc):
    """(S agrees, K agrees) with the reference, each within RTOL plus the reference's forward-error estimate."""
    eS, eK = dare_errors(G, H, Q, R, Sc)
    return agree(S, Sc, eS), agree(K, Kc, eK)


def seeded_dlqr(seed, n, kind):
    A, B, _ = system(seed, n, kind)
    G, H = suspctl.zoh(A, B, 0.05)
    Q, R = lqr_weights(n, seed)
    return G, H, Q, R


@pytest.mark.parametrize("seed,n,kind", CASES)
def test_dlqr_matches_python_control(seed, n, kind):
    G, H, Q, R = seeded_dlqr(seed, n, kind)
    K, S, E = suspctl.dlqr(G, H, Q, R)
    Kc, Sc, Ec = control.dlqr(G, H, Q, R)
    assert dlqr_agrees(G, H, Q, R, K, S, Kc, Sc) == (True, True)
    # Relative residual, and no worse than scipy's own solution's (up to 10x rounding noise).
    res = np.linalg.norm(riccati_residual(G, H, Q, R, S))
    res_scipy = np.linalg.norm(riccati_residual(G, H, Q, R, sla.solve_discrete_are(G, H, Q, R)))
    assert res < 1e-9 * np.linalg.norm(S) and res <= 10 * res_scipy + 1e-14 * np.linalg.norm(S)
    assert np.allclose(np.sort_complex(E), np.sort_complex(np.linalg.eigvals(G - H @ K)), atol=1e-12)
    assert np.all(np.abs(E) < 1)


@pytest.mark.parametrize("seed,n,kind", CASES)
def test_dlqr_comparison_still_rejects_a_gain_off_by_1e6(seed, n, kind):
    # The conditioning allowance must not swallow a real error, ill-conditioned cases included.
    G, H, Q, R = seeded_dlqr(seed, n, kind)
    K, S, _ = suspctl.dlqr(G, H, Q, R)
    Kc, Sc, _ = control.dlqr(G, H, Q, R)
    rng = np.random.default_rng(seed)

    def off(X):
        d = rng.standard_normal(X.shape)
        return X + 1e-6 * np.linalg.norm(X) * d / np.linalg.norm(d)

    assert dlqr_agrees(G, H, Q, R, off(K), S, Kc, Sc) == (True, False)
    assert dlqr_agrees(G, H, Q, R, K, off(S), Kc, Sc) == (False, True)


def test_dlqr_ill_conditioned_case_of_issue_25():
    # Unstable, cond(S) = 1.9e6: python-control's S is off by ~4e-9 relative (its Newton
    # correction), dlqr's by ~6e-11, so a fixed 1e-9 fails on the reference, not on dlqr.
    G, H, Q, R = seeded_dlqr(1047, 6, "unstable")
    K, S, _ = suspctl.dlqr(G, H, Q, R)
    Kc, Sc, _ = control.dlqr(G, H, Q, R)
    assert np.linalg.cond(S) > 1e6
    assert dare_errors(G, H, Q, R, S)[0] <= dare_errors(G, H, Q, R, Sc)[0]
    assert dlqr_agrees(G, H, Q, R, K, S, Kc, Sc) == (True, True)


@pytest.mark.parametrize("model", paper_models(), ids=["order4", "order2"])
def test_dlqr_paper_models(model):
    G, H = model.discretize()
    Q = 1e11 * np.diag([1, 1, 0.01, 0.01][: model.order] if model.order == 4 else [1, 0.01])
    K, S, _ = suspctl.dlqr(G, H, Q, 1.0)
    Ss = sla.solve_discrete_are(G, H, Q, np.array([[1.0]]))
    Kc, Sc, _ = control.dlqr(G, H, Q, 1.0)
    R = np.eye(1)
    assert agree(S, Ss, dare_errors(G, H, Q, R, Ss)[0])
    assert dlqr_agrees(G, H, Q, R, K, S, Kc, Sc) == (True, True)
    assert np.linalg.norm(riccati_residual(G, H, Q, np.eye(1), S)) < 1e-10 * np.linalg.norm(S)


@pytest.mark.parametrize("model", paper_models(), ids=["order4", "order2"])
@pytest.mark.parametrize("ratio", [1e12, 1e17, 1e20, 1e23])
def test_dlqr_when_q_dwarfs_r_is_as_accurate_as_scipy(model, ratio):
    # The doubling alone lost digits here (relative residual 1.6e-6 at Q / R = 1e23 on
    # the 2nd-order car, where scipy's Schur method keeps 1e-15); Newton steps restore them.
    G, H = model.discretize()
    Q = ratio * 1e-8 * np.diag([1, 1, 0.01, 0.01][: model.order] if model.order == 4 else [1, 0.01])
    R = np.array([[1e-8]])
    K, S, _ = suspctl.dlqr(G, H, Q, R)
    Ss = sla.solve_discrete_are(G, H, Q, R)
    terms = np.linalg.norm(G) ** 2 * np.linalg.norm(S) + np.linalg.norm(S) + np.linalg.norm(Q)
    res = np.linalg.norm(riccati_residual(G, H, Q, R, S))
    res_scipy = np.linalg.norm(riccati_residual(G, H, Q, R, Ss))
    assert res <= 10 * res_scipy + 1e-14 * terms, (res / terms, res_scipy / terms)
    assert agree(S, Ss, dare_errors(G, H, Q, R, Ss)[0])


def test_ogs_at_a_tiny_force_weight_designs_each_gain_as_python_control_does():
    # Its rho_1 search reaches Q / R = 1e23, where the DARE needs its Newton refinement.
    car = suspctl.QuarterCar2()
    ogs = suspctl.design_ogs(car, m=3, R=1e-8)
    G, H = car.discretize()
    for rho, k in zip(ogs.rhos, ogs.gains):
        Kc, _, _ = control.dlqr(G, H, rho * np.diag([1, 0.01]), 1e-8)
        assert rel(k[None, :], Kc) < 1e-8, rho


def scalar_dlqr_closed_form():
    # a = b = 1: S = (q + sqrt(q^2 + 4 q r)) / 2.
    q, r = 2.0, 3.0
    _, S, _ = suspctl.dlqr([[1.0]], [[1.0]], [[q]], r)
    assert abs(S[0, 0] - (q + np.sqrt(q * q + 4 * q * r)) / 2) < 1e-12


def test_scalar_dlqr_closed_form():
    scalar_dlqr_closed_form()


def lyap_solvable(lam, discrete):
    lam = np.asarray(lam)
    if discrete:
        return np.min(np.abs(1 - np.outer(lam, lam))) > 1e-6
    return np.min(np.abs(lam[:, None] + lam[None, :])) > 1e-6


@pytest.mark.parametrize("seed,n,kind", CASES)
def test_lyap_matches_scipy(seed, n, kind):
    A, _, lam = system(seed, n, kind)
    Q, _ = lqr_weights(n, seed)
    if not lyap_solvable(lam, False):
        # Marginal systems: lambda_i + lambda_j = 0, no unique solution.
        with pytest.raises(suspctl.NumericalError, match="lyap"):
            suspctl.lyap(A, Q)
        return
    X = suspctl.lyap(A, Q)
    for ref in (sla.solve_continuous_lyapunov(A, -Q), control.lyap(A, Q)):
        assert agree(X, ref, lyap_error(A, Q, ref))
    assert np.linalg.norm(A @ X + X @ A.T + Q) < 1e-10 * np.linalg.norm(X) * np.linalg.norm(A)


@pytest.mark.parametrize("seed,n,kind", CASES)
def test_dlyap_matches_scipy(seed, n, kind):
    A, B, lam = system(seed, n, kind)
    G, _ = suspctl.zoh(A, B, 0.05)
    Q, _ = lqr_weights(n, seed)
    if not lyap_solvable(np.exp(np.asarray(lam) * 0.05), True):
        with pytest.raises(suspctl.NumericalError, match="dlyap"):
            suspctl.dlyap(G, Q)
        return
    X = suspctl.dlyap(G, Q)
    for ref in (sla.solve_discrete_lyapunov(G, Q), control.dlyap(G, Q)):
        assert agree(X, ref, dlyap_error(G, Q, ref))
    assert np.linalg.norm(G @ X @ G.T - X + Q) < 1e-10 * np.linalg.norm(X)


def test_lyap_paper_model_identity():
    # dVSC-style: a stable closed loop of the paper's 2nd-order model.
    car = suspctl.QuarterCar2()
    K = suspctl.place(car.A, car.B, [-7.8224 + 7.8224j, -7.8224 - 7.8224j])
    Acl = car.A - car.B @ K
    X = suspctl.lyap(Acl.T, np.eye(2))
    assert rel(X, control.lyap(Acl.T, np.eye(2))) < RTOL


def pole_error(A, B, K, poles):
    got = list(np.linalg.eigvals(A - B @ K))
    err = 0.0
    for p in poles:
        i = int(np.argmin([abs(g - p) for g in got]))
        err = max(err, abs(got.pop(i) - p) / max(abs(p), 1.0))
    return err


def measurement_floor(Acl, poles):
    """First-order bound on the error of computed eigenvalues of Acl:
    eps * ||Acl|| * max eigenvalue condition number (1 / |w' v|, unit vectors),
    in the units of pole_error."""
    w, vl, vr = sla.eig(Acl, left=True, right=True)
    kappa = max(1 / abs(vl[:, i].conj() @ vr[:, i]) for i in range(len(w)))
    return np.finfo(float).eps * np.linalg.norm(Acl, 2) * kappa / max(1.0, min(abs(np.asarray(poles))))


def random_poles(rng, n):
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and rng.random() < 0.5:
            re, im = -rng.uniform(0.5, 10), rng.uniform(0.5, 10)
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(-rng.uniform(0.5, 10), 0))
    return np.array(poles)


@pytest.mark.parametrize("seed,n,kind", CASES)
def test_place_at_least_as_accurate_as_python_control(seed, n, kind):
    A, B, _ = system(seed, n, kind)
    poles = random_poles(np.random.default_rng(seed + 7), n)
    K = suspctl.place(A, B, poles)
    Kc = control.place(A, B, poles)
    ours, theirs = pole_error(A, B, K, poles), pole_error(A, B, Kc, poles)
    # At least as accurate, or below what a backward-stable eigensolver can resolve.
    assert ours <= max(theirs, measurement_floor(A - B @ Kc, poles)), (ours, theirs)


def true_pole_error(A, B, K, poles):
    """Largest distance of the exact eigenvalues of A - B K (K as stored, 40 digits) from the poles, relative."""
    mp = mpmath.mp.clone()
    mp.dps = 40
    e = mp.eig(
        mp.matrix(A.tolist()) - mp.matrix(B.tolist()) * mp.matrix(np.asarray(K).tolist()), left=False, right=False
    )
    got = np.array([complex(z) for z in e])
    cost = np.abs(got[:, None] - poles[None, :])
    r, c = linear_sum_assignment(cost)
    return cost[r, c].max() / max(1.0, np.abs(poles).max())


def gain_rounding_error(A, B, K, poles):
    """First-order pole error of the exact gain rounded to doubles:
    eps * ||B|| * ||K|| * max eigenvalue condition number of A - B K, in the units of true_pole_error."""
    w, vl, vr = sla.eig(A - B @ K, left=True, right=True)
    kappa = max(1 / abs(vl[:, i].conj() @ vr[:, i]) for i in range(len(w)))
    return np.finfo(float).eps * np.linalg.norm(B) * np.linalg.norm(K) * kappa / max(1.0, np.abs(poles).max())


def random_place_problems(seed):
    """(A, B, poles) of the random-systems tests: six (A, B) of each order 2-8, each with stable and unstable poles."""
    rng = np.random.default_rng(seed)
    for n in range(2, 9):
        for _ in range(6):
            A, B = rng.standard_normal((n, n)), rng.standard_normal((n, 1))
            for unstable in (False, True):
                poles = []
                while len(poles) < n:
                    re = rng.uniform(-3, 3) if unstable else rng.uniform(-3, -0.1)
                    if n - len(poles) >= 2 and rng.random() < 0.5:
                        im = rng.uniform(0.1, 3)
                        poles += [complex(re, im), complex(re, -im)]
                    else:
                        poles.append(complex(re, 0))
                yield A, B, np.array(poles)


def place_ratio(A, B, K, poles, ours, theirs):
    """Our pole error over python-control's, which never counts below a hundredth of what
    rounding the exact gain costs on this problem (a later python-control closer than that
    to exact would be luck, not a better method to match); below 1e-13 both are exact."""
    reference = max(theirs, 0.01 * gain_rounding_error(A, B, K, poles), 1e-13)
    return max(ours, 1e-13) / reference


def assert_place_ratios(ratios):
    ratios = np.array(ratios)
    assert np.exp(np.mean(np.log(ratios))) <= 1.0, np.sort(ratios)[-5:]
    assert ratios.max() <= 5.0, np.sort(ratios)[-5:]


def test_place_as_accurate_as_python_control_on_random_systems_up_to_8_states():
    # Errors of the gain itself: the closed loop's exact eigenvalues (mpmath), so
    # the double eigensolver's own rounding does not decide.
    ratios = []
    for A, B, poles in random_place_problems(29):
        K = suspctl.place(A, B, poles)
        ours = true_pole_error(A, B, K, poles)
        theirs = true_pole_error(A, B, control.place(A, B, poles), poles)
        ratios.append(place_ratio(A, B, K, poles, ours, theirs))
    assert_place_ratios(ratios)


def exact_gain(A, B, poles):
    """The exact gain (50 digits) by Ackermann's formula, K = e_n' C^-1 p(A) with
    C = [B, A B, ..., A^(n-1) B] and p the poles' monic polynomial: no eigenvectors,
    so independent of both place methods (and stable enough at 50 digits)."""
    mp = mpmath.mp.clone()
    mp.dps = 50
    n = A.shape[0]
    Am = mp.matrix(A.tolist())
    C, v = mp.matrix(n, n), mp.matrix(B.tolist())
    for j in range(n):
        for i in range(n):
            C[i, j] = v[i]
        v = Am * v
    coeffs = [mp.mpc(1)]
    for p in poles:
        coeffs = [a - mp.mpc(p.real, p.imag) * b for a, b in zip(coeffs + [0], [0] + coeffs)]
    pA = mp.zeros(n, n)
    for c in coeffs:
        pA = pA * Am + mp.re(c) * mp.eye(n)
    e_n = mp.zeros(n, 1)
    e_n[n - 1] = 1
    return mp.lu_solve(C.T, e_n).T * pA


def first_order_pole_error(A, B, K, K_exact, poles):
    """true_pole_error to first order in K - K_exact (both exact, the difference in 50 digits):
    the largest |w' B (K - K_exact) v| / |w' v| over the eigenvectors of the exact closed loop."""
    n = A.shape[0]
    K = np.asarray(K, dtype=float).reshape(1, n)
    dK = -np.array([[float(K_exact[0, j] - K[0, j]) for j in range(n)]])
    Ke = np.array([[float(K_exact[0, j]) for j in range(n)]])
    _, vl, vr = sla.eig(A - B @ Ke, left=True, right=True)
    err = max(abs(vl[:, i].conj() @ B @ dK @ vr[:, i]) / abs(vl[:, i].conj() @ vr[:, i]) for i in range(n))
    return err / max(1.0, np.abs(poles).max())


@pytest.mark.parametrize("seed", [2024, 2025])
def test_place_as_accurate_as_python_control_on_fresh_random_systems(seed):
    # More seeds of the same problems and bounds at a fraction of the cost: each
    # gain's pole error to first order from the exact gain instead of 40-digit
    # eigenvalues (the two agree on these problems, whose gains are close to exact).
    ratios = []
    for A, B, poles in random_place_problems(seed):
        K = suspctl.place(A, B, poles)
        K_exact = exact_gain(A, B, poles)
        ours = first_order_pole_error(A, B, K, K_exact, poles)
        theirs = first_order_pole_error(A, B, control.place(A, B, poles), K_exact, poles)
        ratios.append(place_ratio(A, B, K, poles, ours, theirs))
    assert_place_ratios(ratios)


@pytest.mark.parametrize("model", paper_models(), ids=["order4", "order2"])
def test_place_paper_poles(model):
    poles = (
        np.array([-4.5893 + 73.7067j, -4.5893 - 73.7067j, -2.9243 + 2.2560j, -2.9243 - 2.2560j])
        if model.order == 4
        else np.array([-7.8224 + 7.8224j, -7.8224 - 7.8224j])
    )
    K = suspctl.place(model.A, model.B, poles)
    Kc = control.place(model.A, model.B, poles)
    floor = measurement_floor(model.A - model.B @ Kc, poles)
    assert pole_error(model.A, model.B, K, poles) <= max(pole_error(model.A, model.B, Kc, poles), floor)
    assert rel(K, Kc) < 1e-9


def test_controllability_observability():
    car = suspctl.QuarterCar4()
    assert suspctl.is_controllable(car.A, car.B)
    assert suspctl.is_observable(car.A, car.C)
    assert np.linalg.matrix_rank(suspctl.ctrb(car.A, car.B)) == 4
    assert np.allclose(suspctl.ctrb(car.A, car.B), control.ctrb(car.A, car.B))
    assert np.allclose(suspctl.obsv(car.A, car.C), control.obsv(car.A, car.C))
    assert not suspctl.is_controllable(np.diag([1.0, 2.0]), [[1.0], [0.0]])
    assert suspctl.is_stabilisable(np.diag([2.0, 0.5]), [[1.0], [0.0]], discrete=True)
    assert not suspctl.is_stabilisable(np.diag([2.0, 0.5]), [[0.0], [1.0]], discrete=True)
