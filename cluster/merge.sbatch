#!/bin/bash
# The merge of an `ema montecarlo` campaign's slices: every "$EMA_OUT/shard-K"
# (in the order of K) into "$EMA_OUT/merged". cluster/submit runs it after
# the array job, only when every task of the array succeeded (afterok).
# `ema montecarlo --merge` refuses slices of different campaigns and
# reports missing or duplicated slices. See docs/cluster.md.
#
# Settings (environment): EMA [ema], EMA_OUT [ema-montecarlo], as for
# cluster/montecarlo.sbatch.
#
#SBATCH --job-name=ema-mc-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
#SBATCH --output=ema-mc-merge-%j.out
set -euo pipefail

ema=${EMA:-ema}
base=${EMA_OUT:-ema-montecarlo}

# "shard-K" directories, K a number, sorted by K (not shard-1, shard-10, shard-2).
shopt -s nullglob
keyed=()
for dir in "$base"/shard-*/; do
    dir=${dir%/}
    k=${dir##*/shard-}
    if [[ $k =~ ^[0-9]+$ ]]; then
        keyed+=("$((10#$k)) $dir")
    else
        echo "merge.sbatch: skipping $dir (not shard-K)" >&2
    fi
done
shopt -u nullglob
if ((${#keyed[@]} == 0)); then
    echo "merge.sbatch: no shard-K directory in $base" >&2
    exit 2
fi
shards=()
while IFS= read -r -d '' line; do
    shards+=("${line#* }")
done < <(printf '%s\0' "${keyed[@]}" | sort -z -n -k1,1)

echo "ema-mc-merge: ${#shards[@]} shard directories of $base into $base/merged"
start=$SECONDS
status=0
"$ema" montecarlo --merge "${shards[@]}" --out "$base/merged" || status=$?
echo "ema-mc-merge: exit status $status after $((SECONDS - start)) s"
exit "$status"
