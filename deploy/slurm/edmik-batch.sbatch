#!/bin/bash
# edmik batch as a Slurm job array: task K of N runs shard K/N of the goals
# and writes $RESULTS/shard-K.jsonl. The N shards together are exactly one
# unsharded run; edmik-merge.sbatch then writes $RESULTS/summary.json.
# Step by step, with choosing N and checking the result: docs/cluster.md.
#
# Submit from the checkout (the log folder must exist before the job starts):
#
#   export N=100 SCENES=/shared/edmik/scenes/iiwa14-free-1e7.toml RESULTS=/shared/edmik/run-1
#   mkdir -p logs "$RESULTS"
#   jid=$(sbatch --parsable --array=0-$((N-1)) deploy/slurm/edmik-batch.sbatch)
#   sbatch --dependency=afterok:${jid%%;*} deploy/slurm/edmik-merge.sbatch
#
# sbatch passes the environment on, so both jobs see N, SCENES, RESULTS and:
#   EDMIK       the binary (default: edmik on PATH, e.g. from
#               `cargo install --path .`; or $PWD/target/release/edmik)
#   EDMIK_ARGS  other batch flags (default: --no-ablation; set it empty to
#               run the one-attempt ablation too, up to about 3x the work)
# SCENES, RESULTS and EDMIK must be on storage every node sees, and a
# scene's robots/ folder beside it (URDF paths are relative to the scene).
#
# N: N wins where it is set; otherwise the array's task count, which must
# then be the full array 0..count-1. Rerunning one shard (sbatch --array=7
# ...) therefore needs N set, or it would run a different sharding.
#
# Failures: a task that is preempted or requeued (--requeue), or rerun by
# hand (scontrol requeue JOBID_K, or sbatch --array=K with the same N,
# SCENES, RESULTS, EDMIK_ARGS), resumes from its file: it keeps the complete
# records, drops a torn last line, and solves only the goals not yet in it.
# Use one RESULTS folder per run: a rerun with other scenes or flags needs
# a new folder.
#
#SBATCH --job-name=edmik-batch
#SBATCH --array=0-99
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --output=logs/edmik-batch-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue

set -euo pipefail

EDMIK=${EDMIK:-edmik}
: "${SCENES:?set SCENES to the scene files (space-separated) on shared storage}"
: "${RESULTS:?set RESULTS to a shared folder for this run}"
if [ -z "${EDMIK_ARGS+set}" ]; then EDMIK_ARGS=--no-ablation; fi
K=${SLURM_ARRAY_TASK_ID:?submit as an array: sbatch --array=0-\$((N-1))}

if [ -n "${N:-}" ]; then
    SHARDS=$N
else
    SHARDS=${SLURM_ARRAY_TASK_COUNT:?}
    if [ "${SLURM_ARRAY_TASK_MIN:-}" != 0 ] || [ "$((SLURM_ARRAY_TASK_MAX + 1))" != "$SHARDS" ]; then
        echo "edmik-batch: the array is not 0..count-1; set N, the number of shards" >&2
        exit 2
    fi
fi

mkdir -p "$RESULTS"
echo "edmik-batch: shard $K/$SHARDS on $(hostname), restart ${SLURM_RESTART_COUNT:-0}, $(date -Is)"

# SCENES and EDMIK_ARGS are split into words (and globs) on purpose.
# shellcheck disable=SC2086
exec "$EDMIK" batch $SCENES $EDMIK_ARGS \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "$K/$SHARDS" \
    --jsonl "$RESULTS/shard-$K.jsonl" \
    --quiet
