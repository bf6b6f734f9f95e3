"""Ride analysis: roads against their PSD, the simulator against an independent
frequency-domain computation, the quarter car's invariant points, the damper
limits of every law, and sweeps on three executors."""

import concurrent.futures

import numpy as np
import pytest
import scipy.signal
import suspctl

CAR = suspctl.QuarterCar4()
P = CAR.params
DT = P["sample_time"]
SPEED = 20.0


def test_iso8608_variance_is_the_psd_integral_closed_form():
    # var = int_n1^n2 Gd(n0) (n/n0)^-2 dn = Gd(n0) n0^2 (1/n1 - 1/n2); the lines (spacing
    # dn = 1 / (duration speed)) miss it by about dn / (2 n1) at the band's low edge: < 1 % here.
    for cls, band in (("C", (0.011, 2.5)), ("A", (0.05, 1.0)), ("H", (0.011, 2.83))):
        r = suspctl.iso8608_road(cls, SPEED if cls != "H" else 10.0, 600.0, DT, seed=3, band=band)
        gd0 = {"A": 16e-6, "C": 256e-6, "H": 262144e-6}[cls]
        expected = gd0 * 0.1**2 * (1 / band[0] - 1 / band[1])
        assert np.var(r[:-1]) == pytest.approx(expected, rel=0.02)


def test_iso8608_psd_matches_welch_estimate_in_octave_bands():
    # Temporal one-sided PSD S(f) = Gd(f / v) / v; Welch (scipy) averaged per octave, 15 %.
    r = suspctl.iso8608_road("C", SPEED, 400.0, DT, seed=11)
    f, s = scipy.signal.welch(r[:-1], fs=1 / DT, nperseg=4096)
    for centre in (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0):
        band = (f >= centre / np.sqrt(2)) & (f < centre * np.sqrt(2))
        target = 256e-6 * (f[band] / SPEED / 0.1) ** -2 / SPEED
        assert np.mean(s[band]) / np.mean(target) == pytest.approx(1.0, abs=0.15), centre


def test_iso8608_is_reproducible_and_validates():
    a = suspctl.iso8608_road("D", 10.0, 5.0, DT, seed=4)
    assert np.array_equal(a, suspctl.iso8608_road("D", 10.0, 5.0, DT, seed=4))
    assert not np.array_equal(a, suspctl.iso8608_road("D", 10.0, 5.0, DT, seed=5))
    with pytest.raises(suspctl.InvalidInputError, match="road_class"):
        suspctl.iso8608_road("Z", 10.0, 5.0, DT)
    with pytest.raises(suspctl.InvalidInputError, match="band"):
        suspctl.iso8608_road("C", 20.0, 5.0, DT, band=(0.01, 3.0))  # above Nyquist 2.5 cycles/m
    with pytest.raises(suspctl.InvalidInputError, match="speed"):
        suspctl.iso8608_road("C", -1.0, 5.0, DT)


@pytest.mark.parametrize(
    "call,name",
    [
        # Each was silently accepted: a flat road, a road of 1.8e308 m, a drive at 1 m/s.
        (lambda: suspctl.bump(float("nan"), 1.0, 10.0, 10.0, DT), "height"),
        (lambda: suspctl.bump(float("inf"), 1.0, 10.0, 10.0, DT), "height"),
        (lambda: suspctl.step_road(float("nan"), 10.0, DT), "height"),
        (lambda: suspctl.iso8608_road("C", True, 5.0, DT), "speed"),
        (lambda: suspctl.bump(0.05, 1.0, 10.0, 10.0, DT, at=float("nan")), "at"),
        (lambda: suspctl.pothole(0.05, 1.0, 10.0, False, DT), "duration"),
    ],
)
def test_road_numbers_are_finite_real_numbers(call, name):
    with pytest.raises(suspctl.InvalidInputError, match=name):
        call()


def test_complex_inputs_are_refused_not_cut_to_their_real_part():
    # numpy's cast dropped the imaginary part with only a ComplexWarning.
    road = np.zeros(301, dtype=complex)
    with pytest.raises(suspctl.InvalidInputError, match="road"):
        suspctl.simulate(CAR, suspctl.Passive(1500.0), np.zeros(4), 300, road=road)
    with pytest.raises(suspctl.InvalidInputError, match="a must be real"):
        suspctl.ride.weighted_rms(np.ones(64, dtype=complex), DT)
    with pytest.raises(suspctl.InvalidInputError, match="Q"):
        suspctl.design_empc(suspctl.QuarterCar2(), 5, Q=np.eye(2) * (1 + 1j))


def test_roads_take_numpy_scalars():
    # np.float32(20.0) and np.int64(10) were refused as a speed and a duration.
    a = suspctl.iso8608_road("C", np.float32(20.0), np.int64(10), DT, seed=1)
    assert np.array_equal(a, suspctl.iso8608_road("C", 20.0, 10, DT, seed=1))
    assert np.array_equal(suspctl.bump(np.float64(0.05), 1.0, 10.0, 10.0, DT), suspctl.bump(0.05, 1.0, 10.0, 10.0, DT))


def test_wk_weighting_matches_iso_2631_table():
    # ISO 2631-1:1997 Table 3, Wk x 1000 at one-third-octave centres.
    table = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 8.0: 1036, 16.0: 768, 31.5: 405}
    got = suspctl.wk_weighting(list(table)) * 1000
    assert got == pytest.approx(list(table.values()), rel=0.01)


def test_events_have_their_shape():
    b = suspctl.bump(0.05, 2.0, 10.0, 8.0, DT, at=5.0)
    t = np.arange(b.size) * DT
    assert b.max() == pytest.approx(0.05, rel=1e-3) and t[np.argmax(b)] == pytest.approx(5.1, abs=DT)
    assert np.all(b[t < 5.0] == 0) and np.all(b[t > 5.2 + 1e-9] == 0)
    s = suspctl.step_road(0.02, 8.0, DT, at=1.0)
    assert np.all(s[t >= 1.0] == 0.02) and np.all(s[t < 1.0] == 0)
    h = suspctl.pothole(0.03, 0.5, 10.0, 8.0, DT, at=2.0)
    assert h.min() == -0.03 and np.count_nonzero(h) == pytest.approx(0.5 / 10.0 / DT, abs=1)


def continuous_responses(c, f):
    """|H(j 2 pi f)|^2 of the passive quarter car from the road, written from Newton's
    law here: body acceleration, tyre load and travel (x = [x_w, x_s, v_w, v_s])."""
    ms, mw, ks, kt = P["body_mass"], P["wheel_mass"], P["spring_stiffness"], P["tyre_stiffness"]
    # ms v_s' = -ks d - c d',  mw v_w' = ks d + c d' + kt (r - x_w),  d = x_s - x_w
    a = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [(ks + kt) / mw * -1, ks / mw, -c / mw, c / mw],
            [ks / ms, -ks / ms, c / ms, -c / ms],
        ]
    )
    e = np.array([0, 0, kt / mw, 0])
    out = np.array([a[3], [-kt, 0, 0, 0], [-1, 1, 0, 0]])
    direct = np.array([0.0, kt, 0.0])
    h = np.array([out @ np.linalg.solve(2j * np.pi * fi * np.eye(4) - a, e) + direct for fi in f])
    return np.abs(h.T) ** 2


def test_passive_on_class_c_road_matches_frequency_domain_within_2_percent():
    # The road 10 times finer than the controller (1 ms), over ISO 8608's band; two
    # periods of it, the metrics over the second (steady) one.
    c, period, k = 1500.0, 60.0, 10
    r = suspctl.iso8608_road("C", SPEED, period, DT / k, seed=7)
    road = np.concatenate([r[:-1], r])
    steps = int(round(2 * period / DT))
    sim = suspctl.simulate(CAR, suspctl.Passive(c), np.zeros(4), steps, road=road)
    m = suspctl.ride_metrics(sim, skip=period)
    f = np.geomspace(0.011 * SPEED, 2.83 * SPEED, 20_001)  # Hz
    h = continuous_responses(c, f)
    s = 256e-6 * (f / SPEED / 0.1) ** -2 / SPEED  # road PSD in time, m^2/Hz
    rms = lambda g: np.sqrt(np.trapezoid(g * s, f))  # noqa: E731
    assert m["weighted_rms_acceleration"] == pytest.approx(rms(h[0] * suspctl.wk_weighting(f) ** 2), rel=0.02)
    assert m["rms_acceleration"] == pytest.approx(rms(h[0]), rel=0.02)
    assert m["rms_tyre_load"] == pytest.approx(rms(h[1]), rel=0.02)
    assert m["rms_travel"] == pytest.approx(rms(h[2]), rel=0.02)


def test_frequency_responses_pass_the_invariant_points():
    # At the wheel-hop invariant frequency sqrt(kt / mw), |a_body / r| = kt / ms for every damping.
    f1 = np.sqrt(P["tyre_stiffness"] / P["wheel_mass"]) / (2 * np.pi)
    wide = suspctl.QuarterCar4(f_min=0.0, f_max=10_000.0)  # a damper that spans them all
    for c in (0.0, P["f_min"], 1500.0, P["f_max"], 10_000.0):
        h = suspctl.frequency_response(wide, suspctl.Passive(c), [f1, 0.01])
        assert abs(h["body_acceleration"][0]) == pytest.approx(P["tyre_stiffness"] / P["body_mass"], rel=1e-9)
        # Static limits: the car follows the road, the tyre and the suspension carry nothing.
        assert abs(h["travel"][1]) < 1e-3 and abs(h["tyre_load"][1]) / P["tyre_stiffness"] < 1e-2
    with pytest.raises(suspctl.InvalidInputError, match="road"):
        suspctl.frequency_response(suspctl.QuarterCar2(), suspctl.Passive(1500.0), [1.0])
    # As simulate does, a damping this car's damper cannot give is refused (1e6 was accepted).
    with pytest.raises(suspctl.InvalidInputError, match="f_min, f_max"):
        suspctl.frequency_response(CAR, suspctl.Passive(1e6), [1.0])


def every_law():
    lqr = suspctl.ClippedLqr.design(CAR, np.diag([1e4, 1e4, 1.0, 1.0]), [[1e-4]])
    return {
        "passive_f_min": suspctl.Passive(P["f_min"]),
        "passive_1500": suspctl.Passive(1500.0),
        "passive_f_max": suspctl.Passive(P["f_max"]),
        "skyhook_two_state": suspctl.SemiactiveLaw(CAR, "skyhook_two_state"),
        "skyhook": suspctl.SemiactiveLaw(CAR, "skyhook", c_sky=2500.0),
        "groundhook": suspctl.SemiactiveLaw(CAR, "groundhook", c_ground=2500.0),
        "hybrid": suspctl.SemiactiveLaw(CAR, "hybrid", c_sky=2500.0, c_ground=2500.0, alpha=0.5),
        "add": suspctl.SemiactiveLaw(CAR, "add"),
        "mixed_sh_add": suspctl.SemiactiveLaw(CAR, "mixed_sh_add", crossover=2 * np.pi * 1.5),
        "clipped_lqr": lqr,
    }


@pytest.fixture(scope="module")
def switching_laws():
    """The paper's three methods, as designs and as the f64 tables a firmware runs."""
    designs = {
        "ogs": suspctl.design_ogs(CAR),
        "dvsc": suspctl.design_dvsc(CAR, time="discrete"),
        "empc": suspctl.design_empc(CAR, 3, terminal="none", progress=False),
    }
    tables = {f"{k} table": suspctl.load_table(v.to_bytes(dtype="f64")) for k, v in designs.items()}
    return {**designs, **tables}


def test_every_law_stays_within_the_damper_on_every_road(switching_laws):
    roads = {
        "iso_c": suspctl.iso8608_road("C", SPEED, 12.0, DT, seed=2),
        "bump": suspctl.bump(0.08, 1.0, 10.0, 8.0, DT),
        "pothole": suspctl.pothole(0.05, 0.4, 10.0, 8.0, DT),
    }
    cd, cv = (r.ravel() for r in CAR.deflection_rows)
    for road in roads.values():
        for name, law in {**every_law(), **switching_laws}.items():
            steps = road.size - 1
            if isinstance(law, suspctl.TableController):
                sim = suspctl.simulate_table(CAR, law, np.zeros(4), steps, road=road)
            else:
                sim = suspctl.simulate(CAR, law, np.zeros(4), steps, road=road)
            assert np.all(sim.f >= P["f_min"]) and np.all(sim.f <= P["f_max"]), name
            # The applied force is what the spring and the damper at f give: -(ks d + f d').
            x = sim.x[:-1]
            assert np.allclose(
                sim.u_applied, -(P["spring_stiffness"] * (x @ cd) + sim.f * (x @ cv)), rtol=1e-12, atol=1e-9
            ), name


def test_the_laws_rank_as_their_design_says():
    # Sanity of signs, not numbers: ADD (comfort) beats the stiff passive damper on
    # weighted acceleration, groundhook (road holding) beats the soft one on tyre load.
    laws = every_law()
    road = suspctl.iso8608_road("C", SPEED, 40.0, DT, seed=5)
    table = suspctl.compare(CAR, laws, {"C": road}, baseline="passive_1500", as_frame=False)
    by = {row["law"]: row for row in table}
    assert by["add"]["weighted_rms_acceleration"] < by["passive_f_max"]["weighted_rms_acceleration"]
    assert by["groundhook"]["rms_tyre_load"] < by["passive_f_min"]["rms_tyre_load"]
    assert by["passive_1500"]["rms_tyre_load_rel"] == 1.0
    assert not any(row["lift_off"] for row in table)


def test_compare_gives_a_frame_with_tables_too():
    import pandas as pd

    table = suspctl.load_table(suspctl.design_ogs(CAR).to_bytes(dtype="f64"))
    road = suspctl.bump(0.05, 2.0, 10.0, 8.0, DT)
    df = suspctl.compare(CAR, {"passive": suspctl.Passive(1500.0), "ogs": table}, {"bump": road}, baseline="passive")
    assert isinstance(df, pd.DataFrame) and list(df["law"]) == ["passive", "ogs"]
    assert df.loc[1, "rms_travel_rel"] == pytest.approx(df.loc[1, "rms_travel"] / df.loc[0, "rms_travel"])


def test_state_space_names_python_control_when_missing(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "control", None)  # as if not installed
    with pytest.raises(ImportError, match="python-control"):
        suspctl.state_space(CAR)


def test_flat_road_changes_no_bit():
    for mode in suspctl.MODES:
        law = (
            suspctl.SemiactiveLaw(CAR, "skyhook", c_sky=2000.0)
            if mode != "active"
            else suspctl.ClippedLqr([[1e4, -1e4, 10.0, 500.0]])
        )
        a = suspctl.simulate(CAR, law, CAR.x0, 300, mode=mode)
        b = suspctl.simulate(CAR, law, CAR.x0, 300, mode=mode, road=np.zeros(301))
        assert np.array_equal(a.x, b.x) and np.array_equal(a.u_applied, b.u_applied), mode


def test_a_raised_road_moves_the_rest_position():
    # Closed form: on a road held at r0 the passive car comes to rest at x_w = x_s = r0.
    sim = suspctl.simulate(CAR, suspctl.Passive(1500.0), np.zeros(4), 1000, road=np.full(1001, 0.03))
    assert sim.x[-1] == pytest.approx([0.03, 0.03, 0.0, 0.0], abs=1e-6)


def test_a_semiactive_law_runs_only_on_a_car_it_fits():
    # Both ran: groundhook damped a wheel the 2nd-order model lacks; a law made for it ran on QuarterCar4.
    for kind in ("groundhook", "hybrid"):
        with pytest.raises(suspctl.InvalidInputError, match="kind"):
            suspctl.SemiactiveLaw(suspctl.QuarterCar2(), kind)
    law = suspctl.SemiactiveLaw(suspctl.QuarterCar2(), "skyhook", c_sky=2500.0)
    with pytest.raises(suspctl.DimensionError, match="model"):
        suspctl.simulate(CAR, law, CAR.x0, 10)


def test_road_input_errors_name_the_road():
    with pytest.raises(suspctl.InvalidInputError, match="road"):
        suspctl.simulate(suspctl.QuarterCar2(), suspctl.Passive(1500.0), [0.0, 0.0], 10, road=np.zeros(11))
    with pytest.raises(suspctl.DimensionError, match="road"):
        suspctl.simulate(CAR, suspctl.Passive(1500.0), np.zeros(4), 10, road=np.zeros(10))
    with pytest.raises(suspctl.NonFiniteError, match="road"):
        suspctl.simulate(CAR, suspctl.Passive(1500.0), np.zeros(4), 10, road=np.full(11, np.nan))


def test_semiactive_law_arguments_are_checked():
    with pytest.raises(suspctl.InvalidInputError, match="c_sky"):
        suspctl.SemiactiveLaw(CAR, "skyhook")
    with pytest.raises(suspctl.InvalidInputError, match="takes no c_ground"):
        suspctl.SemiactiveLaw(CAR, "skyhook", c_sky=1.0, c_ground=1.0)
    with pytest.raises(suspctl.InvalidInputError, match="alpha"):
        suspctl.SemiactiveLaw(CAR, "hybrid", c_sky=1.0, c_ground=1.0, alpha=1.5)
    with pytest.raises(suspctl.InvalidInputError, match="kind"):
        suspctl.SemiactiveLaw(CAR, "magic")


def test_metrics_of_a_2nd_order_run_have_no_tyre():
    car = suspctl.QuarterCar2()
    m = suspctl.ride_metrics(suspctl.simulate(car, suspctl.Passive(1500.0), car.x0, 600), skip=0.0)
    assert m["rms_tyre_load"] is None and m["lift_off"] is None and m["rms_travel"] > 0
    with pytest.raises(suspctl.InvalidInputError, match="skip"):
        suspctl.ride_metrics(suspctl.simulate(car, suspctl.Passive(1500.0), car.x0, 10), skip=1.0)


def test_lift_off_is_flagged_on_a_deep_pothole():
    road = suspctl.pothole(0.15, 1.0, 10.0, 8.0, DT)
    m = suspctl.ride_metrics(suspctl.simulate(CAR, suspctl.Passive(P["f_max"]), np.zeros(4), road.size - 1, road=road))
    assert m["lift_off"]


def tyre_load_at(c, seed):
    """A sweep point (module level, so process pools and dask can pickle it)."""
    road = suspctl.iso8608_road("C", SPEED, 10.0, DT, seed=seed)
    sim = suspctl.simulate(CAR, suspctl.Passive(c), np.zeros(4), road.size - 1, road=road)
    return suspctl.ride_metrics(sim, skip=2.0)["rms_tyre_load"]


GRID = {"c": [1000.0, 2000.0, 5000.0], "seed": [1, 2]}  # 5000 is beyond f_max: that point fails


def check_sweep(out):
    assert [(r["c"], r["seed"]) for r in out] == [(c, s) for c in GRID["c"] for s in GRID["seed"]]
    bad = [r for r in out if r["error"]]
    assert [r["c"] for r in bad] == [5000.0, 5000.0] and all("f_max" in r["error"] for r in bad)
    assert all(r["result"] > 0 for r in out if not r["error"])


def test_a_bad_executor_or_a_road_without_its_step_is_named():
    # A string executor would fail with numpy's AttributeError deep inside.
    with pytest.raises(suspctl.InvalidInputError, match="executor"):
        suspctl.sweep(pow, {"base": [2], "exp": [2]}, executor="pool")
    # compare and front read the samples a period from a Road's step; a plain array has none.
    road = np.zeros(101)
    with pytest.raises(suspctl.InvalidInputError, match="road 'flat' must be a suspctl.Road"):
        suspctl.compare(suspctl.QuarterCar4(), {"p": suspctl.Passive(1500.0)}, {"flat": road})
    with pytest.raises(suspctl.InvalidInputError, match="road must be a suspctl.Road"):
        suspctl.ride.front(suspctl.QuarterCar4(), suspctl.Passive, [1500.0], road)
    with pytest.raises(suspctl.InvalidInputError, match="does not divide"):
        suspctl.compare(suspctl.QuarterCar4(), {"p": suspctl.Passive(1500.0)}, {"flat": suspctl.Road(road, 0.003)})
    with pytest.raises(suspctl.DimensionError, match="not steps"):
        suspctl.compare(suspctl.QuarterCar4(), {"p": suspctl.Passive(1500.0)}, {"flat": suspctl.Road(road[:-5], 0.001)})


def test_sweep_is_the_same_in_process_in_a_pool_and_on_dask():
    plain = suspctl.sweep(tyre_load_at, GRID)
    check_sweep(plain)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        assert suspctl.sweep(tyre_load_at, GRID, executor=pool) == plain
    import distributed  # a test dependency: CI runs this on a dask LocalCluster

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert suspctl.sweep(tyre_load_at, GRID, executor=client.get_executor()) == plain


def test_state_space_closed_by_a_passive_damper_matches_frequency_response():
    import control

    sys = suspctl.state_space(CAR)
    assert sys.ninputs == 2 and sys.noutputs == 4 and np.allclose(sys.B[:, 1], np.asarray(CAR.E)[:, 0])
    c = 1500.0
    cd, cv = (r.ravel() for r in CAR.deflection_rows)
    k = P["spring_stiffness"] * cd + c * cv  # the force is -(ks d + c d') = -k x
    a_cl = sys.A - sys.B[:, :1] @ k[None, :]
    loop = control.ss(a_cl, sys.B[:, 1:], a_cl[3:4], 0)  # body acceleration per unit road
    assert np.allclose(control.dcgain(control.ss(a_cl, sys.B[:, 1:], np.eye(4), 0)).ravel(), [1, 1, 0, 0])
    f = np.array([0.7, 1.3, 9.0, 20.0])
    mag, phase, _ = control.frequency_response(loop, 2 * np.pi * f)
    ours = suspctl.frequency_response(CAR, suspctl.Passive(c), f)["body_acceleration"]
    assert np.allclose(np.abs(ours), np.ravel(mag), rtol=1e-9)


RIDE = suspctl.QuarterCar4Ride()


def test_ride_coordinates_give_the_absolute_models_ride_signals():
    # Same physics, other coordinates: on one road, the same law gives the same
    # acceleration, tyre load and travel (the ride model takes the road's velocity).
    road = suspctl.iso8608_road("C", SPEED, 6.0, DT / 4, seed=3)
    steps = (road.size - 1) // 4
    x0 = np.array([0.01, -0.02, 0.3, -0.1])
    z0 = np.array([x0[1] - x0[0], x0[3], x0[0] - road[0], x0[2]])
    for make in (
        lambda m: suspctl.Passive(1500.0),
        lambda m: suspctl.SemiactiveLaw(m, "skyhook", c_sky=2500.0),
        lambda m: suspctl.SemiactiveLaw(m, "mixed_sh_add", crossover=2 * np.pi * 2.5),
    ):
        a = suspctl.ride.ride_signals(suspctl.simulate(CAR, make(CAR), x0, steps, road=road))
        z = suspctl.ride.ride_signals(suspctl.simulate(RIDE, make(RIDE), z0, steps, road=road))
        for key in ("body_acceleration", "tyre_load", "travel", "force"):
            assert np.allclose(z[key], a[key], rtol=1e-9, atol=1e-9 * np.abs(a[key]).max()), key


def test_ride_model_frequency_response_is_newtons_law():
    # Driven by the road's velocity, per metre of road displacement it must give the
    # quarter car's responses written from Newton's law above.
    f = np.geomspace(0.1, 80.0, 40)
    for c in (P["f_min"], 1500.0):
        h = suspctl.frequency_response(RIDE, suspctl.Passive(c), f)
        got = np.abs(np.array([h["body_acceleration"], h["tyre_load"], h["travel"]])) ** 2
        assert np.allclose(got, continuous_responses(c, f), rtol=1e-9)
    assert RIDE.road_enters == "velocity" and CAR.road_enters == "displacement"
    assert suspctl.state_space(RIDE).input_labels == ["force", "road_velocity"]


@pytest.mark.parametrize("law", ["skyhook_two_state", "add"])
def test_metrics_of_a_switching_law_match_an_independent_fine_step_simulation(law):
    # Two-state skyhook and ADD switch their coefficient every period, so the body
    # acceleration jumps at each sample start: metrics must come from the response
    # between samples (read at the sample starts only, ADD's comfort is 3.6 % off).
    # Independent run: the damped plant integrated exactly over 100 steps per period
    # (the road linear between samples), the laws' sensor rules written out here.
    import scipy.linalg as sla

    T, fine, seconds = DT, 100, 24.0
    road = suspctl.iso8608_road("C", SPEED, seconds, T / fine, seed=9)
    steps = (road.size - 1) // fine
    A, B, E = (np.asarray(m) for m in (CAR.A, CAR.B, CAR.E))
    cd, cv = (r.ravel() for r in CAR.deflection_rows)
    step = {}
    for f in (P["f_min"], P["f_max"]):
        k = P["spring_stiffness"] * cd + f * cv
        M = np.zeros((6, 6))
        M[:4, :4], M[:4, 4:5], M[4, 5] = A - B @ k[None, :], E, 1.0
        X = sla.expm(M * T / fine)
        step[f] = (X[:4, :4], X[:4, 4], X[:4, 5], k)
    x, y_before, f = np.zeros(4), 0.0, P["f_min"]
    acc, tyre = [], []
    for p in range(steps):
        y0, vs = x[0] - x[1], x[3]
        rate = -(y0 - y_before) / T  # the deflection is -y[0]
        y_before = y0
        # The accelerometer reads the previous coefficient's force (f_min before the first).
        a_s = -(step[f][3] @ x) / P["body_mass"]
        f = P["f_max"] if (vs if law == "skyhook_two_state" else a_s) * rate > 0 else P["f_min"]
        Phi, g0, g1, k = step[f]
        for i in range(p * fine, (p + 1) * fine):
            acc.append(-(k @ x) / P["body_mass"])
            tyre.append(P["tyre_stiffness"] * (road[i] - x[0]))
            x = Phi @ x + g0 * road[i] + g1 * (road[i + 1] - road[i])
    start = int(suspctl.ride.DEFAULT_SKIP / T) * fine
    ref_comfort = suspctl.ride.weighted_rms(np.array(acc[start:]), T / fine)
    ref_tyre = np.sqrt(np.mean(np.array(tyre[start:]) ** 2))
    sim = suspctl.simulate(CAR, suspctl.SemiactiveLaw(CAR, law), np.zeros(4), steps, road=road[::10])
    m = suspctl.ride_metrics(sim)
    assert m["weighted_rms_acceleration"] == pytest.approx(ref_comfort, rel=0.02)
    assert m["rms_tyre_load"] == pytest.approx(ref_tyre, rel=0.02)


def test_psd_is_welchs_estimate():
    import scipy.signal

    rng = np.random.default_rng(1)
    a = np.sin(2 * np.pi * 5.0 * np.arange(20_000) * 1e-3) + 0.3 * rng.normal(size=20_000)
    f, p = suspctl.ride.psd(a, 1e-3, segment=2048)
    fs, ps = scipy.signal.welch(a, fs=1e3, window="hann", nperseg=2048, noverlap=1024, detrend="constant")
    assert np.allclose(f, fs) and np.allclose(p, ps, rtol=1e-9, atol=1e-12 * ps.max())
    # Parseval: the PSD integrates to the variance (within the window's leakage).
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(np.var(a), rel=0.02)
    with pytest.raises(suspctl.InvalidInputError, match="segment"):
        suspctl.ride.psd(a[:100], 1e-3, segment=2048)


END_STOP_CAR = suspctl.QuarterCar4(travel_limit=0.045)


def end_stop_course(dt):
    """A 40 mm pothole then a 40 mm bump at 10 m/s: passive f_min reaches its end stops."""
    return suspctl.pothole(0.04, 0.5, 10.0, 8.0, dt, at=2.0) + suspctl.bump(0.04, 1.5, 10.0, 8.0, dt, at=5.0)


def test_end_stops_match_an_independent_integration_of_the_nonlinear_car():
    # Passive f_min on the course, against scipy's adaptive integration of Newton's law
    # with the stop spring written out here (the road linear between its samples).
    from scipy.integrate import solve_ivp

    p, c = END_STOP_CAR.params, END_STOP_CAR.params["f_min"]
    dt = DT / 20
    road = end_stop_course(dt)
    t_road = np.arange(road.size) * dt
    ms, mw, ks, kt, dmax, kstop = (
        p[k]
        for k in ("body_mass", "wheel_mass", "spring_stiffness", "tyre_stiffness", "travel_limit", "end_stop_stiffness")
    )

    def rhs(t, x):
        xw, xs, vw, vs = x
        d, v = xs - xw, vs - vw
        stop = -kstop * (d - np.clip(d, -dmax, dmax))
        u = -ks * d - c * v + stop
        return [vw, vs, (-u + kt * (np.interp(t, t_road, road) - xw)) / mw, u / ms]

    sol = solve_ivp(rhs, (0, t_road[-1]), np.zeros(4), t_eval=t_road, rtol=1e-10, atol=1e-12, max_step=dt)
    d_ref = sol.y[1] - sol.y[0]
    sim = suspctl.simulate(END_STOP_CAR, suspctl.Passive(c), np.zeros(4), (road.size - 1) // 20, road=road)
    d = suspctl.ride.ride_signals(sim)["travel"]
    beyond = np.abs(d_ref) > dmax
    assert sim.end_stop_hits == np.count_nonzero(beyond[1:] & ~beyond[:-1]) >= 1
    assert np.max(np.abs(d)) == pytest.approx(np.max(np.abs(d_ref)), rel=2e-3)
    assert sim.peak_end_stop_force == pytest.approx(kstop * (np.max(np.abs(d_ref)) - dmax), rel=0.03)
    # Below the limit the stops do nothing: the run without them is the same until the first hit.
    free = suspctl.simulate(CAR, suspctl.Passive(c), np.zeros(4), (road.size - 1) // 20, road=road)
    first = np.argmax(np.abs(suspctl.ride.ride_signals(free)["travel"]) > dmax)
    assert np.array_equal(free.x_fine[:first], sim.x_fine[:first]) and free.end_stop_hits == 0


def test_travel_limit_is_checked_by_name():
    for bad in (0.0, -0.01, float("nan")):
        with pytest.raises(suspctl.InvalidInputError, match="travel_limit"):
            suspctl.QuarterCar4(travel_limit=bad)
    with pytest.raises(suspctl.InvalidInputError, match="end_stop_stiffness"):
        suspctl.QuarterCar4(end_stop_stiffness=-1.0)


def test_a_road_made_at_another_step_is_refused_by_name():
    # A road made at dt/10 run at one sample a period would be a drive ten times slower.
    car = suspctl.QuarterCar4()
    period = car.params["sample_time"]
    road = suspctl.bump(0.05, 0.5, 10.0, 2.0, period / 10, at=0.5)
    assert isinstance(road, suspctl.Road) and road.dt == period / 10
    steps = 200  # 2 s at the controller period: k = 10 road samples a period
    assert suspctl.simulate(car, suspctl.Passive(1500.0), np.zeros(4), steps, road=road).u_applied.size == steps
    with pytest.raises(suspctl.InvalidInputError, match=r"road was made at dt = 0.001 s.*run 200 steps"):
        suspctl.simulate(car, suspctl.Passive(1500.0), np.zeros(4), len(road) - 1, road=road)
    # A view at another stride is another grid: it forgets its step; an offset view keeps it.
    assert road[::10].dt is None and road[10:].dt == road.dt
    assert suspctl.compare(car, {"p": suspctl.Passive(1500.0)}, {"bump": road}, skip=0.0).shape[0] == 1
