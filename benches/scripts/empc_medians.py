"""Medians of the last explicit-MPC criterion run, and the tree's ratio to Clarabel.

Reads the estimates criterion wrote for ``cargo bench -p suspctl-benches
--bench empc`` (``<dir>/<benchmark>/new/estimates.json``) and prints, per
problem and float type, the median tree lookup, sequential search and full
step (ns), Clarabel's median on the same QP (µs) and Clarabel / tree. The
issue's targets are medians; criterion's printed "time" is a mean-type
estimate that outliers pull up. Every figure comes from the one run on disk.

Run: python benches/scripts/empc_medians.py [--dir target/criterion]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Dict, List, Optional

FLOATS = ("f32", "f64")


def medians(root: Path) -> Dict[str, float]:
    """Median point estimate (ns) of every benchmark under ``root``, by its id
    (``empc_tree_B2-N5-T1_f32``, ``empc_clarabel/B2-N5-T1_qp``, ...)."""
    out = {}
    for f in sorted(root.glob("**/new/estimates.json")):
        bench = f.parent.parent.relative_to(root).as_posix()
        out[bench] = float(json.loads(f.read_text())["median"]["point_estimate"])
    return out


def rows(m: Dict[str, float]) -> List[Dict[str, Optional[float]]]:
    """One row per problem and float type that has a tree figure."""
    out = []
    problems = sorted({k[len("empc_tree_") : -4] for k in m if k.startswith("empc_tree_")})
    for p in problems:
        qp = m.get(f"empc_clarabel/{p}_qp")
        for t in FLOATS:
            tree = m.get(f"empc_tree_{p}_{t}")
            if tree is None:
                continue
            out.append(
                {
                    "problem": p,
                    "float": t,
                    "tree ns": tree,
                    "sequential ns": m.get(f"empc_sequential_{p}_{t}"),
                    "step ns": m.get(f"empc_step_{p}_{t}"),
                    "clarabel us": None if qp is None else qp / 1e3,
                    "ratio": None if qp is None else qp / tree,
                }
            )
    return out


def table(rs: List[Dict[str, Optional[float]]]) -> str:
    """The rows as a Markdown table (``-`` where a benchmark did not run)."""
    cols = ["problem", "float", "tree ns", "sequential ns", "step ns", "clarabel us", "ratio"]

    def cell(c: str, v: object) -> str:
        if v is None:
            return "-"
        if isinstance(v, str):
            return v
        return f"{v:,.0f}x" if c == "ratio" else f"{v:,.1f}"

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(cell(c, r[c]) for c in cols) + " |" for r in rs]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, default=Path("target/criterion"), help="criterion's output directory")
    args = ap.parse_args()
    rs = rows(medians(args.dir))
    if not rs:
        raise SystemExit(
            f"no explicit-MPC estimates under {args.dir}: run `cargo bench -p suspctl-benches --bench empc` first"
        )
    print(table(rs))


if __name__ == "__main__":
    main()
