"""The explicit-MPC part of ``suspctl reproduce`` (paper §6): the partitions
(Figs. 2-5), merging, the feasible-set growth check, the ITOC, the
trajectories of OGS, dVSC and eMPC (Figs. 7-9) and a comparison table of
the three methods."""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass
from pathlib import Path
from time import perf_counter
from typing import Any, Callable, Dict, List, Tuple

import numpy as np

from . import QuarterCar2, QuarterCar4, design_empc, design_itoc, load_table, simulate
from .plots import plot_regions, plot_time

#: The paper's cut through the 4th-order partitions (Figs. 2, 3, 5).
CUT = [(2, 0.0), (3, 0.0)]
TERMINALS = ("none", "lqr_invariant")


@dataclass(frozen=True)
class Plan:
    """Horizons (samples) the eMPC report designs; the quick plan takes smaller ones."""

    #: 2nd-order FTOC with terminal lqr_invariant (the paper's Fig. 4c: N = 10).
    order2: int
    #: 4th-order FTOC horizons (short, long), both terminal options (Fig. 2: 10, 15).
    order4: Tuple[int, int]
    #: Starting horizon of the ITOC per model order (its X0 is the lqr_invariant set there).
    itoc: Dict[int, int]
    #: Largest ITOC horizon tried before the result is reported partial.
    itoc_max: int
    #: Seeded feasible states for the growth check and the latency.
    samples: int


FULL = Plan(order2=10, order4=(10, 15), itoc={2: 10, 4: 10}, itoc_max=40, samples=10_000)
QUICK = Plan(order2=5, order4=(3, 5), itoc={2: 10, 4: 3}, itoc_max=40, samples=2_000)


def say(text: str) -> None:
    """One progress line on stderr (the report's long steps)."""
    print(text, file=sys.stderr, flush=True)


def timed(fn: Callable[[], Any]) -> Tuple[Any, float]:
    """``fn()`` and its wall time, s."""
    t = perf_counter()
    value = fn()
    return value, perf_counter() - t


def lost(short: Any, long: Any, samples: int) -> Tuple[int, int]:
    """Seeded states feasible for ``short`` and outside ``long``'s partition."""
    xs = short.sample_feasible(samples, seed=2026)
    return len(xs), sum(long.evaluate(x)[1] == 0 for x in xs)


def latency_ns(ctrl: Any, states: np.ndarray) -> Tuple[float, int]:
    """Median lookup time of the f32 table over ``states`` (ns) and the table's bytes."""
    table = load_table(ctrl.to_bytes(dtype="f32"))
    return table.latency(states), len(table.to_bytes())


#: ``classical[order]`` maps "OGS" and "dVSC" to (controller, design s).
Classical = Dict[int, Dict[str, Tuple[Any, float]]]
#: Per model order, the simulation of each (law, mode).
Runs = Dict[int, Dict[Tuple[str, str], Any]]
#: A model the comparison runs: (order, model, its eMPC).
Case = Tuple[int, Any, Any]


def empc_report(out: Path, classical: Classical, plan: Plan, steps: int, summarize: Callable) -> str:
    """Design, plot and compare; returns the report's Markdown section.

    ``classical[order]`` maps "OGS" and "dVSC" to (controller, design s).
    """
    lines = ["\n# Explicit MPC (paper §6)\n"]
    designs: List[Dict[str, Any]] = []
    car2, car4 = QuarterCar2(), QuarterCar4()
    e2 = order2_ftoc(out, car2, plan, steps, designs)
    itoc = itoc_runs((car2, car4), plan)
    e4 = order4_ftoc(out, car4, plan, designs)
    x0_by_order = itoc_figures(out, itoc, x0_sets((car2, car4), plan, e2, e4))
    lines += partitions_section(designs)
    lines += growth_section(e4, plan)
    lines += itoc_section(itoc, plan)
    lines.append(itoc_check(car2, itoc[2][0], x0_by_order[2], plan.samples))
    e4_run = e4[(plan.order4[0], "lqr_invariant")]
    cases = ((2, car2, e2), (4, car4, e4_run))
    runs = trajectories(out, classical, cases, plan, steps)
    lines += comparison_section(classical, designs, runs, cases, plan, steps, summarize)
    return "\n".join(lines) + "\n"


def design(designs: List[Dict[str, Any]], model: Any, N: int, terminal: str) -> Any:
    """The FTOC of ``model`` at horizon ``N``, its sizes and times appended to ``designs``."""
    say(f"eMPC: order {model.order}, N = {N}, terminal {terminal} ...")
    e, s = timed(lambda: design_empc(model, N, terminal=terminal, progress=True))
    m = e.merge
    designs.append(
        {
            "model": f"order {model.order}",
            "N": N,
            "terminal": terminal,
            "regions": e.report["regions"],
            "merged": m["regions_after"],
            "design s": s,
            "merge s": m["seconds"],
            "partial": e.report["partial"] or "-",
        }
    )
    return e


def order2_ftoc(out: Path, car2: Any, plan: Plan, steps: int, designs: List[Dict[str, Any]]) -> Any:
    """The 2nd-order FTOC (Fig. 4c) and its partition with the active run from x0."""
    e2 = design(designs, car2, plan.order2, "lqr_invariant")
    sim2 = simulate(car2, e2, car2.x0, steps, mode="active")
    plot_regions(
        e2,
        None,
        f"order 2, FTOC N = {plan.order2}, lqr_invariant: {e2.report['regions']} regions",
        out / "empc_order2_partition.png",
        sim2.x,
    )
    return e2


def itoc_runs(models: Tuple[Any, ...], plan: Plan) -> Dict[int, Tuple[Any, float]]:
    """Per model order, the ITOC from the plan's N0 and its design time, s."""
    itoc = {}
    for model in models:
        n0 = plan.itoc[model.order]
        say(f"ITOC: order {model.order} from N0 = {n0} (up to {plan.itoc_max}) ...")
        it, s = timed(
            functools.partial(design_itoc, model, N0=n0, max_horizon=plan.itoc_max, max_time=600.0, progress=True)
        )
        itoc[model.order] = (it, s)
    return itoc


def order4_ftoc(out: Path, car4: Any, plan: Plan, designs: List[Dict[str, Any]]) -> Dict[Tuple[int, str], Any]:
    """The 4th-order FTOC at both horizons with both terminal options (Fig. 2), each plotted on the cut."""
    e4 = {(N, t): design(designs, car4, N, t) for t in TERMINALS for N in plan.order4}
    for (N, t), e in e4.items():
        plot_regions(
            e,
            CUT,
            f"order 4, FTOC N = {N}, {t}: {e.report['regions']} regions, cut x3 = x4 = 0",
            out / f"empc_order4_N{N}_{t}.png",
        )
    return e4


def x0_sets(models: Tuple[Any, ...], plan: Plan, e2: Any, e4: Dict[Tuple[int, str], Any]) -> Dict[int, Any]:
    """Per model order, the ITOC's X0: the lqr_invariant design at N0, one the report has if it can."""
    known = {(2, plan.order2): e2, **{(4, N): e for (N, t), e in e4.items() if t == "lqr_invariant"}}
    return {
        m.order: known.get((m.order, plan.itoc[m.order]))
        or design_empc(m, plan.itoc[m.order], terminal="lqr_invariant", progress=False)
        for m in models
    }


def itoc_figures(out: Path, itoc: Dict[int, Tuple[Any, float]], x0: Dict[int, Any]) -> Dict[int, Any]:
    """Each ITOC's partition with its X0 outlined, where the ITOC holds (Fig. 3); returns ``x0``."""
    import matplotlib.pyplot as plt

    for order, (it, _) in itoc.items():
        r = it.report
        fig = plot_regions(
            it,
            CUT if order == 4 else None,
            f"ITOC, order {order}: N = {r['horizon']}, {r['regions']} regions; X0 outlined"
            + (" (PARTIAL)" if r["partial"] else ""),
        )
        outline(fig.axes[0], x0[order], order)
        fig.savefig(out / f"itoc_order{order}.png", dpi=110)
        plt.close(fig)
    return x0


def partitions_section(designs: List[Dict[str, Any]]) -> List[str]:
    """The table of every FTOC's regions, merged regions and times."""
    return [
        "## Partitions, merging and offline time\n",
        "Regions of the exact partition, regions after merging neighbours with the same law "
        "(u unchanged), and the design time on this machine. Figures: `empc_order2_partition.png` "
        "(Fig. 4c), `empc_order4_N*_*.png` (Fig. 2, cut at x3 = x4 = 0), `itoc_order*.png` (Fig. 3).\n",
        table(designs),
    ]


def growth_section(e4: Dict[Tuple[int, str], Any], plan: Plan) -> List[str]:
    """The feasible-set growth check (§6.1): states feasible at the shorter 4th-order horizon lost at the longer."""
    lines = [
        "## Feasible-set growth (§6.1)\n",
        f"{plan.samples} seeded states feasible at the shorter horizon, checked at the longer one. With the "
        "lqr_invariant terminal set the feasible set can only grow with N (none may be lost); without it, it "
        "can only shrink towards the controllable set from the outside (the paper's Fig. 2a-b).\n",
        "| terminal | feasible at N = %d | not feasible at N = %d |" % plan.order4,
        "|---|---|---|",
    ]
    for t in TERMINALS:
        n, k = lost(e4[(plan.order4[0], t)], e4[(plan.order4[1], t)], plan.samples)
        lines.append(f"| {t} | {n} | {k} |")
    return lines


def itoc_section(itoc: Dict[int, Tuple[Any, float]], plan: Plan) -> List[str]:
    """The table of the ITOC runs: horizon reached, regions and the horizons tried."""
    lines = [
        "\n## Infinite horizon (ITOC)\n",
        "Horizons grow from N0 until on every region the optimal x_N stays in the LQR maximal "
        "admissible set, over X0 = the lqr_invariant feasible set at N0 "
        f"(N0 = {plan.itoc[2]} for order 2, {plan.itoc[4]} for order 4). The controller is the FTOC "
        "without terminal set at that horizon; it is the infinite-horizon one on X0.\n",
        "| model | horizon | regions | tried (N, regions, escaping) | design s | partial |",
        "|---|---|---|---|---|---|",
    ]
    for order, (it, s) in itoc.items():
        r = it.report
        tried = ", ".join(f"({a}, {b}, {c})" for a, b, c in r["itoc_tried"])
        lines.append(f"| order {order} | {r['horizon']} | {r['regions']} | {tried} | {s:.1f} | {r['partial'] or '-'} |")
    return lines


def itoc_check(car2: Any, it2: Any, x0: Any, samples: int) -> str:
    """The 2nd-order ITOC law is the infinite-horizon one on X0: 5 more steps change no move."""
    h = it2.report["horizon"]
    longer = design_empc(car2, h + 5, terminal="none", progress=False)
    xs = x0.sample_feasible(samples, seed=7)
    gap = max(abs(it2.evaluate(x)[0] - longer.evaluate(x)[0]) for x in xs)
    return (
        f"\nOrder 2: at {len(xs)} seeded states of X0 the ITOC law (N = {h}) and the FTOC law at N = {h + 5} "
        f"differ by at most {gap:.2e} N (u_max = {it2.report['u_max']:g} N).\n"
    )


def trajectories(out: Path, classical: Classical, cases: Tuple[Case, ...], plan: Plan, steps: int) -> Runs:
    """Per case, the runs of OGS, dVSC and eMPC from x0, active and semiactive; plotted as Figs. 7-9."""
    x0 = {order: model.x0 for order, model, _ in cases}
    name4 = f"eMPC N = {plan.order4[0]}, lqr_invariant"
    runs = {}
    for order, model, e in cases:
        laws = {"OGS": classical[order]["OGS"][0], "dVSC": classical[order]["dVSC"][0], "eMPC": e}
        runs[order] = {
            (law, mode): simulate(model, c, model.x0, steps, mode=mode)
            for law, c in laws.items()
            for mode in ("active", "semiactive")
        }
    r2, r4 = runs[2], runs[4]
    plot_time(
        {law: r2[(law, "active")] for law in ("OGS", "dVSC", "eMPC")},
        2,
        f"Fig. 7: active suspension, order 2, x0 = {x0[2]}",
        out / "fig7_order2_active.png",
    )
    for fig, other in ((8, "OGS"), (9, "dVSC")):
        plot_time(
            {f"{law} {mode}": r4[(law, mode)] for law in (other, "eMPC") for mode in ("active", "semiactive")},
            4,
            f"Fig. {fig}: order 4, {other} and {name4}, x0 = {x0[4]}",
            out / f"fig{fig}_order4_{other.lower()}_empc.png",
        )
    return runs


def comparison_section(
    classical: Classical,
    designs: List[Dict[str, Any]],
    runs: Runs,
    cases: Tuple[Case, ...],
    plan: Plan,
    steps: int,
    summarize: Callable,
) -> List[str]:
    """The comparison of the three methods: regions, offline time, lookup time and bytes, and the semiactive runs."""
    rows = []
    for order, model, e in cases:
        states = e.sample_feasible(plan.samples, seed=11)
        entries = [
            ("OGS", *classical[order]["OGS"]),
            ("dVSC", *classical[order]["dVSC"]),
            (f"eMPC N = {e.report['horizon']}", e, designs_time(designs, order, e)),
        ]
        for name, ctrl, secs in entries:
            ns, size = latency_ns(ctrl, states)
            regions = (
                e.merge["regions_after"] if ctrl is e else len(getattr(ctrl, "regions", getattr(ctrl, "levels", [])))
            )
            stored = e.online()["table_regions"] if ctrl is e else regions
            s = summarize(runs[order][(name.split(" ")[0], "semiactive")], order, model.params["u_max"])
            rows.append(
                {
                    "model": f"order {order}",
                    "method": name,
                    "regions": regions,
                    "table regions": stored,
                    "offline s": secs,
                    "lookup ns (f32 table)": ns,
                    "table bytes (f32)": size,
                    "settle 1 mm [s]": s["settle 1 mm [s]"],
                    "max |u| [N]": s["max |u| [N]"],
                }
            )
    return [
        "## Comparison of the three methods\n",
        f"Semiactive runs from the paper's x0 ({steps} samples of 0.01 s); eMPC regions after merging, and those "
        "its table stores (the ones meeting one half: the law is odd, so the table looks x up at -x there). Lookup: "
        f"median over {plan.samples} seeded states feasible for the eMPC, timed in Rust on the f32 table "
        "(`TableController.latency`; the criterion benches give the project's figures). Figures: "
        "`fig7_order2_active.png`, `fig8_order4_ogs_empc.png`, `fig9_order4_dvsc_empc.png`.\n",
        table(rows),
    ]


def outline(ax: Any, x0: Any, order: int) -> None:
    """Draws on ``ax`` the boundary of the feasible set of ``x0`` (an
    EmpcController) in the plotted plane (4th order: x3 = x4 = 0): the set
    is convex, so its cut is the convex hull of its regions' cut vertices."""
    cut = CUT if order == 4 else None
    pts = [v for i in range(1, len(x0.regions) + 1) for v in x0.cut_vertices(i, fixed=cut)]
    if len(pts) >= 3:
        h = hull(np.array(pts))
        ax.plot(*np.vstack([h, h[:1]]).T, "k-", lw=1.5)


def hull(p: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    p = np.unique(p, axis=0)

    def half(points: Any) -> List[Any]:
        out: List[Any] = []
        for q in points:
            while (
                len(out) >= 2
                and (out[-1][0] - out[-2][0]) * (q[1] - out[-2][1]) - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])
                <= 0
            ):
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def designs_time(designs: List[Dict[str, Any]], order: int, e: Any) -> float:
    """Design time (s) recorded for ``e``."""
    r = e.report
    return next(
        d["design s"]
        for d in designs
        if d["model"] == f"order {order}" and d["N"] == r["horizon"] and d["terminal"] == r["terminal"]
    )


def table(rows: List[Dict[str, Any]]) -> str:
    """Rows of equal keys as a Markdown table."""
    keys = list(rows[0])
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    return (
        "\n".join(
            ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
            + ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
        )
        + "\n"
    )
