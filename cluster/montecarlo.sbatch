#!/bin/bash
# One slice of an `ema montecarlo` campaign per Slurm array task: task K of
# an array 1-M runs `--shard K/M` into "$EMA_OUT/shard-K". cluster/submit
# submits it with the merge job; see docs/cluster.md.
#
# Settings (environment, exported to the job; defaults in brackets):
#   EMA           the ema binary [ema, from PATH]
#   EMA_RUNS      --runs N, runs per class [20000]
#   EMA_SEED      the campaign's seed [0]
#   EMA_FAULTS    --faults KINDS [unset: ema's default]
#   EMA_FIDELITY  averaged or switching [averaged]
#   EMA_CONFIG    --config FILE.toml [unset: the default actuator]; ema
#                 writes it into runs.csv as given, so a relative path
#                 (to the directory the job runs in) keeps the merge equal
#                 to a local run with the same --config
#   EMA_OUT       the campaign's base directory [ema-montecarlo]
#   EMA_SHARDS    M [the array's task count]; set it when resubmitting
#                 only some tasks (e.g. --array=17,42) of a 1-M campaign
#   EMA_RESUME    1: pass --resume (also done when Slurm requeued the task)
#
#SBATCH --job-name=ema-mc
#SBATCH --array=1-100
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=ema-mc-%A_%a.out
set -euo pipefail

fail() {
    echo "montecarlo.sbatch: $*" >&2
    exit 2
}

is_count() { [[ $1 =~ ^[1-9][0-9]*$ ]]; }

[[ -n ${SLURM_ARRAY_TASK_ID:-} ]] ||
    fail "not an array task: submit with sbatch --array=1-M (or cluster/submit)"
task=$SLURM_ARRAY_TASK_ID
if [[ -n ${EMA_SHARDS:-} ]]; then
    shards=$EMA_SHARDS
else
    shards=${SLURM_ARRAY_TASK_COUNT:-}
    # Without EMA_SHARDS the array itself must be 1-M, every task present.
    if [[ ${SLURM_ARRAY_TASK_MIN:-1} != 1 || ${SLURM_ARRAY_TASK_MAX:-$shards} != "$shards" ]]; then
        fail "array ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?} with ${shards:-?} tasks is not 1-M: use --array=1-M, or set EMA_SHARDS=M for a subset"
    fi
fi
is_count "$task" || fail "array task id '$task' is not in 1..M (the array must start at 1)"
is_count "$shards" || fail "shard count '$shards' is not a positive integer"
((task <= shards)) || fail "array task $task is above the shard count $shards"

ema=${EMA:-ema}
runs=${EMA_RUNS:-20000}
seed=${EMA_SEED:-0}
faults=${EMA_FAULTS:-}
fidelity=${EMA_FIDELITY:-averaged}
config=${EMA_CONFIG:-}
base=${EMA_OUT:-ema-montecarlo}
out=$base/shard-$task

args=(montecarlo --runs "$runs" --seed "$seed" --fidelity "$fidelity")
if [[ -n $faults ]]; then args+=(--faults "$faults"); fi
if [[ -n $config ]]; then args+=(--config "$config"); fi
args+=(--out "$out" --shard "$task/$shards")
if [[ ${EMA_RESUME:-0} == 1 || ${SLURM_RESTART_COUNT:-0} != 0 ]]; then args+=(--resume); fi

# rayon's pool: the CPUs Slurm gave the task, not every core of the node.
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}

mkdir -p "$base"
echo "ema-mc: task $task of $shards on $(hostname), job ${SLURM_ARRAY_JOB_ID:-?}_$task, $RAYON_NUM_THREADS threads"
echo "ema-mc: $ema ${args[*]}"
start=$SECONDS
status=0
"$ema" "${args[@]}" || status=$?
echo "ema-mc: shard $task/$shards exit status $status after $((SECONDS - start)) s"
exit "$status"
