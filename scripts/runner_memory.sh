#!/usr/bin/env bash
# Peak memory of the runner against the run's length: `fuzzy-swarm run` of one scene for
# 60 s and for 600 s of simulated time (outputs written, trajectories.csv streamed), peak
# resident set from GNU time. Fails if the long run needs more than 10 % over the short one.
#
#   scripts/runner_memory.sh [SCENE]     (default scenes/three_swarms.ron)
set -euo pipefail
cd "$(dirname "$0")/.."
scene="${1:-scenes/three_swarms.ron}"
if [[ ! -x /usr/bin/time ]]; then
    sudo=""
    if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
    $sudo apt-get install -y --no-install-recommends time \
        || { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends time; }
fi
cargo build --release --locked --bin fuzzy-swarm
bin="${CARGO_TARGET_DIR:-target}/release/fuzzy-swarm"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
peak() {
    /usr/bin/time -f "%M" -o "$out/peak" "$bin" run "$scene" --duration "$1" --out "$out/$1" \
        --quiet --max-robots 100000 --max-steps 100000000 >/dev/null
    cat "$out/peak"
}
short=$(peak 60)
long=$(peak 600)
rows=$(($(wc -l < "$out"/600/*/trajectories.csv) - 1))
echo "$scene: peak resident memory 60 s: $((short / 1024)) MiB ($short KiB), 600 s: $((long / 1024)) MiB ($long KiB), trajectories.csv rows at 600 s: $rows"
awk -v s="$short" -v l="$long" 'BEGIN { r = l / s; printf "ratio %.3f\n", r; exit !(r <= 1.10) }'
