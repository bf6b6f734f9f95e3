#!/usr/bin/env bash
# Builds everything for the Cortex-M4F (thumbv7em-none-eabihf): the no_std
# stand-in tests/embedded, the C ABI's staticlib, this firmware once per
# generated table (target/m4/<table>.elf) and the C example against the
# staticlib (target/m4/example.elf). Uses rustup's target when installed,
# else Debian's rustc-web with -Zbuild-std=core. Needs the tables
# (export_tables) first. Exits 3, naming the packages, when a tool is missing.
set -euo pipefail
cd "$(dirname "$0")/../.."
m4=thumbv7em-none-eabihf
tables="ogs2_f32 ogs2_f64 dvsc2_f32 dvsc2_f64 ogs4_f32 ogs4_f64 dvsc4_f32 dvsc4_f64 empc2_f32 empc2_f64 empc4_f32 empc4_f64 empclaw2_f32 empclaw2_f64 ogsvalve4_f32 ogsvalve4_f64"
if rustup target list --installed 2>/dev/null | grep -qx "$m4"; then
    how="rustup's $m4 target"
    build() { cargo build --quiet --release --target "$m4" --target-dir "$root/target/$m4" "$@"; }
elif [ -x /usr/bin/rustc ] && /usr/bin/rustc --print target-list | grep -qx "$m4" && [ -d /usr/lib/rustlib/src/rust/library/core ]; then
    # Debian's rustc-web has the target in its LLVM but no prebuilt core: build core from rust-web-src.
    how="Debian's rustc-web (-Zbuild-std=core)"
    build() { PATH=/usr/bin:$PATH RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build --quiet --release -Zbuild-std=core --target "$m4" --target-dir "$root/target/$m4" "$@"; }
else
    echo "no $m4 toolchain (rustup target add $m4, or Debian: apt-get install rustc-web cargo-web rust-web-src)"; exit 3
fi
if ! command -v arm-none-eabi-gcc >/dev/null; then
    echo "no arm-none-eabi-gcc (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)"; exit 3
fi
root=$PWD out=$PWD/target/$m4/$m4/release
mkdir -p target/m4
build --manifest-path tests/embedded/Cargo.toml
build --locked -p suspctl-ffi
# The firmware's .cargo/config.toml (binutils' linker) applies from its own directory.
for t in $tables; do
    (cd tests/firmware && SUSPCTL_FW_TABLE=$t build --locked)
    cp "$out/suspctl-firmware" "target/m4/$t.elf"
done
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -Wall -Wextra -Werror -std=c99 \
    --specs=rdimon.specs -Wl,--no-warn-execstack -T tests/ffi/m4/mps2-an386.ld -Icrates/suspctl-ffi/include \
    tests/ffi/m4/start.c tests/ffi/example.c "$out/libsuspctl_ffi.a" -o target/m4/example.elf
echo "built with $how: target/m4/ ($(wc -w <<< "$tables") firmware images, example.elf)"
