"""dVSC against an independent computation (python-control place, scipy Lyapunov)."""

import control
import numpy as np
import pytest
import scipy.linalg as sla
import suspctl

PAPER = {
    4: dict(
        poles=np.array([-4.5893 + 73.7067j, -4.5893 - 73.7067j, -2.9243 + 2.2560j, -2.9243 - 2.2560j]),
        h=1.1,
        m=10,
        R1=np.array(
            [
                [352.0693, -1.4, 0.0246, -1.6864],
                [-1.4, 11.9693, -0.0216, 4.1430],
                [0.0246, -0.0216, 0.0667, -0.0071],
                [-1.6864, 4.1430, -0.0071, 1.8548],
            ]
        ),
    ),
    2: dict(
        poles=np.array([-7.8224 + 7.8224j, -7.8224 - 7.8224j]),
        h=1.5,
        m=5,
        R1=np.array([[0.566, 0.0617], [0.0617, 0.0079]]),
    ),
}


def independent(model, time):
    """k_p, R_p, c_p computed here from the paper's data with other libraries."""
    d = PAPER[model.order]
    A, B = model.A, model.B
    G, H = (
        control.c2d(control.ss(A, B, np.eye(model.order), 0), 0.01).A,
        control.c2d(control.ss(A, B, np.eye(model.order), 0), 0.01).B,
    )
    A1 = A - B @ control.place(A, B, d["poles"])
    Q1 = -(A1.T @ d["R1"] + d["R1"] @ A1)
    if time == "discrete":
        Q1 = Q1 * 0.01
    ks, Rs, cs = [], [], []
    for p in range(d["m"]):
        lam = d["poles"] * d["h"] ** p
        if time == "continuous":
            k = control.place(A, B, lam)
            R = sla.solve_continuous_lyapunov((A - B @ k).T, -Q1)
        else:
            k = control.place(G, H, np.exp(lam * 0.01))
            R = sla.solve_discrete_lyapunov((G - H @ k).T, Q1)
        ks.append(k.ravel())
        Rs.append(R)
        cs.append(3000.0**2 / (k @ np.linalg.solve(R, k.T)).item())
    return Q1, ks, Rs, cs, G, H


@pytest.mark.parametrize("order", [2, 4])
@pytest.mark.parametrize("time", ["continuous", "discrete"])
def test_paper_dvsc_matches_independent_computation(order, time):
    model = suspctl.QuarterCar4() if order == 4 else suspctl.QuarterCar2()
    d = suspctl.design_dvsc(model, time=time)
    Q1, ks, Rs, cs, G, H = independent(model, time)
    assert np.linalg.eigvalsh(Q1).min() > 0 and np.allclose(d.q1, Q1, rtol=1e-9)
    for p in range(len(ks)):
        assert np.linalg.norm(d.gains[p] - ks[p]) <= 1e-6 * np.linalg.norm(ks[p])
        assert abs(d.levels[p] - cs[p]) <= 1e-6 * cs[p]
        assert np.linalg.norm(d.shapes[p] - Rs[p]) <= 1e-6 * np.linalg.norm(Rs[p])
    if time == "continuous":
        assert np.allclose(d.shapes[0], PAPER[order]["R1"], rtol=1e-9, atol=1e-12)
    # Nesting (22): R_{p+1}/c_{p+1} - R_p/c_p > 0, independently.
    for p in range(len(ks) - 1):
        e = np.linalg.eigvalsh(Rs[p + 1] / cs[p + 1] - Rs[p] / cs[p]).min()
        assert e > 0
        assert d.report["nesting_min_eig"][p] == pytest.approx(e, rel=1e-5)
    # Sampled spectral radii, independently.
    rho = [max(abs(np.linalg.eigvals(G - H @ k[None, :]))) for k in ks]
    assert np.allclose(d.report["sampled_spectral_radius"], rho, rtol=1e-9)


def test_sampling_flags_paper_4th_order_design():
    d = suspctl.design_dvsc(suspctl.QuarterCar4())
    rho = d.report["sampled_spectral_radius"]
    assert all(r < 1 for r in rho[:2]) and all(r > 1 for r in rho[2:])  # p >= 3 unstable sampled
    assert not any(d.report["sampled_ok"][2:])


@pytest.mark.parametrize("order", [2, 4])
def test_discrete_design_settles_within_bounds(order):
    model = suspctl.QuarterCar4() if order == 4 else suspctl.QuarterCar2()
    d = suspctl.design_dvsc(model, time="discrete")
    assert all(d.report["sampled_ok"])
    sim = suspctl.simulate(model, d, model.x0, 600, mode="active")
    assert np.all(np.abs(sim.u_target) <= 3000.0)
    assert np.abs(sim.x[-1]).max() < 1e-3 * np.abs(sim.x[0]).max()
    assert np.all(sim.region >= 1) and sim.region[-1] == len(d.levels)
    semi = suspctl.simulate(model, d, model.x0, 600, mode="semiactive")
    assert np.all((semi.f >= 800) & (semi.f <= 3000))


def test_continuous_4th_order_design_ends_in_oscillation():
    model = suspctl.QuarterCar4()
    d = suspctl.design_dvsc(model)
    sim = suspctl.simulate(model, d, model.x0, 600, mode="active")
    # Wheel hop: after 5 s the wheel still swings by more than 1 cm (x0 has 1.5 cm),
    # while the discrete-time design from the same poles has settled.
    assert np.ptp(sim.x[-100:, 0]) > 0.01
    settled = suspctl.simulate(model, suspctl.design_dvsc(model, time="discrete"), model.x0, 600, mode="active")
    assert np.ptp(settled.x[-100:, 0]) < 1e-5


def test_dvsc_errors():
    model = suspctl.QuarterCar2()
    with pytest.raises(suspctl.InvalidInputError, match="Q_1"):
        suspctl.design_dvsc(model, R1=-np.array([[0.566, 0.0617], [0.0617, 0.0079]]))
    with pytest.raises(suspctl.InvalidInputError, match="h"):
        suspctl.design_dvsc(model, h=0.9)
    with pytest.raises(suspctl.InvalidInputError, match="time"):
        suspctl.design_dvsc(model, time="hybrid")
    with pytest.raises(suspctl.DimensionError, match="R1"):
        suspctl.design_dvsc(model, R1=np.eye(3))
