#!/usr/bin/env bash
# Every test of suspctl, from a clean checkout (the README's test command):
#   1. the Rust formatted as rustfmt has it and clean under clippy; Rust tests of the workspace
#      (core and C ABI unoptimised, the rest optimised; benches compile);
#   2. the no_std core: builds without default features, no std/alloc in its
#      tree, and as the dependency of a user's crate the README's way;
#   3. the #![no_std] firmware under tests/embedded (with a generated table)
#      and the C ABI staticlib for the host; for a Cortex-M4F, the firmware
#      of every table (tests/firmware), the staticlib and the C example; the C
#      example against the host staticlib; a smoke run of the
#      instruction-count script;
#   4. the wheel built into a fresh virtual environment, ruff (lint, format)
#      on the Python, and pytest against the wheel
#      (with the Cortex-M4F images run under QEMU, tests/python/test_m4.py).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== 1. cargo fmt --check, clippy (warnings are errors), then cargo test (core and C ABI debug, the rest release)"
cargo fmt --all --check
cargo clippy --locked --quiet --workspace --all-targets -- -D warnings
# The core and the C ABI in the debug profile (overflow checks on the table
# arithmetic); the design crate and the rest optimised: its mpQP tests take
# about 300 s unoptimised and 15 s optimised, and share the release build of
# steps 3 and 4's tools.
cargo test --locked --quiet -p suspctl-core -p suspctl-ffi
cargo test --locked --quiet --release --workspace --exclude suspctl-core --exclude suspctl-ffi --exclude suspctl-py
cargo bench --locked --no-run --quiet -p suspctl-benches

echo "== 2. no_std core"
cargo build --locked --quiet -p suspctl-core --no-default-features
tree=$(cargo tree --locked -p suspctl-core --no-default-features -e features,normal --prefix none)
if grep -Eq '"(std|alloc)"' <<<"$tree"; then
    echo "suspctl-core pulls std or alloc without default features:"; echo "$tree"; exit 1
fi

echo "== 2a. the README's dependency lines in a user's crate (path and git, no_std)"
bash tests/dependency/check.sh

echo "== 2b. dVSC R_1 search (feature sdp, needs system OpenBLAS + libgfortran)"
have_sdp=0
linkable() { [ -e "$(gcc -print-file-name="$1")" ]; }
if linkable libopenblas.so && linkable libgfortran.so; then have_sdp=1; fi
if [ "$have_sdp" = 1 ]; then
    cargo test --locked --quiet --release -p suspctl-design --features sdp --test r1_search
elif [ "${SUSPCTL_REQUIRE_SDP:-0}" = 1 ]; then
    echo "SUSPCTL_REQUIRE_SDP=1 but OpenBLAS/libgfortran are missing (Debian: libopenblas-dev libgfortran-12-dev)"; exit 1
else
    echo "skipped: no system OpenBLAS (Debian: apt-get install libopenblas-dev libgfortran-12-dev)"
fi

echo "== 3. no_std firmware: generated tables, then the staticlib"
cargo run --locked --quiet --release -p suspctl-design --example export_tables -- tests/embedded/generated
cargo build --quiet --release --manifest-path tests/embedded/Cargo.toml

echo "== 3a. for a Cortex-M4F (thumbv7em-none-eabihf): the firmware of every table, the C ABI and its C example"
# tests/firmware/build.sh exits 3 when a tool is missing; pytest then runs the images under QEMU (test_m4.py).
m4=0
bash tests/firmware/build.sh && m4=1 || { rc=$?; [ "$rc" = 3 ] || exit "$rc"; }
if [ "$m4" = 0 ] && [ "${SUSPCTL_REQUIRE_M4:-0}" = 1 ]; then
    echo "SUSPCTL_REQUIRE_M4=1 but the Cortex-M4F build cannot run (above: what is missing)"; exit 1
fi
# The firmware tests start from the states benches' step_count counts (seeded, and one per eMPC lookup path).
cargo build --locked --quiet --release -p suspctl-benches --bin step_count

echo "== 3b. the C ABI: staticlib for the host, then the C example (tests/ffi) against it"
cargo build --locked --quiet --release -p suspctl-ffi
mkdir -p target/ffi
# The host staticlib links std; these are the system libraries rustc names for it (--print native-static-libs).
gcc -O2 -Wall -Wextra -Werror -std=c99 -Icrates/suspctl-ffi/include tests/ffi/example.c target/release/libsuspctl_ffi.a \
    -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc -o target/ffi/example
export SUSPCTL_FFI_EXAMPLE=$PWD/target/ffi/example

echo "== 3c. instruction-count scripts (smoke runs over 8 states)"
if command -v valgrind >/dev/null; then
    bash scripts/instruction_counts.sh 8
    bash benches/scripts/empc_structures.sh 8 300 B2-N5-T1   # both leaf kinds of one problem
else
    echo "skipped: no valgrind"
fi

echo "== 4. wheel into a fresh venv, then pytest"
venv=$(mktemp -d)/venv
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test]"
# The Python lints and formats clean (pyproject.toml's [tool.ruff]).
"$venv/bin/ruff" check python tests benches
"$venv/bin/ruff" format --check python tests benches
# Run from tests/ so the source tree's python/ is never imported instead of the wheel.
(cd tests && SUSPCTL_REQUIRE_FIRMWARE=1 SUSPCTL_REQUIRE_FFI=1 "$venv/bin/python" -m pytest -q python)

if [ "$have_sdp" = 1 ]; then
    echo "== 5. the sdp-feature wheel in its own venv: search_r1 from Python"
    venv_sdp=$(mktemp -d)/venv
    python3 -m venv "$venv_sdp"
    "$venv_sdp/bin/python" -m pip install --quiet --upgrade pip
    MATURIN_PEP517_ARGS="--features sdp" "$venv_sdp/bin/python" -m pip install --quiet ".[test]"
    (cd tests && SUSPCTL_EXPECT_SDP=1 "$venv_sdp/bin/python" -m pytest -q python/test_sdp.py)
fi
echo "== all tests passed"
