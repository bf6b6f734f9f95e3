"""The benchmark scripts' own arithmetic, on a made-up criterion directory."""

import importlib.util
import json
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[2] / "benches" / "scripts"


def load(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def estimate(root: Path, bench: str, median: float, mean: float) -> None:
    d = root / bench / "new"
    d.mkdir(parents=True)
    (d / "estimates.json").write_text(
        json.dumps({"median": {"point_estimate": median}, "mean": {"point_estimate": mean}})
    )


def test_empc_medians_reads_medians_and_divides_clarabel_by_the_tree(tmp_path):
    m = load("empc_medians")
    estimate(tmp_path, "empc_tree_B2-N5-T1_f32", 20.0, 99.0)
    estimate(tmp_path, "empc_tree_B2-N5-T1_f64", 25.0, 99.0)
    estimate(tmp_path, "empc_step_B2-N5-T1_f32", 40.0, 99.0)
    estimate(tmp_path, "empc_clarabel/B2-N5-T1_qp", 100_000.0, 1e9)
    estimate(tmp_path, "empc_tree_B4-N5-T1_f32", 50.0, 99.0)  # no Clarabel run for this one
    rs = {(r["problem"], r["float"]): r for r in m.rows(m.medians(tmp_path))}
    assert set(rs) == {("B2-N5-T1", "f32"), ("B2-N5-T1", "f64"), ("B4-N5-T1", "f32")}
    # Medians, not means; 100 us / 20 ns = 5000, 100 us / 25 ns = 4000.
    assert rs["B2-N5-T1", "f32"]["tree ns"] == 20.0 and rs["B2-N5-T1", "f32"]["ratio"] == 5000.0
    assert rs["B2-N5-T1", "f64"]["ratio"] == 4000.0 and rs["B2-N5-T1", "f64"]["step ns"] is None
    assert rs["B2-N5-T1", "f32"]["clarabel us"] == 100.0
    assert rs["B4-N5-T1", "f32"]["ratio"] is None
    text = m.table(list(rs.values()))
    assert "| B2-N5-T1 | f32 | 20.0 | - | 40.0 | 100.0 | 5,000x |" in text
    assert "| B4-N5-T1 | f32 | 50.0 | - | - | - | - |" in text
