#!/usr/bin/env bash
# End to end on a real single-node Slurm (tests/slurm/cluster.sh): the
# shipped job scripts (contrib/slurm/) run a sweep as a job array and merge
# it after `--dependency=afterany`; the merged results.csv must equal an
# unsharded run of the same sweep (timing columns aside). Then one array
# task is cancelled mid-way (scancel): the merge after the array starts
# anyway, fails naming the incomplete shard and writes nothing; the task is
# resubmitted alone and merged after it: no finished run may be lost or
# redone, none may appear twice.
#
#   tests/slurm/run.sh [PATH-TO-SHOAL]     (default target/release/shoal)
#
# Fails, saying why, if Slurm cannot be installed or started. Leaves no
# daemon running and nothing outside its temporary directory (besides the
# installed packages).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
shoal=$(realpath "${1:-target/release/shoal}")
[ -x "$shoal" ] || { echo "slurm test: no shoal binary at $shoal (cargo build --release)" >&2; exit 1; }
tmp=$(mktemp -d /tmp/shoal-slurm.XXXXXX)
# shellcheck source=tests/slurm/cluster.sh
source tests/slurm/cluster.sh
cleanup() {
  cluster_stop
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'echo "slurm test: FAILED at line $LINENO" >&2' ERR
fail() {
  echo "slurm test: FAILED: $*" >&2
  for f in "$tmp"/log/*.out "$tmp"/cluster/log/*.log; do
    [ -f "$f" ] && { echo "--- $f" >&2; tail -20 "$f" >&2; }
  done
  exit 1
}
cluster_start "$tmp/cluster" || fail "could not start a single-node Slurm"
mkdir -p "$tmp/log"

# 16 runs of about a second each (a long fig5), 4 shards of 4.
sweep="$tmp/sweep.toml"
cat >"$sweep" <<TOML
name = "slurm-test"
base = "$root/scenarios/paper/fig5.toml"
set = ["time.duration=60000"]
seeds = 4
metrics = ["rms_error", "final_error"]

[[axis]]
key = "law.beta"
values = [1.0, 1.5, 2.0, 2.5]
TOML
shards=4
"$shoal" sweep "$sweep" --out "$tmp/reference" --quiet --no-plots --jobs 2 ||
  fail "the unsharded sweep failed"

# results.csv without its timing columns (loop_wall_time_s, wall_time_s).
results() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^(loop_)?wall_time_s$/) w[i] = 1 }
           { out = ""; for (i = 1; i <= NF; i++) if (!(i in w)) out = out (out == "" ? "" : ",") $i; print out }' "$1"
}
submit() { # args: out-dir, array spec; prints the job id
  sbatch --parsable --array="$2" --cpus-per-task=1 -o "$tmp/log/%A_%a.out" \
    --export=ALL,SHOAL="$shoal" contrib/slurm/sweep-array.sh "$sweep" "$1" "$shards"
}
wait_gone() { # job id: wait until no task of it is queued or running
  for _ in $(seq 1 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.2
  done
  fail "job $1 still queued after 120 s"
}
count() { # json files in a directory (0 if it does not exist yet)
  local c=0 f
  for f in "$1"/*.json; do [ -e "$f" ] && c=$((c + 1)); done
  echo "$c"
}
state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1; }
# merge_after JOB OUT NAME: contrib/slurm/merge.sh after `afterany:JOB`;
# the merged results.csv must equal the unsharded run's.
merge_after() {
  local m
  m=$(sbatch --parsable --dependency=afterany:"$1" -o "$tmp/log/merge-$3.out" \
    --export=ALL,SHOAL="$shoal" contrib/slurm/merge.sh "$2")
  wait_gone "$1"
  wait_gone "$m"
  [ "$(state "$m")" = COMPLETED ] || fail "merge $3 ended $(state "$m")"
  [ -f "$2/merged/results.csv" ] || fail "merge $3 wrote no results.csv"
  diff <(results "$tmp/reference/results.csv") <(results "$2/merged/results.csv") >&2 ||
    fail "merge $3: results differ from the unsharded run"
}

echo "slurm test: array + merge after afterany" >&2
jid=$(submit "$tmp/a" "0-$((shards - 1))")
merge_after "$jid" "$tmp/a" a

echo "slurm test: a task cancelled mid-way, then resubmitted" >&2
jid=$(submit "$tmp/b" "0-$((shards - 1))")
victim=$((shards - 1))
runs="$tmp/b/shard-$victim/runs"
for _ in $(seq 1 600); do
  n=$(count "$runs")
  [ "$n" -ge 1 ] && break
  sleep 0.1
done
[ "$n" -ge 1 ] || fail "task $victim wrote no run in 60 s"
scancel "${jid}_$victim"
wait_gone "$jid"
[ "$(state "${jid}_$victim")" = CANCELLED ] || fail "task $victim ended $(state "${jid}_$victim"), not CANCELLED"
before=$(ls "$runs"/*.json)
kept=$(count "$runs")
[ "$kept" -lt 4 ] || fail "task $victim finished all its runs before it was cancelled (make them longer)"
# Finished runs must survive untouched: remember their contents.
for f in $before; do cp "$f" "$tmp/log/kept-$(basename "$f")"; done
# A merge after the array (afterany: it starts though a task was
# cancelled) finds the shard incomplete, says which, and writes nothing.
m=$(sbatch --parsable --dependency=afterany:"$jid" -o "$tmp/log/merge-early.out" \
  --export=ALL,SHOAL="$shoal" contrib/slurm/merge.sh "$tmp/b")
wait_gone "$m"
[ "$(state "$m")" = FAILED ] || fail "the merge of an incomplete sweep ended $(state "$m"), not FAILED"
grep -qF "shard $victim/$shards ($tmp/b/shard-$victim) has $kept of its 4 runs" "$tmp/log/merge-early.out" ||
  fail "the failed merge does not name the incomplete shard: $(cat "$tmp/log/merge-early.out")"
grep -qF -- "--array=$victim" "$tmp/log/merge-early.out" ||
  fail "the failed merge does not say what to resubmit: $(cat "$tmp/log/merge-early.out")"
[ ! -e "$tmp/b/merged/results.csv" ] || fail "the failed merge wrote results.csv"
echo "slurm test: cancelled with $kept of 4 runs done; resubmitting task $victim" >&2
jid2=$(submit "$tmp/b" "$victim")
merge_after "$jid2" "$tmp/b" b
for f in $before; do
  cmp -s "$f" "$tmp/log/kept-$(basename "$f")" || fail "finished run $f was redone or changed"
done
total=$(find "$tmp"/b/shard-*/runs -name '*.json' | wc -l)
[ "$total" -eq 16 ] || fail "$total run files across the shards, expected 16"
dups=$(find "$tmp"/b/shard-*/runs -name '*.json' -printf '%f\n' | sort | uniq -d)
[ -z "$dups" ] || fail "runs present twice: $dups"
echo "slurm test: passed" >&2
