#!/usr/bin/env bash
# rtx's BVH against the obvhs crate on the many_spheres_N grid: build time
# and nearest-hit ray rate on the same primitives and rays, one thread.
#
#   bash benches/bvh_against_obvhs.sh [N ...]     (default 100 10000 100000 1000000)
#
# Prints a Markdown table (examples/bvh_against_obvhs.rs says what is timed).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=("$@")
if [ ${#sizes[@]} -eq 0 ]; then sizes=(100 10000 100000 1000000); fi
cargo build --release --quiet --example bench_scenes --example bvh_against_obvhs
scenes=target/bench/scenes
mkdir -p "$scenes"
./target/release/examples/bench_scenes "$scenes" "${sizes[@]}" > /dev/null
files=()
for n in "${sizes[@]}"; do files+=("$scenes/many_spheres_$n.ron"); done
./target/release/examples/bvh_against_obvhs "${files[@]}"
