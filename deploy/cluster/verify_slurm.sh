#!/bin/bash
# skyarm verify as a Slurm array job: one array task per shard, then one merge job.
# docs/verification.md. Every task writes its own directory under $OUT on a filesystem the
# nodes share; the merge checks that every shard is there once, of the same configuration.
#
#   SHARDS=16 OUT=/shared/verify-envelope CONFIG=deploy/verify/paper_envelope.yaml \
#     sbatch --array=0-15 deploy/cluster/verify_slurm.sh
#   sbatch --dependency=afterok:<array job id> --export=ALL,MERGE=1,SHARDS=16,OUT=... \
#     deploy/cluster/verify_slurm.sh
#
# Or in one go: deploy/cluster/verify_slurm.sh submit (submits both, prints the job ids).
#SBATCH --job-name=skyarm-verify
#SBATCH --cpus-per-task=8
#SBATCH --mem-per-cpu=200M
#SBATCH --time=01:00:00
#SBATCH --output=skyarm-verify-%A_%a.log
set -euo pipefail

SKYARM="${SKYARM:-build/bin/skyarm}"
CONFIG="${CONFIG:-deploy/verify/paper_envelope.yaml}"
OUT="${OUT:-verify-cluster}"
SHARDS="${SHARDS:-16}"

if [ "${1:-}" = "submit" ]; then
  array=$(sbatch --parsable --array=0-$((SHARDS - 1)) --export=ALL,SKYARM="$SKYARM",CONFIG="$CONFIG",OUT="$OUT",SHARDS="$SHARDS" "$0")
  merge=$(sbatch --parsable --dependency=afterok:"$array" --cpus-per-task=1 \
    --export=ALL,MERGE=1,SKYARM="$SKYARM",OUT="$OUT",SHARDS="$SHARDS" "$0")
  echo "array job $array, merge job $merge"
  exit 0
fi

if [ -n "${MERGE:-}" ]; then
  dirs=()
  for ((i = 0; i < SHARDS; i++)); do dirs+=("$OUT/shard-$i"); done
  exec "$SKYARM" verify merge --out "$OUT/report" "${dirs[@]}"
fi

: "${SLURM_ARRAY_TASK_ID:?run as an array job (sbatch --array=0-$((SHARDS - 1)))}"
exec "$SKYARM" verify --config "$CONFIG" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT/shard-$SLURM_ARRAY_TASK_ID"
