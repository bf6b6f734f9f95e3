"""Real-damper table: laws (run as laws, with the state they need) on the ideal, valve (5, 10, 20 ms) and MR cars."""

import sys
import time

import numpy as np
import suspctl

duration = float(sys.argv[1]) if len(sys.argv) > 1 else 64.0
for T in (0.01, 0.002):
    nominal = suspctl.QuarterCar4(sample_time=T)
    road = suspctl.iso8608_road("C", 20.0, duration, 0.0005 if T == 0.002 else 0.001, seed=1)
    base = suspctl.compare(nominal, {"p": suspctl.Passive(1500.0)}, {"C": road}, as_frame=False)[0]
    p = nominal.params
    crossover = float(np.sqrt(2 * p["spring_stiffness"] / p["body_mass"]))
    laws = {
        "passive 1200": suspctl.Passive(1200.0),
        "skyhook two-state": suspctl.SemiactiveLaw(nominal, "skyhook_two_state"),
        "mixed SH-ADD": suspctl.SemiactiveLaw(nominal, "mixed_sh_add", crossover=crossover),
    }
    cars = (
        [("ideal", None)]
        + [(f"valve {int(t * 1000)} ms", suspctl.ValveDamper.cdc(tau=t)) for t in (0.005, 0.01, 0.02)]
        + [("MR plant", suspctl.MrDamper())]
    )
    print(
        f"## {1 / T:.0f} Hz, class C, 20 m/s, {duration:g} s (comfort @ road holding, relative to the ideal passive 1500)"
    )
    print("| law | " + " | ".join(n for n, _ in cars) + " |")
    print("|---|" + "---|" * len(cars))
    table = {name: [] for name in laws}
    for cname, d in cars:
        car = suspctl.QuarterCar4(sample_time=T, damper=d)
        t0 = time.time()
        for r in suspctl.compare(car, laws, {"C": road}, as_frame=False):
            table[r["law"]].append(
                f"{r['weighted_rms_acceleration'] / base['weighted_rms_acceleration']:.3f} @ {r['rms_tyre_load'] / base['rms_tyre_load']:.3f}"
            )
        print(f"<!-- {cname}: {time.time() - t0:.1f} s -->", file=sys.stderr)
    for name, cells in table.items():
        print(f"| {name} | " + " | ".join(cells) + " |")
