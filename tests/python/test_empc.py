"""Explicit MPC and the raw mpQP solver from Python: closed forms, the direct-QP
verification, the published region count of the smallest benchmark, bounds,
progress, errors, simulation and plots."""

import numpy as np
import pytest

import suspctl

CAR2 = suspctl.QuarterCar2()


def test_solve_mpqp_clipped_identity_closed_form():
    # min 1/2 z'z + th'z, |z_i| <= 1: z = clip(-th), 9 regions on the box |th_i| <= 2.
    A = np.vstack([np.eye(2), -np.eye(2)])
    s = suspctl.solve_mpqp(np.eye(2), np.zeros(2), np.eye(2), A, np.ones(4), np.zeros((4, 2)), [[-2, 2], [-2, 2]], progress=False)
    assert len(s.regions) == 9 and s.report["partial"] is None
    rng = np.random.default_rng(3)
    for th in rng.uniform(-2, 2, size=(500, 2)):
        region, z = s.evaluate(th)
        assert region is not None and np.allclose(z, np.clip(-th, -1, 1), atol=1e-12)
    for r in s.regions:  # each region's law is the clip of its own centre
        c = np.asarray(r["centre"])
        assert np.allclose(np.asarray(r["K"]) @ c + r["k"], np.clip(-c, -1, 1), atol=1e-12)


@pytest.fixture(scope="module")
def empc2():
    return suspctl.design_empc(CAR2, 5, terminal="lqr_invariant", progress=False)


def test_smallest_benchmark_matches_the_published_count_and_verifies(empc2):
    rep = empc2.report
    # shared/benchmarks: PPOPT's graph algorithm gives 133 regions for B2-N5-T1.
    assert rep["regions"] == 133 and rep["partial"] is None and rep["terminal"] == "lqr_invariant"
    v = empc2.verify(2000, seed=4)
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
    assert moves.shape == (133, 3)


def test_closed_loop_from_the_paper_state_settles(empc2):
    sim = suspctl.simulate(CAR2, empc2, CAR2.x0, 300, "active")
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


@pytest.mark.parametrize(
    "call,exc,name",
    [
        (lambda: suspctl.design_empc(CAR2, 5, terminal="tight"), suspctl.InvalidInputError, "terminal"),
        (lambda: suspctl.design_empc(CAR2, 0), suspctl.InvalidInputError, "N"),
        (lambda: suspctl.design_empc(CAR2, 5, R=-1.0), suspctl.InvalidInputError, "R"),
        (lambda: suspctl.design_empc(CAR2, 5, state_box=[1.0, 0.0]), suspctl.InvalidInputError, "state_box"),
        (lambda: suspctl.design_empc(CAR2, 5, max_time=-1.0), suspctl.InvalidInputError, "max_time"),
        (lambda: suspctl.design_empc(CAR2, 5, threads=0), suspctl.InvalidInputError, "threads"),
        (lambda: suspctl.solve_mpqp(np.eye(2), [0, 0], np.eye(2), np.eye(3), [1, 1, 1], np.zeros((3, 2)), [[-1, 1], [-1, 1]]), suspctl.DimensionError, "A"),
        (lambda: suspctl.solve_mpqp(-np.eye(1), [0], [[1]], [[1]], [1], [[0]], [[-1, 1]]), suspctl.InvalidInputError, "H"),
        (lambda: suspctl.solve_mpqp(np.eye(1), [0], [[1]], [[1]], [1], [[0]], [-1, 1]), suspctl.DimensionError, "th_box"),
    ],
)
def test_bad_input_is_a_named_error(call, exc, name):
    with pytest.raises(exc, match=name):
        call()


def test_partition_plot_of_the_4th_order_cut(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from suspctl.plots import plot_regions

    e = suspctl.design_empc(suspctl.QuarterCar4(), 3, progress=False)
    path = tmp_path / "cut.png"
    plot_regions(e, fixed=[(2, 0.0), (3, 0.0)], path=path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    polygons = [e.cut_vertices(i, [(2, 0.0), (3, 0.0)]) for i in range(1, len(e.regions) + 1)]
    assert sum(len(p) >= 3 for p in polygons) >= 10
