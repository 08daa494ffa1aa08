#!/bin/bash
# Joins the shards of contrib/slurm/sweep-array.sh once they are all done:
#
#   jid=$(sbatch --parsable --array=0-15 contrib/slurm/sweep-array.sh SWEEP OUT 16)
#   sbatch --dependency=afterok:$jid contrib/slurm/merge.sh OUT [MERGED]
#
# OUT holds the shard-I directories; the merged results.csv, summary.csv
# and plots go to MERGED (default OUT/merged). sweep-merge refuses shards of
# different sweeps, a run present twice and a missing run (it names them).
#SBATCH --job-name=shoal-merge
#SBATCH --time=00:30:00
set -euo pipefail
out=${1:?usage: merge.sh OUT [MERGED]}
merged=${2:-$out/merged}
exec "${SHOAL:-shoal}" sweep-merge "$out" --out "$merged"
