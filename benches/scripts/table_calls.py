"""Cost of one ``TableController`` call from Python, by table size.

A ``TableController`` parses and validates its bytes once, at
``load_table``; each ``evaluate`` and ``step`` then pays only the Python
call and the lookup. This script times both per call (median of passes
over seeded states) on an OGS table, a dVSC table and explicit-MPC tables
of growing size, and gives each against the OGS table's.

Run: python benches/scripts/table_calls.py [--samples 2000] [names ...]
(default B2-N5-T1 B4-N3-T0 B4-N3-T1 B4-N5-T1 B4-N10-T0; B4-N10-T0 designs in about a minute)
"""

from __future__ import annotations

import argparse

import numpy as np
import suspctl

# The benchmark problems (name: order, horizon, terminal) and the timing, shared with empc_online.py.
from empc_online import PROBLEMS, per_call_ns

DEFAULT = ["B2-N5-T1", "B4-N3-T0", "B4-N3-T1", "B4-N5-T1", "B4-N10-T0"]


def per_call_us(fn, args) -> float:
    """Median over 7 passes of the time of ``fn(a)`` per ``a`` in ``args``, us."""
    return per_call_ns(fn, [(a,) for a in args], repeats=7) / 1e3


def row(name: str, table, xs: np.ndarray, ys: np.ndarray) -> dict:
    """Per-call times of one table at states ``xs`` and measurements ``ys``."""
    return {
        "table": name,
        "bytes": table.header["bytes"],
        "regions": table.header["regions"],
        "evaluate_us": per_call_us(table.evaluate, xs),
        "step_us": per_call_us(table.step, ys),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("names", nargs="*", default=DEFAULT)
    args = ap.parse_args()
    rng = np.random.default_rng(2026)
    car = suspctl.QuarterCar4()
    # States within the OGS region set; measurements of the same scale.
    xs4 = rng.uniform(-1, 1, (args.samples, 4)) * np.array([0.02, 0.5, 0.005, 0.5])
    ys = rng.uniform(-1, 1, (args.samples, 2)) * np.array([0.02, 0.5])
    rows = [
        row("OGS QuarterCar4", suspctl.load_table(suspctl.design_ogs(car).to_bytes()), xs4, ys),
        row("dVSC QuarterCar4", suspctl.load_table(suspctl.design_dvsc(car).to_bytes()), xs4, ys),
    ]
    for name in args.names:
        order, N, terminal = PROBLEMS[name]
        model = car if order == 4 else suspctl.QuarterCar2()
        e = suspctl.design_empc(model, N, terminal=terminal)
        xs = e.sample_feasible(args.samples, seed=2026)
        for dtype in ("f64", "f32"):
            t = suspctl.load_table(e.to_bytes(dtype=dtype))
            rows.append(row(f"eMPC {name} {dtype}", t, xs, ys[:, : len(t.header["sensors"])]))
    base = rows[0]
    print("| table | bytes | regions | evaluate, us | x OGS | step, us | x OGS |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['table']} | {r['bytes']:,} | {r['regions']:,} | {r['evaluate_us']:.2f} "
            f"| {r['evaluate_us'] / base['evaluate_us']:.2f} | {r['step_us']:.2f} "
            f"| {r['step_us'] / base['step_us']:.2f} |"
        )


if __name__ == "__main__":
    main()
