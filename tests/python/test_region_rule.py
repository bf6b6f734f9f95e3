"""One region rule everywhere: regions count from 1, and 0 means no region
chose the force (outside every region, a table fail-safe, a law without
regions). A state outside every region never looks like region 1."""

import re

import numpy as np
import pytest
import suspctl

CARS = {"order2": suspctl.QuarterCar2(), "order4": suspctl.QuarterCar4()}


@pytest.mark.parametrize("name", CARS)
@pytest.mark.parametrize("kind", ["ogs", "dvsc"])
def test_outside_every_region_is_zero_in_design_simulation_and_table(name, kind):
    car = CARS[name]
    ctrl = suspctl.design_ogs(car) if kind == "ogs" else suspctl.design_dvsc(car, time="discrete")
    far = 50.0 * np.asarray(car.x0)
    # Outside: checked here independently of the controller's own lookup.
    if kind == "ogs":
        A, b = ctrl.regions[0]
        assert np.max(A @ far - np.asarray(b)) > 0
    else:
        assert far @ ctrl.shapes[0] @ far > ctrl.levels[0]
    u, region = ctrl.evaluate(far)
    assert region == 0 and abs(u) <= car.params["u_max"]
    assert suspctl.simulate(car, ctrl, far, 1, mode="active").region[0] == 0
    table = suspctl.load_table(ctrl.to_bytes(dtype="f64", mode="active"))
    table.reset(x_hat=far)
    f, u_target, region, status, _ = table.step(car.C @ far)  # no innovation: the law sees far
    assert (region, status) == (0, 1)
    assert suspctl.simulate_table(car, table, far, 1).region[0] == 0
    # Inside the innermost region the index is the region count.
    u, region = ctrl.evaluate(np.zeros(car.order))
    assert region == (len(ctrl.regions) if kind == "ogs" else len(ctrl.levels))


def test_laws_without_regions_report_zero():
    car = CARS["order2"]
    for law in (suspctl.Passive(1500.0), suspctl.ClippedLqr([[1e4, 1e3]])):
        assert np.all(suspctl.simulate(car, law, car.x0, 20).region == 0)


def test_one_mode_default_everywhere():
    car = CARS["order2"]
    ogs = suspctl.design_ogs(car)
    assert suspctl.simulate(car, ogs, car.x0, 5).mode == "semiactive"
    table = suspctl.load_table(ogs.to_bytes())
    assert table.header["mode"] == "semiactive"
    assert suspctl.simulate_table(car, table, car.x0, 5).mode == "semiactive"
    # The modes are the ones simulate documents, each taken by name everywhere.
    documented = re.search(r"mode : \{([^}]*)\}", suspctl.simulate.__doc__).group(1)
    assert sorted(suspctl.MODES) == sorted(m.strip(' "') for m in documented.split(","))
    p = car.params
    for mode in suspctl.MODES:
        assert suspctl.load_table(ogs.to_bytes(mode=mode)).header["mode"] == mode
        sim = suspctl.simulate(car, ogs, car.x0, 50, mode=mode)
        # Active: the saturated force itself, no damper; the others command a coefficient in range.
        if mode == "active":
            assert sim.f is None and np.allclose(sim.u_applied, np.clip(sim.u_target, -p["u_max"], p["u_max"]))
        else:
            assert np.all((p["f_min"] <= sim.f) & (sim.f <= p["f_max"]))
    with pytest.raises(suspctl.InvalidInputError, match="mode must be one of"):
        suspctl.simulate(car, ogs, car.x0, 5, mode="passive")


def test_an_f32_table_simulates_in_its_own_arithmetic():
    # simulate_table refused f32 tables, so the table a firmware runs could not be simulated.
    car = suspctl.QuarterCar4()
    ogs = suspctl.design_ogs(car)
    wide = suspctl.simulate_table(car, suspctl.load_table(ogs.to_bytes(dtype="f64")), car.x0, 200)
    narrow = suspctl.simulate_table(car, suspctl.load_table(ogs.to_bytes(dtype="f32")), car.x0, 200)
    scale = np.abs(wide.x).max()
    assert 0 < np.abs(narrow.x - wide.x).max() <= 1e-4 * scale  # f32 rounding, not another law
    # Step by step through the same f32 table, as the firmware would: the same commands.
    t = suspctl.load_table(ogs.to_bytes(dtype="f32"))
    C = np.asarray(car.C)
    for k in range(50):
        f, _, region, _, _ = t.step(C @ narrow.x[k])
        assert f == narrow.f[k] and region == narrow.region[k], k
