#!/bin/bash
# Merges the shards of edmik-batch.sbatch into $RESULTS/summary.json: the
# same document as one unsharded `edmik batch --json` run of the same scenes
# with the same flags (every field but the times). The per-scene table goes
# to this job's log. Submit it after the array (see edmik-batch.sbatch):
#
#   jid=$(sbatch --parsable --array=0-$((N-1)) deploy/slurm/edmik-batch.sbatch)
#   sbatch --dependency=afterok:${jid%%;*} deploy/slurm/edmik-merge.sbatch
#
# afterok waits for every task of the array to succeed. If a task fails,
# this job stays pending (DependencyNeverSatisfied) or is cancelled,
# depending on the cluster: scancel it, rerun the shard, and submit this
# script again by hand.
#
# Needs N, RESULTS and (optionally) EDMIK in the environment, as for the array.
# Memory: about 20 bytes a goal (40 with the ablation), 200 MB for 10^7 goals.
#
#SBATCH --job-name=edmik-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=01:00:00
#SBATCH --output=logs/edmik-merge-%j.out

set -euo pipefail

EDMIK=${EDMIK:-edmik}
: "${N:?set N, the number of shards}"
: "${RESULTS:?set RESULTS, the run folder of the array}"

shopt -s nullglob
files=("$RESULTS"/shard-*.jsonl)
if [ "${#files[@]}" -ne "$N" ]; then
    echo "edmik-merge: ${#files[@]} shard files in $RESULTS, expected $N" >&2
    exit 2
fi

# Status 2 with a summary: a scene could not run (its error is in the
# summary's "errors"). Status 2 without: a file could not be read.
status=0
"$EDMIK" merge "${files[@]}" --json > "$RESULTS/summary.json.part" || status=$?
if [ -s "$RESULTS/summary.json.part" ]; then
    mv "$RESULTS/summary.json.part" "$RESULTS/summary.json"
    "$EDMIK" merge "${files[@]}" || true
    echo "edmik-merge: wrote $RESULTS/summary.json"
fi
exit "$status"
