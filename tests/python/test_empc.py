"""Explicit MPC and the raw mpQP solver from Python: closed forms, the direct-QP
verification, the published region count of the smallest benchmark, bounds,
progress, errors, simulation and plots."""

import sys

import numpy as np
import pytest
import suspctl

CAR2 = suspctl.QuarterCar2()


def test_solve_mpqp_clipped_identity_closed_form():
    # min 1/2 z'z + th'z, |z_i| <= 1: z = clip(-th), 9 regions on the box |th_i| <= 2.
    A = np.vstack([np.eye(2), -np.eye(2)])
    s = suspctl.solve_mpqp(
        np.eye(2), np.zeros(2), np.eye(2), A, np.ones(4), np.zeros((4, 2)), [[-2, 2], [-2, 2]], progress=False
    )
    assert len(s.regions) == 9 and s.report["partial"] is None
    rng = np.random.default_rng(3)
    for th in rng.uniform(-2, 2, size=(500, 2)):
        region, z = s.evaluate(th)
        assert 1 <= region <= 9 and np.allclose(z, np.clip(-th, -1, 1), atol=1e-12)
    assert s.evaluate([2.5, 0.0]) == (0, None)  # outside the box: region 0, as everywhere
    # Bad points are named errors, not a panic (a wrong length once reached nalgebra's).
    with pytest.raises(suspctl.DimensionError, match="th"):
        s.evaluate([0.1, 0.2, 0.3])
    with pytest.raises(suspctl.NonFiniteError, match="th"):
        s.evaluate([np.nan, 0.0])
    for r in s.regions:  # each region's law is the clip of its own centre
        c = np.asarray(r["centre"])
        assert np.allclose(np.asarray(r["K"]) @ c + r["k"], np.clip(-c, -1, 1), atol=1e-12)


@pytest.fixture(scope="module")
def empc2():
    return suspctl.design_empc(CAR2, 5, terminal="lqr_invariant", progress=False)


def test_smallest_benchmark_counts_each_region_once_and_verifies(empc2):
    rep = empc2.report
    assert rep["partial"] is None and rep["terminal"] == "lqr_invariant"
    # The terminal set repeats rows of the state box. The same problem with
    # each row once (numpy's dedup of the normalised rows [A, -B, b]) gives
    # the same count: a region is counted once, whichever copy is active.
    p = empc2.problem
    joint = np.hstack([p["A"], -p["B"], np.asarray(p["b"])[:, None]])
    joint /= np.linalg.norm(joint[:, :-1], axis=1)[:, None]
    _, first = np.unique(np.round(joint, 9), axis=0, return_index=True)
    keep = np.sort(first)
    assert len(keep) < len(joint)
    ta, tb = np.asarray(p["theta_A"]), np.asarray(p["theta_b"])
    box = [[-tb[np.argmin(ta[:, i])], tb[np.argmax(ta[:, i])]] for i in range(ta.shape[1])]
    once = suspctl.solve_mpqp(
        p["H"], p["f"], p["F"], p["A"][keep], np.asarray(p["b"])[keep], p["B"][keep], box, progress=False
    )
    assert len(once.regions) == rep["regions"]
    # shared/benchmarks: PPOPT's graph algorithm gives 133 regions, as did
    # this solver while it kept both copies (each such region twice).
    assert rep["regions"] < 133
    v = empc2.verify(samples=2000, seed=4)
    assert v["samples"] == 2000 and v["uncovered"] == 0 and v["conflicts"] == 0
    assert v["max_error"] <= 1e-6 * 3000.0, v
    assert rep["neighbour_pairs"] > 100 and rep["overlap_conflicts"] == 0


def test_evaluate_follows_the_region_rule(empc2):
    u, region = empc2.evaluate([0.0, 0.0])
    assert region >= 1 and abs(u) < 1e-9
    # Far outside the feasible set: the nearest law, saturated, region 0.
    u, region = empc2.evaluate([1.0, 1.0])
    assert region == 0 and abs(u) <= 3000.0
    moves = empc2.first_moves
    assert moves.shape == (empc2.report["regions"], 3)
    # One gain convention with the tables: u = c - k' x in the region holding x.
    for x in empc2.sample_feasible(50, seed=4):
        u, region = empc2.evaluate(x)
        k, c = moves[region - 1, :2], moves[region - 1, 2]
        assert u == pytest.approx(c - k @ x, abs=1e-9 * 3000.0)


def test_closed_loop_from_the_paper_state_settles(empc2):
    sim = suspctl.simulate(CAR2, empc2, CAR2.x0, 300, mode="active")
    assert sim.region[0] >= 1 and np.all(np.abs(sim.u_applied) <= 3000.0)
    assert np.abs(sim.x[-1]).max() < 1e-3 * np.abs(sim.x[0]).max()


def test_two_threads_give_the_same_partition(empc2):
    e = suspctl.design_empc(CAR2, 5, terminal="lqr_invariant", threads=2, progress=False)
    assert np.array_equal(e.first_moves, empc2.first_moves)
    assert [r["active"] for r in e.regions] == [r["active"] for r in empc2.regions]


def test_bounds_and_progress():
    seen = []
    e = suspctl.design_empc(CAR2, 10, terminal="lqr_invariant", max_regions=20, progress=seen.append)
    assert e.report["regions"] <= 20 and "max_regions" in e.report["partial"]
    assert seen and set(seen[-1]) == {"regions", "pending", "candidates", "seconds"}


def test_library_calls_draw_no_progress_by_default():
    import inspect

    for fn in (suspctl.design_empc, suspctl.design_itoc, suspctl.solve_mpqp, suspctl.design_ride):
        assert inspect.signature(fn).parameters["progress"].default is False, fn.__name__


@pytest.mark.parametrize(
    "call,exc,name",
    [
        (lambda: suspctl.design_empc(CAR2, 5, terminal="tight"), suspctl.InvalidInputError, "terminal"),
        (lambda: suspctl.design_empc(CAR2, 0), suspctl.InvalidInputError, "horizon"),
        (lambda: suspctl.design_empc(CAR2, 5, R=-1.0), suspctl.InvalidInputError, "R"),
        (lambda: suspctl.design_empc(CAR2, 5, state_box=[1.0, 0.0]), suspctl.InvalidInputError, "state_box"),
        (lambda: suspctl.design_empc(CAR2, 5, state_box=[1.0, 1.0, 1.0]), suspctl.DimensionError, "state_box"),
        (lambda: suspctl.design_empc(CAR2, 5, max_time=-1.0), suspctl.InvalidInputError, "max_time"),
        # These named internals: "theta: the parameter set has no interior", "d: every bound must be finite".
        (lambda: suspctl.design_empc(CAR2, 5, state_box=1e-12), suspctl.InvalidInputError, "state_box"),
        (lambda: suspctl.design_itoc(CAR2, state_box=-1.0), suspctl.InvalidInputError, "state_box"),
        (lambda: suspctl.design_empc(CAR2, 5, threads=0), suspctl.InvalidInputError, "threads"),
        # Negative counts are named too (the native side would raise an unnamed OverflowError).
        (lambda: suspctl.design_empc(CAR2, -1), suspctl.InvalidInputError, "horizon"),
        (lambda: suspctl.design_empc(CAR2, 5, threads=-2), suspctl.InvalidInputError, "threads"),
        # "yes" printed a TypeError at every report and carried on.
        (lambda: suspctl.design_empc(CAR2, 5, progress="yes"), suspctl.InvalidInputError, "progress"),
        # More threads than cores would only wait on each other (100,000 once hung).
        (lambda: suspctl.design_empc(CAR2, 5, threads=100_000), suspctl.InvalidInputError, "threads"),
        (lambda: suspctl.design_itoc(CAR2, threads=100_000), suspctl.InvalidInputError, "threads"),
        (lambda: suspctl.design_itoc(CAR2, N0=-1), suspctl.InvalidInputError, "N0"),
        (lambda: suspctl.design_itoc(CAR2, max_horizon=2.5), suspctl.InvalidInputError, "max_horizon"),
        (
            lambda: suspctl.solve_mpqp([[1.0]], [0.0], [[1.0]], [[1.0]], [1.0], [[0.0]], [[-1, 1]], max_regions=-1),
            suspctl.InvalidInputError,
            "max_regions",
        ),
        (
            lambda: suspctl.solve_mpqp(
                np.eye(2), [0, 0], np.eye(2), np.eye(3), [1, 1, 1], np.zeros((3, 2)), [[-1, 1], [-1, 1]]
            ),
            suspctl.DimensionError,
            "A",
        ),
        (
            lambda: suspctl.solve_mpqp(-np.eye(1), [0], [[1]], [[1]], [1], [[0]], [[-1, 1]]),
            suspctl.InvalidInputError,
            "H",
        ),
        (
            lambda: suspctl.solve_mpqp(np.eye(1), [0], [[1]], [[1]], [1], [[0]], [-1, 1]),
            suspctl.DimensionError,
            "th_box",
        ),
    ],
)
def test_bad_input_is_a_named_error(call, exc, name):
    with pytest.raises(exc, match=name):
        call()


def test_partition_plot_of_the_4th_order_cut(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from suspctl.plots import plot_regions

    e = suspctl.design_empc(suspctl.QuarterCar4(), 3, terminal="none", progress=False)
    path = tmp_path / "cut.png"
    plot_regions(e, fixed=[(2, 0.0), (3, 0.0)], path=path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    polygons = [e.cut_vertices(i, fixed=[(2, 0.0), (3, 0.0)]) for i in range(1, len(e.regions) + 1)]
    assert sum(len(p) >= 3 for p in polygons) >= 10


def test_cuts_cover_exactly_the_states_the_partition_covers():
    # Independent of the cut code: grid points of the plane x3 = x4 = 0 inside
    # some drawn polygon (matplotlib's point-in-polygon) are the points the
    # partition covers; B4-N10-T1 once made a cut stop with an LP error.
    from matplotlib.path import Path

    e = suspctl.design_empc(suspctl.QuarterCar4(), 5, terminal="lqr_invariant", progress=False)
    cut = [(2, 0.0), (3, 0.0)]
    paths = [Path(v) for v in (e.cut_vertices(i, fixed=cut) for i in range(1, len(e.regions) + 1)) if len(v) >= 3]
    assert paths
    lo, hi = np.min([p.vertices.min(0) for p in paths], 0), np.max([p.vertices.max(0) for p in paths], 0)
    g = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], 41), np.linspace(lo[1], hi[1], 37)), -1).reshape(-1, 2)
    drawn = np.any([p.contains_points(g, radius=-1e-9) for p in paths], 0)
    covered = np.array([e.evaluate([x, y, 0.0, 0.0])[1] > 0 for x, y in g])
    # Points on a drawn edge may fall either way; none deep inside may differ.
    edge = np.any([p.contains_points(g, radius=1e-6) != p.contains_points(g, radius=-1e-6) for p in paths], 0)
    assert drawn.sum() > 50
    assert np.all(drawn[~edge] == covered[~edge])


def test_feasible_samples_admit_an_input_sequence_by_lp():
    from scipy.optimize import linprog

    e = suspctl.design_empc(CAR2, 10, terminal="lqr_invariant", progress=False)
    p = e.problem
    xs = e.sample_feasible(200, seed=3)
    assert xs.shape == (200, 2) and len({tuple(x) for x in xs}) == 200
    for x in xs[::10]:
        lp = linprog(np.zeros(p["A"].shape[1]), A_ub=p["A"], b_ub=np.asarray(p["b"]) + p["B"] @ x, bounds=(None, None))
        assert lp.status == 0, x
        assert np.all(p["theta_A"] @ x <= np.asarray(p["theta_b"]) + 1e-12)
    assert all(e.evaluate(x)[1] > 0 for x in xs)


def test_merging_keeps_the_law_and_reports_counts():
    e = suspctl.design_empc(suspctl.QuarterCar4(), 5, terminal="none", progress=False)
    m = e.merge
    assert m["regions_before"] == e.report["regions"] >= m["regions_after"] > 0
    t = suspctl.load_table(e.to_bytes(dtype="f64"))
    on = e.online()
    assert m["regions_after"] == on["regions_after"] >= on["table_regions"] == t.header["regions"]
    u_max = e.report["u_max"]
    for x in e.sample_feasible(500, seed=5):
        assert abs(t.evaluate(x)[0] - e.evaluate(x)[0]) <= 1e-9 * u_max


def test_itoc_reports_its_horizon_and_a_partial_result():
    it = suspctl.design_itoc(CAR2, N0=10, progress=False)
    r = it.report
    assert r["partial"] is None and r["terminal"] == "none"
    assert r["itoc_tried"][-1][0] == r["horizon"] and r["itoc_tried"][-1][2] == 0
    assert all(esc > 0 for _, _, esc in r["itoc_tried"][:-1])
    short = suspctl.design_itoc(CAR2, N0=10, max_horizon=10, progress=False)
    assert short.report["horizon"] == 10 and "max_horizon" in short.report["partial"]
    with pytest.raises(suspctl.InvalidInputError, match="max_horizon"):
        suspctl.design_itoc(CAR2, N0=10, max_horizon=5)


def test_table_latency_is_measured_and_checks_its_input(empc2):
    t = suspctl.load_table(empc2.to_bytes(dtype="f32"))
    ns = t.latency(empc2.sample_feasible(100, seed=1), repeats=3)
    assert np.isfinite(ns) and ns > 0
    with pytest.raises(suspctl.InvalidInputError, match="X"):
        t.latency(np.zeros((0, 2)))
    with pytest.raises(suspctl.InvalidInputError, match="X"):
        t.latency(np.zeros((3, 3)))
    # Counts are bounded and named (negative ones were an unnamed OverflowError, 10**9 repeats ran without end).
    x = empc2.sample_feasible(np.int64(3), seed=1)
    assert x.shape == (3, 2) and np.isfinite(t.latency(x, repeats=np.int32(2)))
    for repeats in (-1, 0, 10**9, 2.5, True):
        with pytest.raises(suspctl.InvalidInputError, match="repeats"):
            t.latency(x, repeats=repeats)


def test_max_time_ends_a_long_design_near_it():
    # N = 100 on the 4-state car: pruning its 1,000 constraints alone once took 35 s past max_time = 3.
    import time

    t = time.perf_counter()
    try:  # a partial partition, or on a loaded machine none yet: either says the bound was hit
        why = suspctl.design_empc(suspctl.QuarterCar4(), 100, terminal="none", max_time=2.0, progress=False).report[
            "partial"
        ]
    except suspctl.NumericalError as e:
        why = str(e)
    elapsed = time.perf_counter() - t
    assert "max_time" in why
    assert elapsed < 10.0, f"{elapsed:.1f} s for max_time = 2 s"


def test_a_partial_design_writes_no_table_unless_allowed(tmp_path):
    # max_regions=1 left 186 of 200 states uncovered, and its table loaded as an ordinary one.
    e = suspctl.design_empc(CAR2, 5, terminal="lqr_invariant", max_regions=1, progress=False)
    assert "max_regions" in e.report["partial"]
    with pytest.raises(suspctl.InvalidInputError, match="allow_partial"):
        e.to_bytes(dtype="f32")
    with pytest.raises(suspctl.InvalidInputError, match="allow_partial"):
        e.export_rust(tmp_path / "t.rs")
    t = suspctl.load_table(e.to_bytes(dtype="f32", allow_partial=True))
    assert t.header["regions"] >= 1


def test_sample_counts_are_bounded_and_named(empc2):
    # 10**10 states once asked for 240 GB and aborted the interpreter.
    for bad in (-5, 10**10, 1.5):
        with pytest.raises(suspctl.InvalidInputError, match="count"):
            empc2.sample_feasible(bad)
    for bad in (-1, 0, 10**10):
        with pytest.raises(suspctl.InvalidInputError, match="samples"):
            empc2.verify(samples=bad)
    assert empc2.sample_feasible(0).shape[0] == 0


def test_report_hull_matches_scipy():
    from scipy.spatial import ConvexHull
    from suspctl._report_empc import hull

    p = np.random.default_rng(4).normal(size=(300, 2))
    h = hull(np.vstack([p, p[:5]]))  # repeated points too
    ref = ConvexHull(p)
    assert sorted(map(tuple, h)) == sorted(map(tuple, p[ref.vertices]))
    area = 0.5 * np.sum(h[:, 0] * np.roll(h[:, 1], -1) - np.roll(h[:, 0], -1) * h[:, 1])
    assert np.isclose(area, ref.volume)  # counter-clockwise


def test_progress_bar_is_a_tqdm_counter_where_tqdm_is_installed_else_one_line(monkeypatch):
    import io
    import types

    reports = [{"regions": r, "pending": p, "seconds": s} for r, p, s in [(3, 9, 0.5), (10, 4, 2.0), (25, 0, 3.0)]]
    bars = []

    class Bar:
        def __init__(self, **kw):
            self.n, self.closed, self.postfix = 0, False, None
            bars.append(self)

        def update(self, k):
            self.n += k

        def set_postfix(self, refresh=True, **kw):
            self.postfix = kw

        def close(self):
            self.closed = True

    monkeypatch.setitem(sys.modules, "tqdm", types.SimpleNamespace(tqdm=Bar))
    draw = suspctl.progress_bar(after=1.0)
    for r in reports:
        draw(r)
    # The report before `after` draws nothing; the bar counts regions and closes when none are pending.
    assert len(bars) == 1 and bars[0].n == 25 and bars[0].closed and bars[0].postfix == {"pending": 0}

    monkeypatch.setitem(sys.modules, "tqdm", None)  # import fails
    out = io.StringIO()
    draw = suspctl.progress_bar(stream=out, after=1.0)
    for r in reports:
        draw(r)
    lines = out.getvalue().split("\r")[1:]
    assert len(lines) == 2 and "10 regions" in lines[0] and lines[1].endswith("0 pending,    3.0 s\n")


def test_a_run_capped_below_its_row_count_finds_regions_of_the_full_partition_once():
    # Such a run drops only repeated rows (no LPs); its regions must still be the
    # full design's, each once: at every sampled state it covers, the same first
    # move and the same active set as the full partition, and one region at a time.
    full = suspctl.design_empc(CAR2, 5, terminal="lqr_invariant")
    capped = suspctl.design_empc(CAR2, 5, terminal="lqr_invariant", max_regions=30)
    rows = len(capped.problem["b"])
    assert capped.report["regions"] == 30 < rows and "max_regions" in capped.report["partial"]
    full_sets = {tuple(r["active"]) for r in full.regions}
    assert all(tuple(r["active"]) in full_sets for r in capped.regions)
    covered = 0
    for x in full.sample_feasible(500, seed=3):
        regions = capped.regions
        inside = [r for r in regions if np.all(np.asarray(r["A"]) @ x <= np.asarray(r["b"]) + 1e-9)]
        # Two regions may meet at a boundary, where their laws agree; a copy would hold states inside.
        moves = [(np.asarray(r["K"]) @ x + np.asarray(r["k"]))[0] for r in inside]
        assert len(inside) <= 1 or np.ptp(moves) <= 1e-9 * CAR2.params["u_max"]
        assert len(inside) <= 2
        u, region = capped.evaluate(x)
        if region:
            covered += 1
            assert abs(u - full.evaluate(x)[0]) <= 1e-9 * CAR2.params["u_max"]
    assert covered > 0
