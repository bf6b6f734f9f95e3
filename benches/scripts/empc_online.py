"""On-line benchmark of explicit MPC against solving the same QP with DAQP.

For each problem (default B2-N5-T1 and B4-N5-T1): the f32 and f64 tables'
lookup time (``TableController.latency``: timed in Rust, no Python in the
loop) and DAQP (``pip install daqp``, an optional benchmark dependency)
solving the condensed QP at the same seeded feasible states from Python,
minus the cost of an empty Python call with the same arguments, so the
ratio compares the solvers and not the interpreter. Also the largest
difference between DAQP's first move and the table's (N). Criterion
(``benches/benches/empc.rs``) gives the project's latency figures; this
script adds the DAQP ratio, which needs Python.

Run: python benches/scripts/empc_online.py [--samples 2000] [names ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import suspctl

PROBLEMS = {
    "B2-N5-T1": (2, 5, "lqr_invariant"),
    "B2-N10-T1": (2, 10, "lqr_invariant"),
    "B4-N3-T0": (4, 3, "none"),
    "B4-N3-T1": (4, 3, "lqr_invariant"),
    "B4-N5-T0": (4, 5, "none"),
    "B4-N5-T1": (4, 5, "lqr_invariant"),
    "B4-N10-T0": (4, 10, "none"),
}


def per_call_ns(fn, args_list, repeats: int = 5) -> float:
    """Median over ``repeats`` passes of the time per call, ns."""
    passes = []
    for _ in range(repeats):
        t = time.perf_counter_ns()
        for a in args_list:
            fn(*a)
        passes.append((time.perf_counter_ns() - t) / len(args_list))
    return float(np.median(passes))


def run(name: str, samples: int) -> dict:
    import daqp

    order, N, terminal = PROBLEMS[name]
    model = suspctl.QuarterCar4() if order == 4 else suspctl.QuarterCar2()
    e = suspctl.design_empc(model, N, terminal=terminal, progress=False)
    p = e.problem
    H, F, A, B = (np.ascontiguousarray(p[k], dtype=float) for k in ("H", "F", "A", "B"))
    f, b = np.asarray(p["f"], float), np.asarray(p["b"], float)
    xs = e.sample_feasible(samples, seed=2026)
    lower = np.full(len(b), -1e30)
    args = [(H, f + F @ x, A, b + B @ x, lower, np.zeros(len(b), dtype=np.int32)) for x in xs]
    u_qp = np.array([daqp.solve(*a)[0][0] for a in args])

    def empty(*_a):
        return None

    daqp_ns = per_call_ns(daqp.solve, args) - per_call_ns(empty, args)
    out = {"problem": name, "regions": e.report["regions"], "merged": e.merge["regions_after"], "daqp ns": daqp_ns}
    for dtype in ("f32", "f64"):
        t = suspctl.load_table(e.to_bytes(dtype=dtype))
        out[f"{dtype} lookup ns"] = t.latency(xs)
        out[f"{dtype} bytes"] = len(t.to_bytes())
        if dtype == "f64":
            out["max |u_table - u_daqp| N"] = float(
                np.max(
                    np.abs(
                        np.array([t.evaluate(x)[0] for x in xs]) - np.clip(u_qp, -e.report["u_max"], e.report["u_max"])
                    )
                )
            )
    out["daqp / f32"] = daqp_ns / out["f32 lookup ns"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help=f"problems (default B2-N5-T1 B4-N5-T1) among {', '.join(PROBLEMS)}")
    ap.add_argument("--samples", type=int, default=2000)
    a = ap.parse_args()
    unknown = [n for n in a.names if n not in PROBLEMS]
    if unknown:
        ap.error(f"unknown problem(s) {unknown}; choose from {', '.join(PROBLEMS)}")
    rows = [run(n, a.samples) for n in a.names or ["B2-N5-T1", "B4-N5-T1"]]
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |")


if __name__ == "__main__":
    main()
