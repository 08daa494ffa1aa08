#!/bin/bash
# One shard of a shoal sweep per Slurm array task.
#
#   sbatch --array=0-15 --cpus-per-task=8 contrib/slurm/sweep-array.sh SWEEP OUT 16
#
# SWEEP  a sweep file or bundled name (e.g. sweeps/beta-h-fig5)
# OUT    a directory on a shared filesystem; task I writes OUT/shard-I
# N      the number of shards (the array's size: give it explicitly, so that
#        one task resubmitted alone, --array=3, still runs shard 3 of N)
#
# SHOAL names the shoal binary (default: `shoal` on PATH); put it on a
# shared filesystem, e.g. SHOAL=$HOME/shoal/target/release/shoal, exported
# to the job (sbatch's default --export=ALL). --jobs follows
# SLURM_CPUS_PER_TASK. Every task runs with --resume: a task that was
# cancelled or pre-empted is completed by submitting it again, and no
# finished run is redone. Merge with contrib/slurm/merge.sh.
#SBATCH --job-name=shoal-sweep
#SBATCH --time=02:00:00
set -euo pipefail
sweep=${1:?usage: sweep-array.sh SWEEP OUT N}
out=${2:?usage: sweep-array.sh SWEEP OUT N}
shards=${3:?usage: sweep-array.sh SWEEP OUT N}
task=${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=0-$((shards - 1))}
exec "${SHOAL:-shoal}" sweep "$sweep" --out "$out/shard-$task" \
  --shard "$task/$shards" --resume --quiet
