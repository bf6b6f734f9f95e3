"""Tables from Python: round trip, rejection, the firmware's bit-identical commands, f32 accuracy."""

import ctypes
import os
from pathlib import Path

import numpy as np
import pytest
import suspctl
from reference import empc_law, switching_law

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "tests" / "embedded" / "target" / "release" / "libsuspctl_embedded_check.so"
#: Map-free tables, measurements and the commands the core gave before the valve map (commit 0dd2ddd).
BEFORE_THE_VALVE_MAP = Path(__file__).resolve().parent / "data" / "map_free_commands.npz"
MODELS = {"order2": suspctl.QuarterCar2(), "order4": suspctl.QuarterCar4()}


@pytest.fixture(scope="module")
def designs():
    out = {}
    for name, model in MODELS.items():
        out[f"ogs_{name}"] = (model, suspctl.design_ogs(model))
        out[f"dvsc_{name}"] = (model, suspctl.design_dvsc(model, time="discrete"))
    return out


def C(model):
    return np.array([[1.0, -1.0, 0, 0], [0, 0, 0, 1.0]]) if model.order == 4 else np.eye(2)


def test_round_trip_and_header(designs):
    for name, (model, ctrl) in designs.items():
        for dtype in ("f32", "f64"):
            t = suspctl.load_table(ctrl.to_bytes(dtype=dtype))
            h = t.header
            assert h["dtype"] == dtype and h["order"] == model.order
            assert h["law"] == ("polytopes" if name.startswith("ogs") else "ellipsoids")
            assert h["regions"] == (len(ctrl.regions) if name.startswith("ogs") else len(ctrl.levels))


def test_step_is_the_papers_rule_on_the_designs_regions_with_a_perfect_estimate(designs):
    # The reference is the rule applied in numpy to the design's own regions and gains, not the core's code.
    rng = np.random.default_rng(3)
    checked = 0
    for model, ctrl in designs.values():
        t = suspctl.load_table(ctrl.to_bytes(dtype="f64"))
        for _ in range(50):
            x = np.array(model.x0) * rng.uniform(-1, 1)
            u_rule, region_rule, near = switching_law(ctrl, x, model.params["u_max"])
            if near:
                continue
            t.reset(x_hat=x)
            f, u, region, status, current = t.step(C(model) @ x)
            assert u == pytest.approx(u_rule, abs=1e-9 * model.params["u_max"])
            assert region == region_rule and 800 <= f <= 3000
            assert current == 0.0  # no valve map: the table commands the coefficient
            checked += 1
    assert checked > 150


def test_corrupt_tables_are_rejected_with_a_reason(designs):
    blob = bytearray(designs["ogs_order2"][1].to_bytes())
    with pytest.raises(suspctl.InvalidInputError, match="truncated"):
        suspctl.load_table(bytes(blob[:-1]))
    bad = bytearray(blob)
    bad[100] ^= 0x10
    with pytest.raises(suspctl.InvalidInputError, match="checksum"):
        suspctl.load_table(bytes(bad))
    with pytest.raises(suspctl.InvalidInputError, match="magic"):
        suspctl.load_table(b"NOTATABL" + bytes(blob[8:]))
    with pytest.raises(suspctl.InvalidInputError, match="dtype"):
        designs["ogs_order2"][1].to_bytes(dtype="f16")
    with pytest.raises(suspctl.DimensionError, match="y"):
        suspctl.load_table(bytes(blob)).step([0.0, 0.0, 0.0])


def test_non_finite_measurement_is_flagged(designs):
    t = suspctl.load_table(designs["dvsc_order4"][1].to_bytes())
    f, u, region, status, current = t.step([np.nan, 0.0])
    assert (f, u, region, status, current) == (3000.0, 0.0, 0, 2, 0.0)
    assert np.all(np.isfinite(t.x_hat))


def test_export_rust_writes_the_bytes(designs, tmp_path):
    _, ctrl = designs["ogs_order2"]
    path = ctrl.export_rust(tmp_path / "table.rs", name="ogs2", dtype="f32")
    src = Path(path).read_text()
    assert src.count("0x") == len(ctrl.to_bytes(dtype="f32")) and "pub fn ogs2()" in src


def test_table_in_the_loop_settles_within_bounds(designs):
    for name, (model, ctrl) in designs.items():
        t = suspctl.load_table(ctrl.to_bytes(dtype="f64"))
        sim = suspctl.simulate_table(model, t, model.x0, 500)
        assert sim.mode == "semiactive" == t.header["mode"]
        assert np.all((sim.f >= 800) & (sim.f <= 3000)) and np.all(np.abs(sim.u_target) <= 3000)
        assert np.abs(sim.x[-1]).max() < 0.05 * np.abs(sim.x[0]).max(), name


def sequences(rng, model, count, length):
    """Seeded measurement sequences: decaying responses, noise, and a few faults."""
    base = C(model) @ np.array(model.x0)
    decay = np.exp(-np.arange(length) / 30.0)[:, None]
    Y = base[None, None, :] * decay[None] * rng.uniform(-1.5, 1.5, (count, 1, 2))
    Y = Y + rng.normal(0, [1e-4, 1e-3], (count, length, 2))
    faults = rng.random((count, length)) < 0.002
    Y[faults, rng.integers(0, 2, faults.sum())] = np.nan
    return Y


@pytest.mark.skipif(
    not FIRMWARE.exists() and os.environ.get("SUSPCTL_REQUIRE_FIRMWARE") != "1",
    reason="build tests/embedded first (tests/run_all.sh does)",
)
def test_firmware_gives_bit_identical_commands(designs):
    assert FIRMWARE.exists(), f"{FIRMWARE} missing"
    fw = ctypes.CDLL(str(FIRMWARE))
    fw.suspctl_fw_run_f64.restype = ctypes.c_int
    assert fw.suspctl_fw_selftest(ctypes.c_uint32(1000)) == 0
    rng = np.random.default_rng(2026)
    total = 0
    for name, (model, ctrl) in designs.items():
        total += firmware_matches(fw, ctrl.to_bytes(dtype="f64"), sequences(rng, model, 2500, 40), name)
    assert total == 10_000


def firmware_matches(fw, blob, seqs, name):
    """Runs every sequence through the firmware and the Python TableController; bit-identical rows."""
    buf = (ctypes.c_uint64 * ((len(blob) + 7) // 8))()
    ctypes.memmove(buf, blob, len(blob))
    for seq in seqs:
        py = suspctl.load_table(blob).run(seq)
        out = np.zeros((len(seq), 4))
        ys = np.ascontiguousarray(seq, dtype=np.float64)
        rc = fw.suspctl_fw_run_f64(
            buf,
            ctypes.c_size_t(len(blob)),
            ys.ctypes.data_as(ctypes.c_void_p),
            ctypes.c_size_t(len(seq)),
            out.ctypes.data_as(ctypes.c_void_p),
        )
        assert rc == 0
        got = np.column_stack([py["f"], py["u_target"], py["region"], py["status"]]).astype(np.float64)
        assert np.array_equal(got.view(np.uint64), out.view(np.uint64)), name
    return len(seqs)


def boundary_distance(ctrl, x):
    """Distance (m, m/s units; relative level for ellipsoids) of x to the nearest region boundary."""
    if hasattr(ctrl, "regions"):
        return min(np.min(np.abs(A @ x - np.asarray(b))) for A, b in ctrl.regions)
    return min(abs(x @ R @ x / c - 1.0) for R, c in zip(ctrl.shapes, ctrl.levels))


#: States closer than this to a region boundary may switch region in f32.
F32_BOUNDARY = 1e-5


def test_f32_commands_match_f64_away_from_boundaries(designs):
    rng = np.random.default_rng(11)
    report = {}
    for name, (model, ctrl) in designs.items():
        t32 = suspctl.load_table(ctrl.to_bytes(dtype="f32"))
        t64 = suspctl.load_table(ctrl.to_bytes(dtype="f64"))
        near = 0
        for _ in range(2000):
            x = np.array(model.x0) * rng.uniform(-1, 1) + rng.normal(0, 0.002, model.order)
            y = C(model) @ x
            for t in (t32, t64):
                t.reset(x_hat=x)
            f32_, u32, r32, _, _ = t32.step(y)
            f64_, u64, r64, _, _ = t64.step(y)
            if boundary_distance(ctrl, x) < F32_BOUNDARY:
                near += 1
                continue
            assert r32 == r64, name
            assert abs(u32 - u64) <= 1e-3 * 3000.0, (name, u32, u64)
        report[name] = near
    print("states within", F32_BOUNDARY, "of a boundary:", report)


@pytest.fixture(scope="module")
def empcs():
    """Explicit MPCs of B2-N5-T1 and B4-N3-T0 (shared/benchmarks)."""
    return {
        "empc_order2": (
            MODELS["order2"],
            suspctl.design_empc(MODELS["order2"], 5, terminal="lqr_invariant", progress=False),
        ),
        "empc_order4": (MODELS["order4"], suspctl.design_empc(MODELS["order4"], 3, terminal="none", progress=False)),
    }


def test_table_evaluate_is_the_design_law_for_every_kind(designs, empcs):
    rng = np.random.default_rng(8)
    for name, (model, ctrl) in {**designs, **empcs}.items():
        t = suspctl.load_table(ctrl.to_bytes(dtype="f64"))
        kind = {"ogs": "polytopes", "dvs": "ellipsoids", "emp": "piecewise_affine"}[name[:3]]
        assert t.header["law"] == kind
        scale = np.abs(np.array(model.x0)) + (0.05 if model.order == 4 else 0.3)
        u_max = model.params["u_max"]
        for _ in range(300):
            x = rng.uniform(-1, 1, model.order) * scale
            u, region = t.evaluate(x)
            if name.startswith("empc"):
                # The table holds the merged partition (other region numbers), the same law.
                u_rule, inside, near = empc_law(ctrl, x, u_max)
                if not near:
                    assert (region != 0) == inside, (name, x)
                    assert not inside or u == pytest.approx(u_rule, abs=1e-9 * u_max), (name, x)
            else:
                u_rule, region_rule, near = switching_law(ctrl, x, u_max)
                if not near:
                    assert region == region_rule and u == pytest.approx(u_rule, abs=1e-12 * u_max), (name, x)


def test_empc_table_reports_its_merging_and_tree(empcs):
    for _model, e in empcs.values():
        on = e.online()
        assert on["regions_after"] <= on["regions_before"] == e.report["regions"]
        assert on["tree_nodes"] >= 1 and on["tree_depth"] >= 1 and on["max_leaf"] >= 1
        h = suspctl.load_table(e.to_bytes(dtype="f32")).header
        keys = ("tree_nodes", "tree_leaves", "hot_regions", "hyperplanes", "mirror_axis")
        assert (h["regions"], *(h[k] for k in keys)) == (on["table_regions"], *(on[k] for k in keys))
        assert 1 <= on["hot_regions"] <= on["table_regions"] <= on["regions_after"]
        # A bounded region in n dimensions has at least n + 1 facets.
        assert h["hot_regions"] * (h["order"] + 1) <= h["hot_rows"] <= h["rows"]
        # Few enough hyperplanes and regions for 16-bit indices.
        assert h["index_bytes"] == 2 and on["hyperplanes"] < 2**15


def test_tree_copies_and_leaves_shape_the_table_and_keep_the_law():
    model = MODELS["order4"]
    e = suspctl.design_empc(model, 3, terminal="none", progress=False)
    a, b = e.online(tree_copies=1), e.online(tree_copies=1000)
    law = e.online(leaves="law")
    assert (a["tree_copies"], b["tree_copies"], law["leaves"], a["leaves"]) == (1, 1000, "law", "candidates")
    # One entry per region: every region past the hot ones is listed exactly once.
    assert a["leaf_entries"] == a["table_regions"] - a["hot_regions"]
    assert b["leaf_entries"] <= 1000 * (b["table_regions"] - b["hot_regions"])
    assert b["max_leaf"] < a["max_leaf"] and b["worst_rows"] < a["worst_rows"]
    blobs = [e.to_bytes(dtype="f64", tree_copies=c) for c in (1, 1000)] + [e.to_bytes(dtype="f64", leaves="law")]
    assert len(blobs[1]) > len(blobs[0])
    assert [suspctl.load_table(blob).header["law_leaves"] for blob in blobs] == [False, False, True]
    # Every table runs the design's law (the unmerged partition, searched in order).
    rng = np.random.default_rng(31)
    xs = np.vstack([e.sample_feasible(300, seed=32), rng.uniform(-0.3, 0.3, (300, 4))])
    for blob in blobs:
        t = suspctl.load_table(blob)
        for x in xs:
            u, region = t.evaluate(x)
            u_design, region_design = e.evaluate(x)
            assert (region == 0) == (region_design == 0) and u == pytest.approx(u_design, abs=1e-9 * 3000.0), x
    for bad in (0, 1.5):
        with pytest.raises((suspctl.InvalidInputError, TypeError), match="tree_copies"):
            e.to_bytes(tree_copies=bad)
    with pytest.raises(suspctl.InvalidInputError, match="leaves"):
        e.online(leaves="one")
    # The tree's knobs belong to the table, not to the design.
    with pytest.raises(TypeError, match="tree_copies"):
        suspctl.design_empc(model, 3, terminal="none", progress=False, tree_copies=4)


def test_benchmark_laws_are_odd_and_their_tables_store_one_half(empcs):
    # A symmetric MPC (box constraints about 0, no reference) has u(-x) = -u(x):
    # checked on the design's own partition, then the table keeps one half.
    for name, (model, e) in empcs.items():
        xs = e.sample_feasible(300, seed=21)
        for x in xs:
            assert e.evaluate(-x)[0] == pytest.approx(-e.evaluate(x)[0], abs=1e-9 * 3000.0), (name, x)
        on = e.online()
        assert on["mirror_axis"] in range(model.order) and on["table_regions"] < on["regions_after"], (name, on)
        t = suspctl.load_table(e.to_bytes(dtype="f64"))
        for x in xs:
            for s in (x, -x):
                assert t.evaluate(s)[0] == pytest.approx(e.evaluate(s)[0], abs=1e-9 * 3000.0), (name, s)


@pytest.mark.skipif(
    not FIRMWARE.exists() and os.environ.get("SUSPCTL_REQUIRE_FIRMWARE") != "1",
    reason="build tests/embedded first (tests/run_all.sh does)",
)
def test_firmware_gives_bit_identical_commands_for_explicit_mpc(empcs):
    fw = ctypes.CDLL(str(FIRMWARE))
    fw.suspctl_fw_run_f64.restype = ctypes.c_int
    rng = np.random.default_rng(2027)
    total = 0
    for name, (model, e) in empcs.items():
        total += firmware_matches(fw, e.to_bytes(dtype="f64"), sequences(rng, model, 5000, 40), name)
    assert total == 10_000


def test_a_table_without_a_valve_map_commands_what_it_did_before_the_map():
    """The commands of tables without a valve map, bit for bit those of the
    core before the valve map existed: data/map_free_commands.npz holds six
    tables (OGS order 4 f32 semiactive, dVSC order 2 f64 active, OGS order 4
    f64 force-held, a ride LQR with a wheel accelerometer in f64 and f32,
    eMPC B2-N5 f32), each table's start estimate, 250 measurements (a fault
    at sample 97) and the commands that core (commit 0dd2ddd) gave on them.
    The current is zero throughout."""
    before = np.load(BEFORE_THE_VALVE_MAP)
    names = sorted({k.rsplit(".", 1)[0] for k in before.files})
    assert len(names) == 6
    for name in names:
        table = suspctl.load_table(before[f"{name}.table"].tobytes())
        table.reset(x_hat=before[f"{name}.x0"])
        run = table.run(before[f"{name}.Y"])
        for k in ("f", "u_target", "region", "status"):
            want = before[f"{name}.{k}"]
            assert np.asarray(run[k]).dtype == want.dtype and np.asarray(run[k]).tobytes() == want.tobytes(), (name, k)
        assert not run["current"].any() and 2 in run["status"], name
