"""Every generated table on a Cortex-M4F (tests/firmware under QEMU's
mps2-an386): its commands on 10,000 and more seeded measurement sequences
equal the Python TableController's bit for bit, f32 and f64 (a valve map's
table, ogsvalve4, its currents too); and the
instruction count behind scripts/m4.py is exact on a loop of known length,
the same with one instruction per block, and the same twice. tests/firmware/build.sh builds the images;
SUSPCTL_REQUIRE_M4=1 (CI) turns a missing tool into a failure."""

import os
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import suspctl

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import m4  # noqa: E402

REQUIRED = os.environ.get("SUSPCTL_REQUIRE_M4") == "1"
READY = shutil.which("qemu-system-arm") and all(m4.elf(t).exists() for t in m4.TABLES)
pytestmark = pytest.mark.skipif(
    not READY and not REQUIRED, reason=f"no Cortex-M4F images or QEMU (tests/firmware/build.sh; Debian: {m4.PACKAGES})"
)
#: Seeded start states per table; explicit MPC adds one state per lookup path.
SEEDED = 10_000
STEPS = 8


def sequences(problem):
    """Start estimates (benches' step_count states: seeded, eMPC feasible,
    then one per lookup path; the same for the f32 and f64 table) and
    measurements: the first the estimate's own `C x` (so step 1 takes that
    lookup path), then a random walk, with a fault (NaN) in about 1 of 500
    samples."""
    name = f"{problem}_f64"
    X0, _ = m4.step_count_states(name, SEEDED)
    rng = np.random.default_rng(2027)
    walk = np.cumsum(rng.normal(0.0, [2e-3, 2e-2], (len(X0), STEPS, 2)), axis=1)
    walk[:, 0] = 0.0
    Y = m4.own_measurements(name, X0) + walk
    Y[rng.random(Y.shape[:2]) < 0.002, 0] = np.nan
    return X0, Y


def python_commands(name, X0, Y):
    """The Python package's commands on the same bytes and sequences, as the firmware writes them."""
    table = suspctl.load_table(m4.table_bytes(name))
    ftype, utype = ("<f4", "<u4") if name.endswith("f32") else ("<f8", "<u8")
    cols = {k: [] for k in ("f", "u_target", "region", "status", "current")}
    for x0, y in zip(X0, Y):
        table.reset(x_hat=x0)
        for k, v in table.run(y).items():
            cols[k].append(v)
    out = {k: np.concatenate(v) for k, v in cols.items()}
    out["f"], out["u_target"], out["current"] = (
        np.asarray(out[k], dtype=ftype).view(utype) for k in ("f", "u_target", "current")
    )
    return out


def firmware_and_python(name, X0, Y):
    return X0, m4.run(name, X0, Y), python_commands(name, X0, Y)


@pytest.fixture(scope="module")
def runs():
    """Every table's firmware run and its Python replay, two at a time
    (QEMU is single-threaded; TableController.run releases the GIL), on
    sequences made once per problem for its f32 and f64 tables."""
    assert READY, (
        f"SUSPCTL_REQUIRE_M4=1 but QEMU or the images are missing (tests/firmware/build.sh; Debian: {m4.PACKAGES})"
    )
    problem = {name: name.rsplit("_", 1)[0] for name in m4.TABLES}
    problems = list(dict.fromkeys(problem.values()))
    with ThreadPoolExecutor(2) as pool:
        seqs = dict(zip(problems, pool.map(sequences, problems)))
        return dict(zip(m4.TABLES, pool.map(lambda name: firmware_and_python(name, *seqs[problem[name]]), m4.TABLES)))


@pytest.mark.parametrize("name", m4.TABLES)
def test_the_cortex_m4_commands_what_python_does_bit_for_bit(runs, name):
    X0, fw, want = runs[name]
    assert fw["header"] == m4.table_bytes(name)[:64], "the firmware holds another table"
    assert len(X0) >= SEEDED and len(fw["f"]) == len(X0) * STEPS
    for k in ("f", "u_target", "region", "status", "current"):
        assert np.array_equal(fw[k], want[k]), (name, k, np.flatnonzero(fw[k] != want[k])[:5])
    # The sequences reach the fault path and more than one region.
    assert 2 in want["status"] and len(np.unique(want["region"])) > 3
    # A valve map's table commands many currents; the others none.
    assert (len(np.unique(want["current"])) > 1000) if name.startswith("ogsvalve") else not want["current"].any()
    if name.startswith("empc"):
        # Every lookup path: as many sequences again as the table has path states.
        assert len(X0) > SEEDED


def test_the_instruction_count_is_exact_on_a_known_loop_and_repeats():
    """fw_loop(n) runs its straight-line instructions once and `subs`/`bne`
    n times: read off the disassembly, its count is (static count - 2) + 2 n.
    The count from QEMU's blocks must give exactly that, equal the count with
    one instruction per block (-singlestep) step by step, and repeat."""
    name = "empc2_f32"
    X0, _ = m4.step_count_states(name, 16)
    Y = m4.own_measurements(name, X0)
    blocks, again, single = (m4.run(name, X0, Y, trace=True, singlestep=s) for s in (False, False, True))
    static = m4.disassembly_length(m4.elf(name), "fw_loop")
    assert blocks["loop"] == single["loop"] == [static - 2 + 2 * 1000, static - 2 + 2 * 3000]
    assert blocks["steps"] == single["steps"] == again["steps"] and len(blocks["steps"]) == len(X0)
    # Not an empty count: the step of a 2-state table reads its table (hundreds of instructions).
    assert min(blocks["steps"]) > 100


def test_a_table_of_another_size_is_refused_by_name():
    """The firmware checks the input against its table (n, p) and says which."""
    X0 = np.zeros((1, 2))
    Y = np.zeros((1, 1, 2))
    with pytest.raises(RuntimeError, match="n = 2, p = 2, but table ogs4_f32 has n = 4, p = 2"):
        m4.run("ogs4_f32", X0, Y)


@pytest.mark.parametrize("name", ["ogs4_f32", "dvsc2_f32", "empc4_f32"])
def test_simulate_table_commands_what_the_cortex_m4_does_bit_for_bit(name):
    # The closed loop in Python, its noise-free measurements C x replayed on the firmware from a zero estimate.
    assert READY, f"QEMU or the images are missing (tests/firmware/build.sh; Debian: {m4.PACKAGES})"
    car, steps = m4.model(name), 400
    sim = suspctl.simulate_table(car, suspctl.load_table(m4.table_bytes(name)), car.x0, steps)
    Y = (sim.x[:steps] @ np.asarray(car.C).T)[None]
    fw = m4.run(name, np.zeros((1, car.order)), Y)
    assert np.array_equal(fw["f"], np.asarray(sim.f, dtype="<f4").view("<u4"))
    assert np.array_equal(fw["u_target"], np.asarray(sim.u_target, dtype="<f4").view("<u4"))
    assert np.array_equal(fw["region"], sim.region) and len(np.unique(sim.region)) > 1
