"""Ride designs on more sensors than the paper's two: a wheel and a body
accelerometer. Their rows against Newton's law written out here, the
observer against python-control's dlqe, the table's correction (with the
force feedthrough) against a numpy replica, and the simulator's readings
against the plant's own trajectory."""

import control
import numpy as np
import pytest
import suspctl
from reference import agree, dare_errors

CAR = suspctl.QuarterCar4()
P = CAR.params
KS, KT, MS, MW = P["spring_stiffness"], P["tyre_stiffness"], P["body_mass"], P["wheel_mass"]
PAPER = ["deflection", "body_velocity"]
ALL = PAPER + ["body_acceleration", "wheel_acceleration"]


def newton_rows(n):
    """y = C x + D u in ride coordinates [x_s - x_w, v_s, x_w - r, v_w, filter...], u the force on the body (N)."""
    C = np.zeros((4, n))
    C[0, 0] = -1.0  # the paper's y0 = x_w - x_s
    C[1, 1] = 1.0
    C[3, 2] = -KT / MW  # wheel: M_w a_w = -k_t (x_w - r) - u
    return C, np.array([0.0, 0.0, 1.0 / MS, -1.0 / MW])  # body: M_s a_s = u


@pytest.mark.parametrize("weighted", [False, True])
def test_accelerometer_rows_and_observer_follow_newton_and_python_control(weighted):
    d = suspctl.design_ride(
        CAR, suspctl.RideLqr(frequency_weighting=weighted), observer=suspctl.RideObserver(sensors=ALL)
    )
    r = d.report
    assert r["sensors"] == ALL
    C, D = newton_rows(r["G"].shape[0])
    assert np.allclose(r["C"], C, rtol=1e-12, atol=1e-12) and np.allclose(r["D"], D, rtol=1e-12)
    assert np.allclose(r["V"], np.diag([1e-4**2, 1e-3**2, 0.05**2, 0.05**2]))
    # The Kalman gain on these rows: python-control's dlqe (predictor form) is G L.
    Lc, Pc, _ = control.dlqe(r["G"], np.eye(r["G"].shape[0]), C, r["W"], r["V"])
    _, err = dare_errors(r["G"].T, C.T, r["W"], r["V"], Pc)  # the dual DARE: its gain is Lc'
    assert agree(r["G"] @ d.L, Lc, err)


def test_an_accelerometer_table_corrects_with_the_force_in_force():
    # Active mode: the force in force at a reading is the last saturated command. A numpy
    # replica of the observer and the clipped gain gives the table's commands.
    d = suspctl.design_ride(
        CAR,
        suspctl.RideLqr(),
        observer=suspctl.RideObserver(sensors=PAPER + ["wheel_acceleration"], accelerometer_std=0.02),
    )
    table = suspctl.load_table(d.to_bytes(dtype="f64", mode="active"))
    assert table.header["sensors"] == PAPER + ["wheel_acceleration"]
    G, H, K, L = d.report["G"], d.report["H"][:, 0], d.K[0], d.L
    C, D = newton_rows(G.shape[0])
    C, D = C[[0, 1, 3]], D[[0, 1, 3]]
    rng = np.random.default_rng(11)
    Y = np.cumsum(rng.normal(size=(300, 3)) * [1e-4, 1e-3, 0.3], axis=0)
    out = table.run(Y)

    def replica(D):
        x, u, out = np.zeros(G.shape[0]), 0.0, []
        for y in Y:
            x = x + L @ (y - C @ x - D * u)
            u = float(np.clip(-K @ x, -P["u_max"], P["u_max"]))
            out.append(u)
            x = G @ x + H * u
        return np.array(out)

    want = replica(D)
    assert np.allclose(out["u_target"], want, rtol=1e-9, atol=1e-9 * P["u_max"])
    assert np.abs(replica(0 * D) - want).max() > 1.0  # the feedthrough matters (N)
    with pytest.raises(suspctl.DimensionError, match="3"):
        table.step([0.0, 0.0])


def test_simulate_table_reads_the_wheel_accelerometer_of_the_plant():
    # Replay: the readings rebuilt from the simulated absolute car by Newton's law, with the
    # force in force at each sample (the damper at the last coefficient; f_min before the
    # first), drive a fresh copy of the table to the same coefficients.
    blob = suspctl.design_ride(
        CAR,
        suspctl.RideLqr(),
        weights=suspctl.RideWeights(road_holding=8e-6),
        observer=suspctl.RideObserver(sensors=PAPER + ["wheel_acceleration"]),
    ).to_bytes(dtype="f64")
    road = suspctl.iso8608_road("C", 20.0, 3.0, P["sample_time"] / 10, seed=5)
    steps = (road.size - 1) // 10
    sim = suspctl.simulate_table(CAR, suspctl.load_table(blob), np.zeros(4), steps, road=road)
    xw, xs, vw, vs = sim.x[:steps].T
    f_before = np.r_[P["f_min"], sim.f[:-1]]
    u = -KS * (xs - xw) - f_before * (vs - vw)  # the suspension force on the body, N
    Y = np.c_[xw - xs, vs, (KT * (road[::10][:steps] - xw) - u) / MW]
    replay = suspctl.load_table(blob).run(Y)
    assert np.allclose(replay["f"], sim.f, rtol=1e-9, atol=1e-9)
    assert np.ptp(sim.f) > 100.0  # the damper really switched


def test_a_wheel_accelerometer_closes_the_comfort_gap_on_the_road():
    # On a shorter road than the README's: at the same weights the table with a
    # wheel accelerometer rides softer than the paper's two sensors allow, at no cost in grip.
    road = suspctl.iso8608_road("C", 20.0, 24.0, P["sample_time"] / 10, seed=2026)
    laws = {"passive": suspctl.Passive(1500.0)}
    for name, sensors in (("paper", PAPER), ("wheel", PAPER + ["wheel_acceleration"])):
        laws[name] = suspctl.load_table(
            suspctl.design_ride(
                CAR,
                suspctl.RideLqr(),
                weights=suspctl.RideWeights(road_holding=8e-6),
                observer=suspctl.RideObserver(sensors=sensors),
            ).to_bytes(dtype="f64")
        )
    rows = {r["law"]: r for r in suspctl.compare(CAR, laws, {"C": road}, baseline="passive", as_frame=False)}
    paper, wheel = rows["paper"], rows["wheel"]
    assert wheel["weighted_rms_acceleration_rel"] < paper["weighted_rms_acceleration_rel"] - 0.01
    assert wheel["rms_tyre_load_rel"] <= paper["rms_tyre_load_rel"]


def test_sensors_are_named_and_checked():
    for bad in (["body_velocity", "deflection"], ["deflection"], PAPER + ["wheel_acceleration"] * 2, PAPER + ["lidar"]):
        with pytest.raises(suspctl.InvalidInputError, match="sensors"):
            suspctl.design_ride(CAR, suspctl.RideLqr(), observer=suspctl.RideObserver(sensors=bad))
    with pytest.raises(TypeError, match="sensors"):
        suspctl.RideObserver(sensors="deflection")
    with pytest.raises(suspctl.InvalidInputError, match="accelerometer_std"):
        suspctl.design_ride(CAR, suspctl.RideLqr(), observer=suspctl.RideObserver(sensors=ALL, accelerometer_std=0.0))
    # Every ride method takes them; its table reads them.
    for method in (suspctl.RideOgs(), suspctl.RideDvsc()):
        observer = suspctl.RideObserver(sensors=ALL)
        table = suspctl.load_table(suspctl.design_ride(CAR, method, observer=observer).to_bytes(dtype="f64"))
        assert table.header["sensors"] == ALL


STOPS_CAR = suspctl.QuarterCar4(travel_limit=0.045)


def test_ride_empc_damps_hard_outside_its_feasible_set():
    # Outside its parameter box (body velocity beyond 1.5 m/s) the ride eMPC asks for the damper's
    # hardest law, u = -(k_s d + f_max v) in ride coordinates, so the damper rule gives f_max.
    e = suspctl.design_ride(STOPS_CAR, suspctl.RideEmpc(1))
    for x in ([0.0, 1.6, 0.0, 1.55], [0.01, 1.7, 0.001, 1.72]):
        u, region = e.evaluate(x)
        d, v = x[0], x[1] - x[3]
        assert region == 0 and u == pytest.approx(-(KS * d + P["f_max"] * v), rel=1e-12)


def test_with_a_wheel_accelerometer_the_ride_empc_keeps_off_the_end_stops():
    # The end-stop course of the report: passive f_min hits its stops; the ride eMPC (the travel
    # constrained, reading a wheel accelerometer) does not, and rides softer than passive 1500.
    from suspctl._report_ride import END_STOP_BUMP, END_STOP_POTHOLE, PER_PERIOD

    dt = P["sample_time"] / PER_PERIOD
    course = suspctl.pothole(duration=8.0, dt=dt, **END_STOP_POTHOLE) + suspctl.bump(
        duration=8.0, dt=dt, **END_STOP_BUMP
    )
    steps = (course.size - 1) // PER_PERIOD
    empc = suspctl.design_ride(
        STOPS_CAR,
        suspctl.RideEmpc(1),
        weights=suspctl.RideWeights(road_holding=5e-6),
        observer=suspctl.RideObserver(sensors=PAPER + ["wheel_acceleration"]),
    )
    laws = {
        "f_min": suspctl.Passive(P["f_min"]),
        "1500": suspctl.Passive(1500.0),
        "empc": suspctl.load_table(empc.to_bytes(dtype="f64")),
    }
    m = {
        k: suspctl.ride_metrics(suspctl.ride.run(STOPS_CAR, law, np.zeros(4), steps, road=course), skip=1.0)
        for k, law in laws.items()
    }
    assert m["f_min"]["end_stop_hits"] >= 1
    assert m["empc"]["end_stop_hits"] == 0 and m["empc"]["peak_travel"] < 0.045
    assert m["empc"]["weighted_rms_acceleration"] < m["1500"]["weighted_rms_acceleration"]


# --- A design runs on a car it was not designed for: the sensors read the plant, the table keeps its model.

HEAVY = suspctl.QuarterCar4(body_mass=1.25 * MS)
OTHER_ROAD = suspctl.iso8608_road("C", 20.0, 3.0, P["sample_time"] / 10, seed=5)
OTHER_STEPS = (OTHER_ROAD.size - 1) // 10


@pytest.fixture(scope="module")
def nominal_tables():
    """f64 tables designed on the nominal car: the paper's OGS, the ride LQR on the paper's sensors and on all four."""
    return {
        "ogs": suspctl.design_ogs(CAR).to_bytes(),
        "ride": suspctl.design_ride(CAR, suspctl.RideLqr()).to_bytes(dtype="f64"),
        "ride_accelerometers": suspctl.design_ride(
            CAR, suspctl.RideLqr(), observer=suspctl.RideObserver(sensors=ALL)
        ).to_bytes(dtype="f64"),
    }


def newton_readings(car, sim, road):
    """What each sensor reads on ``car`` at each sample, by Newton's law on its own masses: on the body the
    suspension force in force (the spring, and the damper at the last coefficient, f_min before the first),
    on the wheel the tyre's force over the road at that instant minus it."""
    p, n = car.params, sim.f.size
    xw, xs, vw, vs = sim.x[:n].T
    u = -p["spring_stiffness"] * (xs - xw) - np.r_[p["f_min"], sim.f[:-1]] * (vs - vw)  # on the body, N
    tyre = p["tyre_stiffness"] * (road[:: (road.size - 1) // n][:n] - xw)
    return {
        "deflection": xw - xs,
        "body_velocity": vs,
        "body_acceleration": u / p["body_mass"],
        "wheel_acceleration": (tyre - u) / p["wheel_mass"],
    }


@pytest.mark.parametrize("name", ["ogs", "ride", "ride_accelerometers"])
def test_a_table_on_a_heavier_car_reads_that_cars_physics(nominal_tables, name):
    # Refused before as "made for another car"; now the run is the design on the heavier car, its readings
    # Newton's law on the plant's masses (not the table's model: the design's body mass misreads them).
    table = suspctl.load_table(nominal_tables[name])
    sim = suspctl.simulate_table(HEAVY, table, np.zeros(4), OTHER_STEPS, road=OTHER_ROAD)
    sensors = table.header["sensors"]
    assert sim.y.shape == (OTHER_STEPS, len(sensors))
    want = newton_readings(HEAVY, sim, OTHER_ROAD)
    for j, s in enumerate(sensors):
        assert np.allclose(sim.y[:, j], want[s], rtol=1e-9, atol=1e-9 * np.abs(want[s]).max()), s
    if "body_acceleration" in sensors:
        j = sensors.index("body_acceleration")
        designed = newton_readings(CAR, sim, OTHER_ROAD)["body_acceleration"]
        assert np.abs(sim.y[:, j] - designed).max() > 0.1 * np.abs(designed).max()
    assert suspctl.simulate(HEAVY, suspctl.Passive(1500.0), np.zeros(4), 5).y is None


def test_the_heavier_car_rides_otherwise_and_the_nominal_car_as_its_plant(nominal_tables):
    # Each run is its own plant's physics: the trajectory integrated here exactly (the damped car at each
    # period's coefficient, the road linear between its samples) from the coefficients the table chose.
    import scipy.linalg as sla

    table = suspctl.load_table(nominal_tables["ogs"])
    runs = {}
    for car in (CAR, HEAVY):
        sim = suspctl.simulate_table(car, table, np.zeros(4), OTHER_STEPS, road=OTHER_ROAD)
        A, B, E = (np.asarray(m) for m in (car.A, car.B, car.E))
        cd, cv = (r.ravel() for r in car.deflection_rows)
        x, dt = np.zeros(4), car.params["sample_time"] / 10
        for k, f in enumerate(sim.f):
            M = np.zeros((6, 6))  # over one road step: [x; r; r_{i+1} - r_i], the road a ramp
            M[:4, :4] = (A - B @ (car.params["spring_stiffness"] * cd + f * cv)[None, :]) * dt
            M[:4, 4:5], M[4, 5] = E * dt, 1.0
            X = sla.expm(M)
            for i in range(10 * k, 10 * k + 10):
                x = X[:4, :4] @ x + X[:4, 4] * OTHER_ROAD[i] + X[:4, 5] * (OTHER_ROAD[i + 1] - OTHER_ROAD[i])
            assert np.allclose(sim.x[k + 1], x, rtol=1e-9, atol=1e-12), (car.params["body_mass"], k)
        runs[car.params["body_mass"]] = sim
    nominal, heavy = runs[MS], runs[HEAVY.params["body_mass"]]
    body = np.abs(nominal.x[:, 1]).max()
    assert np.abs(heavy.x[:, 1] - nominal.x[:, 1]).max() > 0.01 * body
    assert not np.array_equal(heavy.f, nominal.f)


def test_a_2nd_order_table_on_the_4th_order_car_is_refused_naming_the_table():
    # Its "deflection" is the body position: the force moves it the other way than the 4th-order deflection.
    table = suspctl.load_table(suspctl.design_ogs(suspctl.QuarterCar2()).to_bytes())
    with pytest.raises(suspctl.InvalidInputError, match=r"^table: its deflection"):
        suspctl.simulate_table(HEAVY, table, np.zeros(4), 10)


def test_ride_compare_run_and_front_take_a_ride_controller():
    # Today a TypeError; a RideController runs as its f64 table, as on a car.
    ride = suspctl.design_ride(CAR, suspctl.RideLqr(frequency_weighting=False))
    table = suspctl.load_table(ride.to_bytes(dtype="f64"))
    laws = {"passive": suspctl.Passive(1500.0), "ride": ride, "table": table}
    rows = suspctl.compare(HEAVY, laws, {"C": OTHER_ROAD}, baseline="passive", skip=1.0, as_frame=False)
    by = {r["law"]: r for r in rows}
    assert {k: v for k, v in by["ride"].items() if k != "law"} == {k: v for k, v in by["table"].items() if k != "law"}
    sim = suspctl.ride.run(HEAVY, ride, np.zeros(4), OTHER_STEPS, road=OTHER_ROAD)
    assert sim.y.shape == (OTHER_STEPS, 2) and sim.mode == "semiactive"
    (point,) = suspctl.ride.front(HEAVY, lambda _: ride, [0], OTHER_ROAD, skip=1.0)
    assert point["error"] is None and point["comfort"] == by["ride"]["weighted_rms_acceleration"]
