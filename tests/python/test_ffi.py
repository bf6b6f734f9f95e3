"""The C ABI (crates/suspctl-ffi) from C: tests/ffi/example.c, built by
tests/run_all.sh against the host staticlib and by tests/firmware/build.sh
with arm-none-eabi-gcc against the Cortex-M4F one (run under QEMU,
semihosting for its files and output), steps tables to the same commands as
the Python TableController (the core's Rust) bit for bit, the valve
current of a table with a valve map too (export_tables' ``ogsvalve4``, in
tests/embedded/generated), and names every error path. SUSPCTL_FFI_EXAMPLE is the host example's path;
SUSPCTL_REQUIRE_M4=1 insists on the Cortex-M4F one."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import suspctl

EXAMPLE = os.environ.get("SUSPCTL_FFI_EXAMPLE")
pytestmark = pytest.mark.skipif(
    not EXAMPLE and not os.environ.get("SUSPCTL_REQUIRE_FFI"),
    reason="SUSPCTL_FFI_EXAMPLE unset: tests/run_all.sh builds the C example",
)
CAR = suspctl.QuarterCar4()
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import m4  # noqa: E402

M4_EXAMPLE = m4.ELF_DIR / "example.elf"
M4_READY = M4_EXAMPLE.exists() and shutil.which("qemu-system-arm")
ON = [
    "host",
    pytest.param(
        "m4",
        marks=pytest.mark.skipif(
            not M4_READY and os.environ.get("SUSPCTL_REQUIRE_M4") != "1",
            reason=f"no Cortex-M4F example or QEMU (tests/firmware/build.sh; {m4.PACKAGES})",
        ),
    ),
]


def example(on, *args):
    """The C example's stdout: on the host, or on the Cortex-M4F under QEMU (argv by semihosting)."""
    if on == "host":
        assert EXAMPLE, "SUSPCTL_REQUIRE_FFI is set but SUSPCTL_FFI_EXAMPLE is not"
        return subprocess.run([EXAMPLE, *args], capture_output=True, text=True, check=True).stdout
    assert M4_READY, f"SUSPCTL_REQUIRE_M4=1 but {M4_EXAMPLE} or qemu-system-arm is missing"
    return subprocess.run(
        m4.qemu(M4_EXAMPLE, ("example", *args)), capture_output=True, text=True, check=True, timeout=300
    ).stdout


def tables():
    ogs = suspctl.design_ogs(CAR)
    dvsc = suspctl.design_dvsc(CAR, time="discrete")
    ride = suspctl.design_ride(
        CAR,
        suspctl.RideLqr(),
        observer=suspctl.RideObserver(sensors=["deflection", "body_velocity", "wheel_acceleration"]),
    )
    for name, d in (("ogs4", ogs), ("dvsc4", dvsc), ("ride_wheel", ride)):
        for dtype in ("f32", "f64"):
            yield f"{name}_{dtype}", dtype, d.to_bytes(dtype=dtype)
    for dtype in ("f32", "f64"):
        yield f"ogsvalve4_{dtype}", dtype, None  # read when the test runs: export_tables writes it


def valve_table(name):
    """export_tables' table `name` with the fixture's valve map (tests/fixtures/cdc_valve.rs)."""
    path = m4.GENERATED / f"{name}.bin"
    assert path.exists(), f"{path} missing: cargo run --release -p suspctl-design --example export_tables"
    return path.read_bytes()


@pytest.mark.parametrize("on", ON)
@pytest.mark.parametrize("name,dtype,blob", list(tables()), ids=lambda v: v if isinstance(v, str) else "")
def test_the_c_example_commands_what_rust_does_bit_for_bit(tmp_path, name, dtype, blob, on):
    blob = valve_table(name) if blob is None else blob
    table = suspctl.load_table(blob)
    p = len(table.header["sensors"])
    rng = np.random.default_rng(7)
    Y = np.cumsum(rng.normal(size=(2000, p)) * [2e-4, 2e-3, 0.5][:p] + [0.0] * p, axis=0) * 0.2
    Y[700] = np.nan  # a measurement fault on the way
    (tmp_path / "t.bin").write_bytes(blob)
    Y.astype("<f8").tofile(tmp_path / "y.bin")
    out = example(on, "run", dtype, str(tmp_path / "t.bin"), str(tmp_path / "y.bin"), str(p)).split("\n")[:-1]
    want = table.run(Y)
    ftype, utype = ("<f4", "<u4") if dtype == "f32" else ("<f8", "<u8")
    bits = lambda v: np.asarray(v, dtype=ftype).view(utype)  # noqa: E731
    got = np.array([line.split() for line in out])
    assert len(got) == len(Y)
    assert [int(h, 16) for h in got[:, 0]] == bits(want["f"]).tolist()
    assert [int(h, 16) for h in got[:, 1]] == bits(want["u_target"]).tolist()
    assert got[:, 2].astype(int).tolist() == want["region"].tolist()
    assert got[:, 3].astype(int).tolist() == want["status"].tolist()
    assert [int(h, 16) for h in got[:, 4]] == bits(want["current"]).tolist()
    assert want["status"][700] == 2 and len(set(want["region"].tolist())) > 1
    if name.startswith("ogsvalve"):
        # The fixture's currents, 0.3 to 1.6 A, some inside; its fail-safe 0.6 A at the fault.
        lo, hi = np.asarray([0.3, 1.6], dtype=ftype)
        assert lo <= want["current"].min() and want["current"].max() <= hi
        assert ((lo < want["current"]) & (want["current"] < hi) & (want["status"] != 2)).any()
        assert want["current"][700] == np.asarray(0.6, dtype=ftype)
    else:
        assert not want["current"].any()


@pytest.mark.parametrize("on", ON)
def test_the_c_abi_names_every_error_path(tmp_path, on):
    (tmp_path / "t.bin").write_bytes(suspctl.design_ogs(CAR).to_bytes(dtype="f64"))
    lines = example(on, "errors", str(tmp_path / "t.bin"))
    got = {line.split(" ", 1)[0]: line.split(" ", 2)[1:] for line in lines.splitlines()}
    assert got["null_table"] == ["-1", "a pointer argument is null"]
    assert got["null_out"][0] == "-1" and got["null_y"][0] == "-1"
    assert got["truncated"] == ["-3", "truncated: shorter than its header says"]
    assert got["after_failed_load"] == ["-2", "the controller holds no table of this float type"]
    assert got["wrong_type"] == ["-7", "float type differs from the one requested"]
    assert got["corrupted"] == ["-11", "checksum mismatch: corrupted table"]
    assert got["misaligned"] == ["-12", "blob is not 8-byte aligned"]
    assert got["loaded"] == ["0", "ok"]
    assert got["step_as_f32"][0] == "-2"
    assert got["short_y"] == ["0", "2"]  # stepped, as a measurement fault
    assert got["unknown"] == ["42", "unknown error code"]
