#!/usr/bin/env bash
# Submits a farm render: a job array of N tile tasks, then a merge job that
# waits for all of them (afterok). Prints the two job ids.
#
#   bash scripts/slurm/submit.sh SCENE N TILE_DIR OUTPUT [rtx render options...]
#
# Environment: RTX (the rtx binary, default `rtx`), SBATCH_ARGS (extra
# sbatch options for both jobs, e.g. "--partition=gpu --time=02:00:00"),
# CPUS (cpus-per-task of a tile, default 2; rtx uses that many threads).
# Resubmit failed tiles only with:
#   sbatch --array=3,7 --export=ALL,RTX=...,SCENE=...,TILES=N,TILE_DIR=... scripts/slurm/render.sbatch
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n '2,13p' "$0" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
scene=$1 tiles=$2 tile_dir=$3 output=$4
shift 4
rtx=${RTX:-rtx}
mkdir -p "$tile_dir"
# The plan checks the scene and the tile count before anything is queued.
array=$("$rtx" plan "$scene" --tiles "$tiles" --array "$@")
# shellcheck disable=SC2086 # SBATCH_ARGS is a list of options
array_job=$(sbatch --parsable ${SBATCH_ARGS:-} --array="$array" --cpus-per-task="${CPUS:-2}" \
  --output="$tile_dir/rtx-tile-%A_%a.log" \
  --export=ALL,RTX="$rtx",SCENE="$scene",TILES="$tiles",TILE_DIR="$tile_dir",RTX_ARGS="$*" \
  "$here/render.sbatch")
array_job=${array_job%%;*}
# shellcheck disable=SC2086
merge_job=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency=afterok:"$array_job" \
  --output="$tile_dir/rtx-merge-%j.log" \
  --export=ALL,RTX="$rtx",TILES="$tiles",TILE_DIR="$tile_dir",OUTPUT="$output" \
  "$here/merge.sbatch")
merge_job=${merge_job%%;*}
echo "tiles: job $array_job (array $array); merge: job $merge_job"
