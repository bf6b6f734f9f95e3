#!/usr/bin/env bash
# Deterministic instruction counts of Controller::step for every paper
# controller (eMPC: B2-N5-T1 and B4-N5-T1, table kind 3, from states in its
# feasible set): valgrind callgrind counts each call of `Controller::step`
# over 256 seeded states separately; prints min / median / worst per controller.
# Usage: bash scripts/instruction_counts.sh [states]
set -euo pipefail
cd "$(dirname "$0")/.."
states=${1:-256}
cargo build --locked --quiet --release -p suspctl-benches --bin step_count
bin=target/release/step_count
echo "| controller | states | min Ir | median Ir | worst Ir |"
echo "|---|---|---|---|---|"
for c in ogs2_f32 ogs2_f64 dvsc2_f32 dvsc2_f64 ogs4_f32 ogs4_f64 dvsc4_f32 dvsc4_f64 empc2_f32 empc2_f64 empc4_f32 empc4_f64; do
    dir=$(mktemp -d)
    "$bin" "$c" "$states" --prepare   # design natively; the valgrind run loads the cached table
    valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" --collect-atstart=no \
        --toggle-collect='*Controller<T>::step' --dump-after='*Controller<T>::step' "$bin" "$c" "$states" >/dev/null 2>&1
    # Each dump holds one call; its "totals:" line is that call's instruction count.
    grep -h '^totals:' "$dir"/cg.out.* | awk '{print $2}' | sort -n | awk -v c="$c" '
        { v[NR] = $1 } END { printf "| %s | %d | %d | %d | %d |\n", c, NR, v[1], v[int((NR + 1) / 2)], v[NR] }'
    rm -rf "$dir" "${TMPDIR:-/tmp}/suspctl_step_count_${c}_${states}.bin"
done
