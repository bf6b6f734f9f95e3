#!/usr/bin/env bash
# Deterministic instruction counts of Controller::step for every paper
# controller (eMPC: B2-N5-T1 and B4-N5-T1, table kind 3): valgrind callgrind
# counts each call of `Controller::step` separately, over `states` seeded
# states (eMPC: inside its feasible set), and for eMPC also over one state
# per lookup path (every walk, every candidate of every leaf: the worst
# case the tree allows). Prints min / median / worst per controller.
# `copies` builds the eMPC trees with that many leaf entries per region
# (TreeSettings::copies; default 12): more flash, a shorter worst case.
# Usage: bash scripts/instruction_counts.sh [states] [copies]
set -euo pipefail
cd "$(dirname "$0")/.."
states=${1:-256}
# `--copies K` when given; the cache file is named after it.
copies=() tag=""
if [ -n "${2:-}" ]; then copies=(--copies "$2") tag="_copies$2"; fi
cargo build --locked --quiet --release -p suspctl-benches --bin step_count
bin=target/release/step_count
echo "| controller | seeded states | min Ir | median Ir | worst Ir | path states | worst path Ir |"
echo "|---|---|---|---|---|---|---|"
for c in ogs2_f32 ogs2_f64 dvsc2_f32 dvsc2_f64 ogs4_f32 ogs4_f64 dvsc4_f32 dvsc4_f64 empc2_f32 empc2_f64 empc4_f32 empc4_f64 empclaw2_f32 empclaw2_f64 ogsvalve4_f32 ogsvalve4_f64; do
    dir=$(mktemp -d)
    "$bin" "$c" "$states" "${copies[@]}" --prepare >/dev/null  # design natively; the valgrind run loads the cached table
    valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" --collect-atstart=no \
        --toggle-collect='*Controller<T>::step' --dump-after='*Controller<T>::step' "$bin" "$c" "$states" "${copies[@]}" >/dev/null 2>&1
    # Dump k (1-based) holds call k; its "totals:" line is that call's count.
    # The first `states` calls are the seeded states, the rest the paths.
    # Through find and xargs: a large tree's dumps overflow an argument list.
    find "$dir" -name 'cg.out.*' -print0 | xargs -0 awk '/^totals:/ { k = split(FILENAME, part, "."); print part[k], $2 }' > "$dir/counts"
    seeded=$(awk -v s="$states" '$1 <= s { print $2 }' "$dir/counts" | sort -n | awk '
        { v[NR] = $1 } END { printf "%d | %d | %d | %d", NR, v[1], v[int((NR + 1) / 2)], v[NR] }')
    paths=$(awk -v s="$states" '$1 > s { n++; if ($2 > w) w = $2 } END { if (n) printf "%d | %d", n, w; else printf "- | -" }' "$dir/counts")
    echo "| $c | $seeded | $paths |"
    rm -rf "$dir" "${TMPDIR:-/tmp}/suspctl_step_count_${c}_${states}${tag}.bin"
done
