#!/usr/bin/env bash
# Scaling benchmark: the many_spheres_N grid (640x480, 1 spp, depth 2) for
# N = 100 ... 1,000,000, rendered by rtx and, when it is installed, by
# POV-Ray 3.7 on the same machine in the same run.
#
#   bash benches/scaling.sh [N ...]            (default 100 1000 10000 100000 1000000)
#
# Prints a Markdown table (build s, render s, rays/s, wall s and peak RSS per
# N, POV-Ray's trace time and RSS, and their ratio), a table of where the
# BVH starts to pay (small N, linear scan against BVH), and writes
# target/bench/scaling.csv and target/bench/scaling.png (log-log time
# against N). Needs GNU time (/usr/bin/time, Debian package `time`);
# POV-Ray is `apt-get install povray`.
set -euo pipefail
cd "$(dirname "$0")/.."

sizes=("$@")
if [ ${#sizes[@]} -eq 0 ]; then sizes=(100 1000 10000 100000 1000000); fi
if [ ! -x /usr/bin/time ]; then
  echo "benches/scaling.sh needs GNU time: apt-get install time" >&2
  exit 2
fi
cargo build --release --quiet --bin rtx --example bench_scenes --example plot_scaling
out=target/bench
scenes=$out/scenes
mkdir -p "$scenes"
./target/release/examples/bench_scenes "$scenes" "${sizes[@]}" 1 2 4 8 16 32 64 300 1000 3000 10000 30000 > /dev/null

have_povray=0
if command -v povray > /dev/null; then have_povray=1; fi

# Fields of the rtx summary line.
field() { sed -E "s|.*$1.*|\\1|" <<< "$2"; }

csv=$out/scaling.csv
echo "n,rtx_build_s,rtx_render_s,rtx_rays_per_s,rtx_wall_s,rtx_rss_mb,povray_render_s,povray_rss_mb" > "$csv"
echo "| spheres | rtx tree (auto) | rtx tree build s | rtx render s | rtx Mrays/s | rtx wall s (load+build+render) | rtx RSS MB | POV-Ray render s | POV-Ray RSS MB | POV-Ray / rtx render |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for n in "${sizes[@]}"; do
  scene=$scenes/many_spheres_$n.ron
  summary=$(/usr/bin/time -f "TIME %e %M" ./target/release/rtx render "$scene" -o "$out/rtx_$n.png" 2>&1)
  stats=$(grep -v '^TIME' <<< "$summary")
  wall=$(grep '^TIME' <<< "$summary" | awk '{print $2}')
  rss=$(grep '^TIME' <<< "$summary" | awk '{printf "%.1f", $3 / 1024}')
  render=$(field '; ([0-9.]+) s, [0-9.]+ Mrays/s' "$stats")
  mrays=$(field ' ([0-9.]+) Mrays/s' "$stats")
  build=$(grep -q 'built in' <<< "$stats" && field 'built in ([0-9.]+) s' "$stats" || echo 0)
  tree=$(grep -oE '; (linear|bvh|wide)[^:;]*:' <<< "$stats" | head -1 | sed -E 's/^; //; s/:$//')
  pov_render="-"; pov_rss="-"; ratio="-"
  if [ "$have_povray" = 1 ]; then
    pov=$(/usr/bin/time -f "TIME %e %M" povray "+I$scenes/many_spheres_$n.pov" "+O$out/povray_$n.png" +FN +W640 +H480 -D +WT2 File_Gamma=1.0 -A 2>&1)
    pov_render=$(grep 'Trace Time' <<< "$pov" | sed -E 's/.*\(([0-9.]+) seconds\).*/\1/')
    pov_rss=$(grep '^TIME' <<< "$pov" | awk '{printf "%.1f", $3 / 1024}')
    ratio=$(awk -v p="$pov_render" -v r="$render" 'BEGIN { printf "%.2f", p / r }')
  fi
  echo "$n,$build,$render,$(awk -v m="$mrays" 'BEGIN { print m * 1e6 }'),$wall,$rss,$pov_render,$pov_rss" >> "$csv"
  echo "| $n | $tree | $build | $render | $mrays | $wall | $rss | $pov_render | $pov_rss | $ratio |"
done

echo
echo "Where the BVH starts to pay (render s, fastest of 3):"
echo
echo "| spheres | linear scan | BVH |"
echo "|---|---|---|"
fastest() {
  local best=
  for _ in 1 2 3; do
    local s
    s=$(./target/release/rtx render "$1" -o "$out/small.png" --accel "$2")
    s=$(field '; ([0-9.]+) s, [0-9.]+ Mrays/s' "$s")
    if [ -z "$best" ] || awk -v a="$s" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$s; fi
  done
  echo "$best"
}
for n in 1 2 4 8 16 32 64; do
  scene=$scenes/many_spheres_$n.ron
  echo "| $n | $(fastest "$scene" linear) | $(fastest "$scene" bvh) |"
done

echo
echo "Where the wide tree starts to pay (render s, fastest of 3):"
echo
echo "| spheres | BVH | wide |"
echo "|---|---|---|"
for n in 64 300 1000 3000 10000 30000; do
  scene=$scenes/many_spheres_$n.ron
  echo "| $n | $(fastest "$scene" bvh) | $(fastest "$scene" wide) |"
done

./target/release/examples/plot_scaling "$csv" "$out/scaling.png"
echo
echo "wrote $csv and $out/scaling.png"
