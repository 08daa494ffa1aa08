#!/bin/bash
# Joins the shards of contrib/slurm/sweep-array.sh once the array has ended:
#
#   jid=$(sbatch --parsable --array=0-15 contrib/slurm/sweep-array.sh SWEEP OUT 16)
#   sbatch --dependency=afterany:$jid contrib/slurm/merge.sh OUT [MERGED]
#
# afterany, not afterok: with afterok a task that was cancelled, pre-empted
# or timed out leaves the merge pending for ever (its dependency can never
# be satisfied), even after the task is resubmitted. The merge checks that
# every run of the sweep is there before it writes anything: when some
# are missing it fails, naming each incomplete shard (how many of its runs
# it has), and says which array indices to resubmit; resubmit them (they
# resume) and submit the merge again after them:
#
#   jid2=$(sbatch --parsable --array=3 contrib/slurm/sweep-array.sh SWEEP OUT 16)
#   sbatch --dependency=afterany:$jid2 contrib/slurm/merge.sh OUT [MERGED]
#
# OUT holds the shard-I directories; the merged results.csv, summary.csv
# and plots go to MERGED (default OUT/merged). sweep-merge also refuses
# shards of different sweeps and a run present twice.
#SBATCH --job-name=shoal-merge
#SBATCH --time=00:30:00
set -euo pipefail
out=${1:?usage: merge.sh OUT [MERGED]}
merged=${2:-$out/merged}
exec "${SHOAL:-shoal}" sweep-merge "$out" --out "$merged"
