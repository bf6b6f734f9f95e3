#!/usr/bin/env bash
# Every test of suspctl, from a clean checkout (the README's test command):
#   1. Rust tests of the workspace (core, design, benches compile);
#   2. the no_std core: builds without default features, no std/alloc in its
#      tree, and as the dependency of a user's crate the README's way;
#   3. the #![no_std] firmware under tests/embedded (with a generated table)
#      and the C ABI staticlib, for the host and for a Cortex-M4F; the C
#      example against the host staticlib; a smoke run of the
#      instruction-count script;
#   4. the wheel built into a fresh virtual environment, and pytest against it.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== 1. cargo test (workspace default members)"
cargo test --locked --quiet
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
    cargo test --locked --quiet -p suspctl-design --features sdp --test r1_search
elif [ "${SUSPCTL_REQUIRE_SDP:-0}" = 1 ]; then
    echo "SUSPCTL_REQUIRE_SDP=1 but OpenBLAS/libgfortran are missing (Debian: libopenblas-dev libgfortran-12-dev)"; exit 1
else
    echo "skipped: no system OpenBLAS (Debian: apt-get install libopenblas-dev libgfortran-12-dev)"
fi

echo "== 3. no_std firmware: generated tables, then the staticlib"
cargo run --locked --quiet --release -p suspctl-design --example export_tables -- tests/embedded/generated
cargo build --quiet --release --manifest-path tests/embedded/Cargo.toml

echo "== 3a. the same firmware for a Cortex-M4F (thumbv7em-none-eabihf)"
m4=thumbv7em-none-eabihf
if rustup target list --installed 2>/dev/null | grep -qx "$m4"; then
    cargo build --quiet --release --manifest-path tests/embedded/Cargo.toml --target "$m4"
    cargo build --locked --quiet --release -p suspctl-ffi --target "$m4"
    echo "built with rustup's $m4 target"
elif [ -x /usr/bin/rustc ] && /usr/bin/rustc --print target-list | grep -qx "$m4" && [ -d /usr/lib/rustlib/src/rust/library/core ]; then
    # Debian's rustc-web has the target in its LLVM but no prebuilt core: build core from rust-web-src.
    debian() { PATH=/usr/bin:$PATH RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build --quiet --release -Zbuild-std=core --target "$m4" --target-dir target/"$m4" "$@"; }
    debian --manifest-path tests/embedded/Cargo.toml
    debian --locked -p suspctl-ffi
    echo "built with Debian's rustc-web (-Zbuild-std=core)"
elif [ "${SUSPCTL_REQUIRE_M4:-0}" = 1 ]; then
    echo "SUSPCTL_REQUIRE_M4=1 but no $m4 toolchain (rustup target add $m4, or Debian: rustc-web cargo-web rust-web-src)"; exit 1
else
    echo "skipped: no $m4 toolchain (rustup target add $m4, or Debian: apt-get install rustc-web cargo-web rust-web-src)"
fi

echo "== 3b. the C ABI: staticlib for the host, then the C example (tests/ffi) against it"
cargo build --locked --quiet --release -p suspctl-ffi
mkdir -p target/ffi
# The host staticlib links std; these are the system libraries rustc names for it (--print native-static-libs).
gcc -O2 -Wall -Wextra -Werror -std=c99 -Icrates/suspctl-ffi/include tests/ffi/example.c target/release/libsuspctl_ffi.a \
    -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc -o target/ffi/example
export SUSPCTL_FFI_EXAMPLE=$PWD/target/ffi/example

echo "== 3c. instruction-count script (smoke run over 8 states)"
if command -v valgrind >/dev/null; then bash scripts/instruction_counts.sh 8; else echo "skipped: no valgrind"; fi

echo "== 4. wheel into a fresh venv, then pytest"
venv=$(mktemp -d)/venv
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test]"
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
