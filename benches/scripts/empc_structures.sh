#!/usr/bin/env bash
# Explicit MPC, the two on-line structures side by side, in one run: for each
# benchmark problem (default all of suspctl_design::laws::empc::BENCHMARKS,
# the problems of the shared benchmarks' empc.json) and each leaf kind
# (candidates: the default; law: one law a leaf), the f32 table's figures
# (regions designed and stored, tree nodes, depth, bytes f32/f64, tree build
# time) and callgrind's instructions per Controller::step: min / median /
# worst over `states` seeded feasible states, and the worst over one state
# per lookup path. A build that passes `limit` seconds (default 1200) is
# reported as such and not counted. Criterion's lookup medians come from
# `cargo bench --bench empc` (SUSPCTL_EMPC_LEAVES=candidates,law).
# Usage: bash benches/scripts/empc_structures.sh [states] [limit] [problem ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
states=${1:-256}
limit=${2:-1200}
shift $(($# < 2 ? $# : 2))
problems=("$@")
if [ ${#problems[@]} = 0 ]; then
    problems=(B2-N5-T1 B2-N10-T1 B4-N3-T0 B4-N5-T0 B4-N5-T1 B4-N10-T0 B4-N10-T1 B4-N15-T0 B4-N15-T1)
fi
cargo build --locked --quiet --release -p suspctl-benches --bin step_count
bin=target/release/step_count
echo "| problem | leaves | regions / stored | nodes | depth | f32 / f64 B | tree s | min / median / worst Ir | paths | worst path Ir |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for p in "${problems[@]}"; do
    order=${p:1:1}
    for kind in empc empclaw; do
        c="${kind}${order}_f32"
        leaves=$([ "$kind" = empc ] && echo candidates || echo law)
        dir=$(mktemp -d)
        if ! timeout "$limit" "$bin" "$c" "$states" --problem "$p" --prepare > "$dir/figures.json" 2> "$dir/err"; then
            echo "| $p | $leaves | not built within ${limit} s or failed: $(tail -c 200 "$dir/err" | tr '\n|' ' /') | | | | | | | |"
            rm -rf "$dir" "${TMPDIR:-/tmp}/suspctl_step_count_${c}_${states}_${p}.bin"
            continue
        fi
        valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" --collect-atstart=no \
            --toggle-collect='*Controller<T>::step' --dump-after='*Controller<T>::step' \
            "$bin" "$c" "$states" --problem "$p" >/dev/null 2>&1
        # Through find and xargs: a large tree's dumps overflow an argument list.
        find "$dir" -name 'cg.out.*' -print0 | xargs -0 awk '/^totals:/ { k = split(FILENAME, part, "."); print part[k], $2 }' > "$dir/counts"
        seeded=$(awk -v s="$states" '$1 <= s { print $2 }' "$dir/counts" | sort -n | awk '
            { v[NR] = $1 } END { printf "%d / %d / %d", v[1], v[int((NR + 1) / 2)], v[NR] }')
        paths=$(awk -v s="$states" '$1 > s { n++; if ($2 > w) w = $2 } END { printf "%d | %d", n, w }' "$dir/counts")
        figures=$(python3 -c 'import json, sys
print("{regions} / {stored} | {nodes} | {depth} | {bytes_f32} / {bytes_f64} | {tree_s}".format(**json.load(open(sys.argv[1]))))' "$dir/figures.json")
        echo "| $p | $leaves | $figures | $seeded | $paths |"
        rm -rf "$dir" "${TMPDIR:-/tmp}/suspctl_step_count_${c}_${states}_${p}.bin"
    done
done
