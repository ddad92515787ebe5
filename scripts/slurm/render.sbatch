#!/usr/bin/env bash
# One tile of a farm render: task K of a job array renders tile K of N.
# Submitted by scripts/slurm/submit.sh (or by hand, see docs/farm.md):
#
#   sbatch --array=0-7 --export=ALL,RTX=rtx,SCENE=scene.ron,TILES=8,TILE_DIR=tiles \
#       scripts/slurm/render.sbatch
#
# Variables: RTX (the rtx binary; default `rtx` on PATH), SCENE, TILES (N),
# TILE_DIR (where tile_K.png goes; shared by all nodes), RTX_ARGS (more
# `rtx render` options, the same for every task: --spp 64, --format png16).
#SBATCH --job-name=rtx-tile
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=rtx-tile-%A_%a.log
set -euo pipefail
: "${SCENE:?set SCENE to the scene file}" "${TILES:?set TILES to the tile count}" "${TILE_DIR:?set TILE_DIR}"
: "${SLURM_ARRAY_TASK_ID:?run this as a job array: sbatch --array=0-$((TILES - 1))}"
# --threads follows --cpus-per-task, so a task uses exactly what it asked for.
# shellcheck disable=SC2086 # RTX_ARGS is a list of options
exec "${RTX:-rtx}" render "$SCENE" --tile "$SLURM_ARRAY_TASK_ID/$TILES" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" -o "$TILE_DIR/tile_$SLURM_ARRAY_TASK_ID.png" ${RTX_ARGS:-}
