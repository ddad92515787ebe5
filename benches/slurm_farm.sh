#!/usr/bin/env bash
# Farm timing on a local single-node Slurm (scripts/slurm/local_cluster.sh,
# 8 CPUs declared on this machine whatever it has): the wall time from
# submitting N tile tasks (1 thread each) plus the chained merge to the
# merged image, for N = 1, 2, 4, 8; one `rtx render` with as many threads
# as the machine has, for the efficiency; and the scheduler's overhead per
# task, from an array of tasks that render a 1x1 image.
#
#   bash benches/slurm_farm.sh [SCENE] [rtx render options...]
#   (default scenes/refraction.ron --spp 16)
# Needs root and Debian's slurmctld slurmd slurm-client munge.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
scene=${1:-scenes/refraction.ron}
shift $(( $# > 0 ? 1 : 0 ))
options=("$@")
if [ ${#options[@]} -eq 0 ]; then options=(--spp 16); fi
cargo build --release --quiet --bin rtx
rtx=$root/target/release/rtx
work=$(mktemp -d)
chmod 755 "$work" # munged needs its socket's folders searchable by all
trap 'bash scripts/slurm/local_cluster.sh stop "$work/cluster"; rm -rf "$work"' EXIT
eval "$(bash scripts/slurm/local_cluster.sh start "$work/cluster" 8)"

now() { date +%s.%N; }
wait_gone() { while [ -n "$(squeue -h -j "$1" 2> /dev/null)" ]; do sleep 0.05; done; }

start=$(now)
"$rtx" render "$scene" "${options[@]}" -o "$work/one.png" --quiet
one=$(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
echo "scene $scene, ${options[*]}; one rtx render ($(nproc) threads): $one s wall"
echo
echo "| tasks | tiles done s | merged s (submit to merged image) | speed-up over one render | byte-identical |"
echo "|---|---|---|---|---|"
for n in 1 2 4 8; do
  dir=$work/tiles_$n
  start=$(now)
  ids=$(CPUS=1 RTX=$rtx bash scripts/slurm/submit.sh "$scene" "$n" "$dir" "$dir/merged.png" "${options[@]}")
  array_job=$(sed -E 's/tiles: job ([0-9]+).*/\1/' <<< "$ids")
  merge_job=$(sed -E 's/.*merge: job ([0-9]+).*/\1/' <<< "$ids")
  wait_gone "$array_job"
  tiles_done=$(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
  wait_gone "$merge_job"
  wall=$(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }')
  same=no
  cmp -s "$work/one.png" "$dir/merged.png" && same=yes
  echo "| $n | $tiles_done | $wall | $(awk -v a="$one" -v b="$wall" 'BEGIN { printf "%.2f", a / b }') | $same |"
done
echo
dir=$work/tiny
start=$(now)
ids=$(CPUS=1 RTX=$rtx bash scripts/slurm/submit.sh scenes/minimal.ron 8 "$dir" "$dir/merged.png" --width 1 --height 8)
array_job=$(sed -E 's/tiles: job ([0-9]+).*/\1/' <<< "$ids")
merge_job=$(sed -E 's/.*merge: job ([0-9]+).*/\1/' <<< "$ids")
wait_gone "$array_job"
echo "scheduler overhead: 8 one-row tasks done $(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }') s after submit"
wait_gone "$merge_job"
echo "scheduler overhead: 8 one-row tasks and their merge took $(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }') s from submit to merged"
