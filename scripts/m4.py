"""The host side of the Cortex-M4F firmware (tests/firmware) under QEMU's
mps2-an386: writes measurement sequences, runs one table's firmware, reads
its commands back, and counts Thumb-2 instructions per step from QEMU's
log of the translation blocks it runs and of the instructions in each.

    python scripts/m4.py counts [states]   the README's table: Thumb-2 instructions
                                           per step (min / median / worst) and
                                           flash/RAM per table, over the states of
                                           scripts/instruction_counts.sh (default 256)

The firmware ELFs are built by tests/firmware/build.sh into target/m4/.
"""

import os
import statistics
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import suspctl

ROOT = Path(__file__).resolve().parents[1]
ELF_DIR = ROOT / "target" / "m4"
GENERATED = ROOT / "tests" / "embedded" / "generated"
#: Every generated table: kind, order, float type.
TABLES = [f"{kind}{order}_{dtype}" for kind in ("ogs", "dvsc", "empc") for order in (2, 4) for dtype in ("f32", "f64")]
#: B2-N5-T1 with law leaves (Leaves::Law): the other layout of table kind 3.
TABLES += ["empclaw2_f32", "empclaw2_f64"]
#: The 4th-order OGS table with a valve map (tests/fixtures/cdc_valve.rs): it commands a current too.
TABLES += ["ogsvalve4_f32", "ogsvalve4_f64"]
#: What a machine needs for the firmware runs, as Debian names it.
PACKAGES = "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"


def qemu(kernel, args=(), extra=()):
    """The QEMU command that runs ELF `kernel` on an mps2-an386 (Cortex-M4F):
    semihosting on the host's files and stdout, `args` as its argv."""
    config = ",".join(["enable=on,target=native", *(f"arg={a}" for a in args)])
    return ["qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none",
            "-semihosting-config", config, *extra, "-kernel", str(kernel)]


def elf(name):
    """The firmware ELF of table `name` (e.g. ``ogs4_f32``)."""
    return ELF_DIR / f"{name}.elf"


def order(name):
    """The state dimension of table `name` (the digit after its kind)."""
    return int(name.split("_")[0][-1])


def model(name):
    """The suspctl model a table of `name` was designed for."""
    return suspctl.QuarterCar4() if order(name) == 4 else suspctl.QuarterCar2()


def own_measurements(name, X):
    """One sample per state of `X`: its measurements `C x`, shaped (states, 1, p)."""
    return (X @ np.asarray(model(name).C).T)[:, None, :]


def table_bytes(name):
    """The table the firmware of `name` holds, as export_tables wrote it."""
    return (GENERATED / f"{name}.bin").read_bytes()


def symbols(path):
    """Function name -> (address, size in bytes), from arm-none-eabi-nm."""
    out = subprocess.run(["arm-none-eabi-nm", "-S", str(path)], capture_output=True, text=True, check=True).stdout
    syms = {}
    for line in out.splitlines():
        part = line.split()
        if len(part) == 4 and part[2] in "tT":
            syms[part[3]] = (int(part[0], 16) & ~1, int(part[1], 16))
    return syms


def disassembly_length(path, function):
    """The number of instructions in `function`'s code, from arm-none-eabi-objdump."""
    start, size = symbols(path)[function]
    out = subprocess.run(["arm-none-eabi-objdump", "-d", f"--start-address={start}", f"--stop-address={start + size}", str(path)],
                         capture_output=True, text=True, check=True).stdout
    return sum(1 for line in out.splitlines() if line[:1] == " " and ":\t" in line)


def sizes(path):
    """Flash (.text, .rodata), static RAM (.data + .bss) and the
    controller's code (part of .text), bytes."""
    out = subprocess.run(["arm-none-eabi-size", "-A", str(path)], capture_output=True, text=True, check=True).stdout
    sec = {p[0]: int(p[1]) for p in (line.split() for line in out.splitlines()) if len(p) == 3 and p[1].isdigit()}
    # The controller's own code: the step (inlined into fw_step), the core's functions
    # (loading and validation too) and the compiler's builtins (soft double, memset).
    code = sum(size for name, (_, size) in symbols(path).items()
               if name == "fw_step" or "suspctl_core" in name or "compiler_builtins" in name or name.startswith("__aeabi"))
    return {"text": sec.get(".text", 0), "rodata": sec.get(".rodata", 0),
            "data_bss": sec.get(".data", 0) + sec.get(".bss", 0), "code": code}


def write_input(path, X0, Y):
    """fw_in.bin: X0 (sequences, n) start estimates, Y (sequences, steps, p) measurements."""
    X0, Y = np.asarray(X0, dtype="<f8"), np.asarray(Y, dtype="<f8")
    s, steps, p = Y.shape
    head = b"FWIN" + struct.pack("<4I", s, steps, X0.shape[1], p)
    body = np.concatenate([X0, Y.reshape(s, steps * p)], axis=1)
    Path(path).write_bytes(head + np.ascontiguousarray(body).tobytes())


def run(name, X0, Y, trace=False, singlestep=False, timeout=600):
    """Runs the firmware of `name` over the sequences; returns a dict:
    ``header`` (the table's first 64 bytes as the firmware holds them),
    ``f``, ``u_target``, ``current`` (the float bits, as unsigned ints), ``region``,
    ``status`` (steps in sequence order), ``stack`` (bytes from reset, from
    the call of a step) and, with `trace`, ``steps`` (instructions per step)
    and ``loop`` (instructions of fw_loop(1000) and fw_loop(3000)), counted
    from QEMU's blocks, or one instruction per block with `singlestep`."""
    wide = name.endswith("f64")
    with tempfile.TemporaryDirectory() as tmp:
        write_input(Path(tmp) / "fw_in.bin", X0, Y)
        log = Path(tmp) / "trace"
        if trace:
            os.mkfifo(log)  # the trace is GBs for large tables: count it as QEMU writes it
        extra = (["-singlestep"] if singlestep else []) + (["-d", "in_asm,exec,nochain", "-D", str(log)] if trace else [])
        proc = subprocess.Popen(qemu(elf(name), extra=extra), cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        calls = {}
        if trace:
            syms = symbols(elf(name))
            with open(log) as lines:
                calls = count_calls(lines, [syms["fw_step"][0], syms["fw_loop"][0]])
        stdout, stderr = proc.communicate(timeout=timeout)
        if proc.returncode != 0:
            raise RuntimeError(f"firmware {name} failed ({proc.returncode}): {stdout}{stderr}")
        raw = (Path(tmp) / "fw_out.bin").read_bytes()
        out = {"stack": [int(w) for w in stdout.split() if w.isdigit()]}
        if trace:
            out["steps"], out["loop"] = calls[syms["fw_step"][0]], calls[syms["fw_loop"][0]]
    if raw[:4] != b"FWOT":
        raise RuntimeError(f"firmware {name}: fw_out.bin is not an output file")
    bits = "<u8" if wide else "<u4"
    rows = np.frombuffer(raw[68:], dtype=np.dtype([("f", bits), ("u", bits), ("region", "<u4"), ("status", "<u4"),
                                                   ("current", bits)]))
    out.update(header=raw[4:68], f=rows["f"], u_target=rows["u"], region=rows["region"], status=rows["status"],
               current=rows["current"])
    return out


def count_calls(lines, starts):
    """Instructions per call of each function starting at an address of
    `starts`, from a QEMU ``-d in_asm,exec,nochain`` log: ``in_asm`` lists
    each translation block's instructions when it is translated, ``exec``
    logs each block run (``nochain``: every one). A call runs from the
    block at the function's first instruction up to the block at the return
    address (the end of the block that called), its callees included.
    Returns {start: [count per call]}."""
    want = {f"{a:08x}": a for a in starts}
    calls = {a: [] for a in starts}
    blocks = {}  # block start (hex) -> (instructions, end address)
    new = None  # the block being listed: [start, instructions, end]
    prev_end, inside, ret, n = 0, None, "", 0
    for line in lines:
        if line.startswith("0x"):  # "0x000043b0:  b580       push ..." or "0x00000400:  f005 fe92  bl ..."
            addr = int(line[2:10], 16)
            end = addr + (4 if line[18] != " " else 2)
            if new is None:
                new = [line[2:10], 0, end]
            new[1], new[2] = new[1] + 1, end
            continue
        if not line.startswith("Trace"):
            continue
        if new is not None:
            blocks[new[0]] = (new[1], new[2])
            new = None
        i = line.find("/")
        pc = line[i + 1:i + 9]
        size, end = blocks[pc]
        if inside is not None and pc == ret:
            calls[inside].append(n)
            inside = None
        if inside is None and pc in want:
            inside, n, ret = want[pc], 0, f"{prev_end:08x}"
        if inside is not None:
            n += size
        prev_end = end
    return calls


def counts(states):
    """The README's table: per table, instructions per step over the states
    of scripts/instruction_counts.sh (the same seeds; eMPC: feasible states,
    then one state per lookup path), flash and RAM."""
    subprocess.run(["cargo", "build", "--locked", "--quiet", "--release", "-p", "suspctl-benches", "--bin", "step_count"],
                   cwd=ROOT, check=True)
    print("| table | seeded states | min | median | worst | path states | worst path "
          "| flash B (.text + .rodata) | of which the table | of which the controller's code | RAM B (.data + .bss + stack) | stack of the step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in TABLES:
        X, blob = step_count_states(name, states)
        if blob != table_bytes(name):
            raise RuntimeError(f"{name}: step_count's table differs from the generated one")
        r = run(name, X, own_measurements(name, X), trace=True, timeout=3600)
        seeded, paths = r["steps"][:states], r["steps"][states:]
        sz = sizes(elf(name))
        path = f"{len(paths)} | {max(paths)}" if paths else "- | -"
        print(f"| {name} | {len(seeded)} | {min(seeded)} | {int(statistics.median_low(seeded))} | {max(seeded)} | {path} "
              f"| {sz['text']} + {sz['rodata']} | {len(blob)} | {sz['code']} | {sz['data_bss']} + {r['stack'][0]} | {r['stack'][1]} |", flush=True)


def step_count_states(name, states):
    """The states (and table) benches' step_count counts on x86, from its cache."""
    exe = ROOT / "target" / "release" / "step_count"
    subprocess.run([str(exe), name, str(states), "--prepare"], check=True, stdout=subprocess.DEVNULL)
    cache = Path(tempfile.gettempdir()) / f"suspctl_step_count_{name}_{states}.bin"
    b = cache.read_bytes()
    cache.unlink()
    n = order(name)
    length = int.from_bytes(b[:8], "little")
    return np.frombuffer(b[8 + length:], dtype="<f8").reshape(-1, n), b[8:8 + length]


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "counts":
        counts(int(sys.argv[2]) if len(sys.argv) > 2 else 256)
    else:
        sys.exit(__doc__)
