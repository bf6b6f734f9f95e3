"""The real-damper table: each law on the ideal damper, the shipped valve at 5, 10 and 20 ms, and the MR plant.

Laws run as laws; the designs run as their f64 tables (commanding the valve's current), made for
the car with the valve at that lag ("lag-aware": the ride LQR models it, without Wk since a table
holds 8 states) or without lag ("blind"). Cells: comfort (Wk RMS) @ RMS dynamic tyre load, both
relative to the ideal passive 1500 N s/m on the ideal car. Usage: real_dampers.py [seconds] [rate Hz].
"""

import sys

import numpy as np
import suspctl

duration = float(sys.argv[1]) if len(sys.argv) > 1 else 64.0
rate = float(sys.argv[2]) if len(sys.argv) > 2 else 100.0
T = 1.0 / rate
road = suspctl.iso8608_road("C", 20.0, duration, min(0.001, T / 4), seed=1)
ideal = suspctl.QuarterCar4(sample_time=T)
base = suspctl.compare(ideal, {"p": suspctl.Passive(1500.0)}, {"C": road}, as_frame=False)[0]
p = ideal.params
crossover = float(np.sqrt(2 * p["spring_stiffness"] / p["body_mass"]))
accelerometer = suspctl.RideObserver(sensors=["deflection", "body_velocity", "wheel_acceleration"])


def designs(car, aware):
    """The table designs made for ``car``; the ride LQR without Wk where it models the lag."""
    wk = not aware
    out = {}
    for rh in (8.94e-6, 5e-5):
        weights = suspctl.RideWeights(road_holding=rh)
        try:
            d = suspctl.design_ride(
                car, suspctl.RideLqr(frequency_weighting=wk), weights=weights, observer=accelerometer
            )
        except suspctl.NotStabilisableError as e:
            print(f"ride LQR rh={rh:g} on {car.damper!r} at {rate:g} Hz: {e}", file=sys.stderr)
            continue
        out[f"ride LQR + wheel acc. rh={rh:g}"] = d
    out["OGS (paper)"] = suspctl.design_ogs(car)
    return {k: suspctl.load_table(v.to_bytes(dtype="f64")) for k, v in out.items()}


laws = {
    "passive 1200": suspctl.Passive(1200.0),
    "skyhook two-state": suspctl.SemiactiveLaw(ideal, "skyhook_two_state"),
    "mixed SH-ADD": suspctl.SemiactiveLaw(ideal, "mixed_sh_add", crossover=crossover),
}
plants = [("ideal", None, None)]
plants += [(f"valve {t * 1000:g} ms", suspctl.ValveDamper.cdc(tau=t), t) for t in (0.005, 0.01, 0.02)]
plants += [("MR plant", suspctl.MrDamper(), 0.01)]
rows = {}
for name, damper, tau in plants:
    car = suspctl.QuarterCar4(sample_time=T, damper=damper)
    run = dict(laws)
    if damper is None:
        run.update({f"{k} (ideal design)": v for k, v in designs(ideal, False).items()})
    else:
        # The MR plant runs the designs made for its ECU's valve.
        valve = damper if isinstance(damper, suspctl.ValveDamper) else damper.ecu
        run.update(
            {
                f"{k} blind": v
                for k, v in designs(suspctl.QuarterCar4(sample_time=T, damper=valve.with_lag(tau=0.0)), False).items()
            }
        )
        run.update(
            {
                f"{k} lag-aware": v
                for k, v in designs(suspctl.QuarterCar4(sample_time=T, damper=valve.with_lag(tau=tau)), True).items()
            }
        )
    for r in suspctl.compare(car, run, {"C": road}, as_frame=False):
        cell = f"{r['weighted_rms_acceleration'] / base['weighted_rms_acceleration']:.3f} @ {r['rms_tyre_load'] / base['rms_tyre_load']:.3f}"
        key = r["law"].replace(" (ideal design)", " blind")
        rows.setdefault(key, {})[name] = cell
        if damper is None and key.endswith(" blind"):
            rows.setdefault(key.replace(" blind", " lag-aware"), {})[name] = cell
print(f"{rate:g} Hz, class C at 20 m/s, {duration:g} s, seed 1")
print("| law | " + " | ".join(n for n, _, _ in plants) + " |")
print("|---|" + "---|" * len(plants))
for law, cells in rows.items():
    print(f"| {law} | " + " | ".join(cells.get(n, "") for n, _, _ in plants) + " |")
