#!/usr/bin/env bash
# The farm workflow on a real single-node Slurm (scripts/slurm/local_cluster.sh):
#
# 1. an 8-task job array renders a gallery scene in tiles, with the merge
#    chained by afterok; one task is cancelled (scancel of one index), so
#    the merge never runs; `rtx merge` names the missing tile; only that
#    index is resubmitted (sbatch --array=K); the merge job then writes an
#    image byte-identical to a one-machine `rtx render`;
# 2. a merge job given a tile of another scene fails with exit 2 and says so.
#
#   RTX=path/to/rtx bash tests/slurm/farm_test.sh [WORK_DIR]
#
# Starts the daemons itself and stops them by PID on any exit.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
rtx=${RTX:?set RTX to the rtx binary}
work=${1:-$(mktemp -d)}
mkdir -p "$work"
work=$(cd "$work" && pwd)
cluster=$work/cluster
trap 'bash "$root/scripts/slurm/local_cluster.sh" stop "$cluster"' EXIT
eval "$(bash "$root/scripts/slurm/local_cluster.sh" start "$cluster" 8)"

fail() { echo "farm_test: FAILED: $*" >&2; exit 1; }

# Waits until job $1 has left the queue (or, with a state given as $2,
# until it is in that state), at most 300 s.
wait_for() {
  for _ in $(seq 3000); do
    states=$(squeue -h -j "$1" -o %T 2> /dev/null || true)
    if [ -z "$states" ]; then return 0; fi
    if [ -n "${2:-}" ] && grep -qx "$2" <<< "$states"; then return 0; fi
    sleep 0.1
  done
  fail "job $1 still queued after 300 s: $states"
}
# JobState and ExitCode of every record of job $1, one per line.
job_states() { scontrol show job "$1" | grep -oE 'JobState=[A-Z_]+|ExitCode=[0-9:]+' | paste - -; }

scene=$root/scenes/hyperboloid.ron
size=(--width 160 --height 120)
tiles=8
"$rtx" render "$scene" "${size[@]}" -o "$work/one_machine.png" --quiet

# 1. The array with the merge chained, held so that one task can be
#    cancelled before it runs.
tile_dir=$work/tiles
out=$work/merged.png
ids=$(SBATCH_ARGS=--hold CPUS=1 RTX=$rtx bash "$root/scripts/slurm/submit.sh" \
  "$scene" "$tiles" "$tile_dir" "$out" "${size[@]}")
echo "$ids"
array_job=$(sed -E 's/tiles: job ([0-9]+).*/\1/' <<< "$ids")
merge_job=$(sed -E 's/.*merge: job ([0-9]+).*/\1/' <<< "$ids")
scancel "${array_job}_5"
scontrol release "$array_job"
scontrol release "$merge_job"
wait_for "$array_job"
# A pending task that is cancelled leaves no record; a running one is CANCELLED.
task5=$(scontrol show job "${array_job}_5" 2>&1 || true)
grep -qE 'JobState=CANCELLED|not found|Invalid job id' <<< "$task5" || fail "task 5 was not cancelled: $task5"
[ ! -e "$tile_dir/tile_5.png" ] || fail "the cancelled task wrote its tile"
[ "$(job_states "$array_job" | grep -c 'COMPLETED.*0:0')" = 7 ] || fail "7 tasks should complete: $(job_states "$array_job")"
# afterok can no longer be met: the merge must not have run.
for _ in $(seq 300); do
  reason=$(squeue -h -j "$merge_job" -o %r)
  [ "$reason" = DependencyNeverSatisfied ] && break
  sleep 0.1
done
[ "$reason" = DependencyNeverSatisfied ] || fail "merge job should wait forever, reason: $reason"
scancel "$merge_job"
[ ! -e "$out" ] || fail "no merged image may exist yet"

set +e
message=$("$rtx" merge "$tile_dir"/tile_*.png -o "$out" 2>&1)
status=$?
set -e
[ "$status" = 2 ] || fail "merge with a missing tile should exit 2, got $status: $message"
grep -q "missing tile 5 of 8" <<< "$message" || fail "merge should name tile 5: $message"
grep -q "sbatch --array=5" <<< "$message" || fail "merge should say how to resubmit: $message"
[ ! -e "$out" ] || fail "a refused merge must not write the output"
echo "merge refused as it should: $message"

# Resubmit only the missing index, then the merge, chained again.
again=$(sbatch --parsable --array=5 --cpus-per-task=1 --output="$tile_dir/rtx-tile-%A_%a.log" \
  --export=ALL,RTX="$rtx",SCENE="$scene",TILES=$tiles,TILE_DIR="$tile_dir",RTX_ARGS="${size[*]}" \
  "$root/scripts/slurm/render.sbatch")
merge_again=$(sbatch --parsable --dependency=afterok:"$again" --output="$tile_dir/rtx-merge-%j.log" \
  --export=ALL,RTX="$rtx",TILES=$tiles,TILE_DIR="$tile_dir",OUTPUT="$out" \
  "$root/scripts/slurm/merge.sbatch")
wait_for "$merge_again"
job_states "$merge_again" | grep -q 'COMPLETED.*0:0' || fail "merge job: $(job_states "$merge_again"); $(cat "$tile_dir"/rtx-merge-"$merge_again".log)"
cmp "$work/one_machine.png" "$out" || fail "the merged image differs from the one-machine render"
echo "merged image is byte-identical to the one-machine render"

# 2. A tile of another scene: the merge job fails cleanly (exit 2).
"$rtx" render "$root/scenes/minimal.ron" "${size[@]}" --tile 3/$tiles -o "$tile_dir/tile_3.png" --quiet
rm -f "$work/mixed.png"
mixed=$(sbatch --parsable --output="$tile_dir/rtx-merge-mixed.log" \
  --export=ALL,RTX="$rtx",TILES=$tiles,TILE_DIR="$tile_dir",OUTPUT="$work/mixed.png" \
  "$root/scripts/slurm/merge.sbatch")
wait_for "$mixed"
job_states "$mixed" | grep -q 'FAILED.*2:0' || fail "the mixed merge should fail with exit 2: $(job_states "$mixed")"
grep -q "not from the same render" "$tile_dir/rtx-merge-mixed.log" || fail "the log should say why: $(cat "$tile_dir/rtx-merge-mixed.log")"
[ ! -e "$work/mixed.png" ] || fail "a refused merge must not write the output"
echo "merge job of mixed scenes failed as it should: $(cat "$tile_dir/rtx-merge-mixed.log")"
echo "farm_test: ok"
