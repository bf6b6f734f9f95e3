#!/usr/bin/env bash
# The README's dependency lines, tried as a user would: a throwaway crate
# outside the workspace depends on suspctl-core by path and by git (this
# checkout's committed HEAD), without default features, and builds as no_std.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for how in path git; do
    dir="$work/user-$how"
    mkdir -p "$dir/src"
    if [ "$how" = path ]; then
        dep="suspctl-core = { path = \"$repo/crates/suspctl-core\", default-features = false }"
    else
        dep="suspctl-core = { git = \"file://$repo\", default-features = false }"
    fi
    cat > "$dir/Cargo.toml" <<TOML
[package]
name = "suspctl-user-$how"
version = "0.0.0"
edition = "2021"
publish = false

[workspace]

[dependencies]
$dep
TOML
    cat > "$dir/src/lib.rs" <<'RS'
//! A user's no_std crate: the damper rule and a table controller step.
#![no_std]
use suspctl_core::{Controller, Damper, State};

/// 2000 N s/m for the paper's numbers.
pub fn coefficient() -> f32 {
    Damper::new(14345.0_f32, 800.0, 3000.0).and_then(|d| d.coefficient(-743.45, 0.01, 0.3)).unwrap_or(3000.0)
}

/// One step of the controller in `table` (None if the table is rejected).
pub fn step(table: &[u8], y: [f32; 2]) -> Option<f32> {
    let ctl = Controller::<f32>::from_bytes(table).ok()?;
    let mut st = State::default();
    Some(ctl.step(&mut st, &y).f)
}
RS
    (cd "$dir" && cargo build --quiet)
    echo "builds with: $dep"
done
