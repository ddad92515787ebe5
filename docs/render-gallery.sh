#!/usr/bin/env bash
# Renders every gallery scene at its committed settings into docs/images/ and
# rewrites docs/gallery.md with each image, its numbers and the command that
# reproduces it. Run from anywhere: bash docs/render-gallery.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# The gallery is scenes/gallery.txt (first column; `#` starts a comment),
# the same list the snapshot tests check.
mapfile -t scenes < <(sed -e 's/#.*//' scenes/gallery.txt | awk 'NF { print $1 }')

cargo build --release --quiet
machine="$(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -n 1), $(rustc --version)"
out=docs/gallery.md
{
  echo "# Gallery"
  echo
  echo "One scene per sample image the report lists, rendered by rtx at the settings committed in"
  echo "\`scenes/\`. Regenerate every image and this page with:"
  echo
  echo '```sh'
  echo "bash docs/render-gallery.sh"
  echo '```'
  echo
  echo "Times and rays/s were measured on: $machine ($(date -u +%Y-%m-%d))."
  echo "Each render used every core (the scenes set \`Multithread\`)."
  echo
} > "$out"
for name in "${scenes[@]}"; do
  scene="scenes/$name.ron"
  image="docs/images/$name.png"
  summary=$(./target/release/rtx render "$scene" -o "$image")
  resolution=$(sed -E 's/^[^:]*: ([0-9]+x[0-9]+),.*/\1/' <<< "$summary")
  seconds=$(sed -E 's/.*; ([0-9.]+) s,.*/\1/' <<< "$summary")
  mrays=$(sed -E 's/.* ([0-9.]+) Mrays\/s.*/\1/' <<< "$summary")
  spp=$(sed -E 's/.*; ([0-9]+) spp.*/\1/' <<< "$summary")
  rays=$(sed -E 's/.*rays: ([^;]*);.*/\1/' <<< "$summary")
  {
    echo "## $name"
    echo
    sed -n '/^\/\//!q; s/^\/\/ \{0,1\}//p' "$scene"
    echo
    echo "![$name](images/$name.png)"
    echo
    echo "| resolution | samples per pixel | render time | rays | throughput |"
    echo "|---|---|---|---|---|"
    echo "| $resolution | $spp | $seconds s | $rays | $mrays Mrays/s |"
    echo
    echo '```sh'
    echo "cargo run --release -- render $scene -o $image"
    echo '```'
    echo
  } >> "$out"
  if [ "$name" = aa_00 ]; then
    # Before and after texture filtering: the same scene point-sampled.
    before="docs/images/aa_00_nearest.png"
    sed 's/Checker(/Checker(filter: Nearest, /' "$scene" > target/aa_00_nearest.ron
    ./target/release/rtx render target/aa_00_nearest.ron -o "$before" --quiet
    {
      echo "Texture filtering, before and after: the same scene with the checker point-sampled"
      echo "('filter: Nearest', the report's way, left) and filtered over each pixel's footprint"
      echo "(the default, right), both at one sample per pixel."
      echo
      echo "| filter: Nearest | default (footprint-filtered) |"
      echo "|---|---|"
      echo "| ![aa_00 point-sampled](images/aa_00_nearest.png) | ![aa_00 filtered](images/aa_00.png) |"
      echo
    } >> "$out"
  fi
  echo "$summary"
done
