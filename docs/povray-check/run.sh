#!/usr/bin/env bash
# Cross-checks rtx against POV-Ray 3.7 on the same scene (lambert.ron /
# lambert.pov) and compares them with `rtx diff`. Needs povray
# (`apt-get install povray`). Run from anywhere: bash docs/povray-check/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
command -v povray >/dev/null || { echo "povray not found: apt-get install povray" >&2; exit 2; }
out="${TMPDIR:-/tmp}/rtx-povray-check"
mkdir -p "$out"
cargo build --release --quiet
povray +I"$here/lambert.pov" +O"$out/povray.png" +W320 +H240 -A +FN File_Gamma=sRGB -D -V >/dev/null 2>&1
./target/release/rtx render "$here/lambert.ron" -o "$out/rtx.png" -q
# Tolerance: at most 0.2% of pixels more than 2 steps apart (silhouette and
# horizon pixels, where the two renderers' pixel-centre rays differ by
# rounding, may flip between object and background).
./target/release/rtx diff "$out/povray.png" "$out/rtx.png" -o "$out/difference.png" \
    --pixel-threshold 2 --max-fraction 0.002 --max-rmse 0.02
