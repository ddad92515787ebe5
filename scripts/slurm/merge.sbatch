#!/usr/bin/env bash
# The merge after a farm render: chained to the tile array with
# --dependency=afterok:<array job id>, so it runs once every tile is done.
# Variables: RTX, TILES, TILE_DIR (as for render.sbatch) and OUTPUT (the
# merged .png). `rtx merge` exits 2 and names the missing tiles, or the
# tile from another scene or build, when the tiles do not belong together.
#SBATCH --job-name=rtx-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=rtx-merge-%j.log
set -euo pipefail
: "${TILES:?set TILES}" "${TILE_DIR:?set TILE_DIR}" "${OUTPUT:?set OUTPUT to the merged .png}"
tiles=()
for ((k = 0; k < TILES; k++)); do
  # rtx merge names the tiles that are missing.
  [ -e "$TILE_DIR/tile_$k.png" ] && tiles+=("$TILE_DIR/tile_$k.png")
done
if [ ${#tiles[@]} -eq 0 ]; then
  echo "rtx-merge: no tiles in $TILE_DIR" >&2
  exit 2
fi
exec "${RTX:-rtx}" merge "${tiles[@]}" -o "$OUTPUT"
