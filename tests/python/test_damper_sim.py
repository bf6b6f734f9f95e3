"""Damper rule hand values through Python; simulator against closed forms and bounds."""

import numpy as np
import pytest
import scipy.linalg as sla
import suspctl

LS = 14345.0


@pytest.mark.parametrize(
    "u,d,v,expected",
    [
        (-343.45, 0.01, 0.1, 2000.0),  # 2nd order x = [0.01, 0.1]: 200 / 0.1
        (-743.45, 0.01, 0.3, 2000.0),  # 4th order x = [0.005, 0.015, -0.2, 0.1]
        (-1000.0, 0.01, 0.1, 3000.0),  # f* = 8565.5 -> f_max
        (-300.0, 0.01, -0.1, 800.0),  # f* = -1565.5 -> f_min
        (-500.0, 0.01, 0.0, 3000.0),  # zero rate -> f_max
        (-500.0, 0.01, 1e-7, 3000.0),  # below the 1e-6 m/s tolerance -> f_max
    ],
)
def test_damper_hand_values(u, d, v, expected):
    assert suspctl.damper_coefficient(u, d, v, LS, 800, 3000) == pytest.approx(expected, rel=1e-12)


def test_damper_force_identity():
    assert suspctl.damper_force(2000.0, 0.01, 0.3, LS) == pytest.approx(-743.45, rel=1e-14)


def test_model_matrices_match_paper():
    car = suspctl.QuarterCar4()
    Mw, Ms, lt = 28.58, 288.90, 155900.0
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-lt / Mw, 0, 0, 0], [0, 0, 0, 0]])
    assert np.array_equal(car.A, A)
    assert np.array_equal(car.B, np.array([[0], [0], [-1 / Mw], [1 / Ms]]))
    assert np.array_equal(car.C, np.array([[1, -1, 0, 0], [0, 0, 0, 1.0]]))
    c2 = suspctl.QuarterCar2(body_mass=300.0)
    assert c2.B[1, 0] == 1 / 300.0 and c2.params["body_mass"] == 300.0
    assert car.x0 == [0.015, 0.1, 0.0, 0.0] and suspctl.QuarterCar2().x0 == [0.01, 0.1]


def test_semiactive_passive_is_the_exact_passive_plant():
    # Constant f: the exact semiactive step is expm((A - B k_sem) T).
    car = suspctl.QuarterCar4()
    f = 1500.0
    sim = suspctl.simulate(car, suspctl.Passive(f), car.x0, 50, mode="semiactive")
    Mw, Ms, ls, lt = 28.58, 288.90, 14345.0, 155900.0
    # Independent plant: Newton's law with spring and damper between wheel and body.
    Ap = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [-(lt + ls) / Mw, ls / Mw, -f / Mw, f / Mw],
            [ls / Ms, -ls / Ms, f / Ms, -f / Ms],
        ]
    )
    Phi = sla.expm(Ap * 0.01)
    x = np.array(car.x0)
    for _ in range(50):
        x = Phi @ x
    assert np.allclose(sim.x[-1], x, rtol=1e-10, atol=1e-13)
    assert np.all(sim.f == f) and sim.region.tolist() == [0] * 50  # no regions: 0


def independent_plant(order):
    """(A, B, deflection row, rate row) written out from Newton's law, not taken from suspctl."""
    Mw, Ms = 28.58, 288.90
    if order == 2:
        return np.array([[0, 1], [0, 0.0]]), np.array([[0], [1 / Ms]]), np.array([1.0, 0]), np.array([0, 1.0])
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-155900.0 / Mw, 0, 0, 0], [0, 0, 0, 0]])
    return A, np.array([[0], [0], [-1 / Mw], [1 / Ms]]), np.array([-1.0, 1, 0, 0]), np.array([0, 0, -1.0, 1])


@pytest.mark.parametrize("model", [suspctl.QuarterCar2(), suspctl.QuarterCar4()], ids=["order2", "order4"])
@pytest.mark.parametrize("mode", ["active", "semiactive", "semiactive_force_held"])
def test_clipped_lqr_trajectory_matches_an_independent_simulation(model, mode):
    # The whole trajectory, re-simulated with scipy's expm and the damper rule
    # written out here (eq. 28-29): a wrong plant, rule or mode fails.
    shape = np.diag([1, 0.01]) if model.order == 2 else np.diag([1, 1, 0.01, 0.01])
    K, _, _ = suspctl.dlqr(*model.discretize(), 1e11 * shape, 1.0)
    sim = suspctl.simulate(model, suspctl.ClippedLqr(K), model.x0, 300, mode=mode)
    A, B, cd, cv = independent_plant(model.order)
    n, T = model.order, 0.01
    M = sla.expm(np.block([[A, B], [np.zeros((1, n + 1))]]) * T)
    G, H = M[:n, :n], M[:n, n:]
    x = np.array(model.x0, dtype=float)
    saturated = False
    for k in range(300):
        u = float(-(K @ x)[0])
        saturated |= abs(u) > 3000.0
        if mode == "active":
            x = G @ x + H[:, 0] * np.clip(u, -3000.0, 3000.0)
        else:
            d, v = cd @ x, cv @ x
            f = 3000.0 if abs(v) <= 1e-6 else float(np.clip(-(np.clip(u, -3000, 3000) + LS * d) / v, 800.0, 3000.0))
            assert sim.f[k] == pytest.approx(f, rel=1e-9), k
            if mode == "semiactive":
                x = sla.expm((A - B @ (LS * cd + f * cv)[None, :]) * T) @ x
            else:
                x = G @ x + H[:, 0] * -(LS * d + f * v)
        assert np.allclose(sim.x[k + 1], x, rtol=1e-8, atol=1e-12), (k, sim.x[k + 1], x)
    assert saturated, "the run must exercise the u_max clip"
    assert (sim.f is None) == (mode == "active")
