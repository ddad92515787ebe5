#!/usr/bin/env bash
# Tile balance: renders every tile of an N-tile plan, one after another on
# one thread, once with cost-balanced bands (`--split cost`, the default)
# and once with equal-height bands (`--split rows`), and prints each
# tile's render seconds and rays with the slowest tile against the mean.
# A farm's wall time is its slowest tile, so max/mean is the figure that
# matters (1.00 is perfect balance).
#
#   bash benches/tile_balance.sh [SCENE] [N] [extra rtx render args...]
#   (default scenes/refraction.ron 8 --spp 4)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-scenes/refraction.ron}
tiles=${2:-8}
shift $(( $# > 2 ? 2 : $# ))
extra=("$@")
if [ ${#extra[@]} -eq 0 ]; then extra=(--spp 4); fi
cargo build --release --quiet --bin rtx
out=target/bench/tiles
mkdir -p "$out"
echo "scene $scene, $tiles tiles, ${extra[*]}, 1 thread per tile"
for split in cost rows; do
  echo
  echo "| split | tile | rows | render s | Mrays |"
  echo "|---|---|---|---|---|"
  times=()
  for ((k = 0; k < tiles; k++)); do
    line=$(./target/release/rtx render "$scene" --tile "$k/$tiles" --split "$split" --threads 1 \
      -o "$out/tile_$k.png" "${extra[@]}")
    seconds=$(sed -E 's|.*; ([0-9.]+) s, [0-9.]+ Mrays/s.*|\1|' <<< "$line")
    rays=$(grep -oE '[0-9]+ (camera|shadow|reflection|refraction)' <<< "$line" | awk '{ s += $1 } END { print s }')
    rows=$(./target/release/rtx plan "$scene" --tiles "$tiles" --split "$split" "${extra[@]}" \
      | grep "^tile $k/" | sed -E 's|.*rows ([0-9.]+).*|\1|')
    echo "| $split | $k | $rows | $seconds | $(awk -v r="$rays" 'BEGIN { printf "%.2f", r / 1e6 }') |"
    times+=("$seconds")
  done
  printf '%s\n' "${times[@]}" | awk -v name="$split" \
    '{ s += $1; if ($1 > m) m = $1 } END { printf "\n%s: slowest tile %.3f s, mean %.3f s, max/mean %.2f\n", name, m, s / NR, m / (s / NR) }'
done
