#!/usr/bin/env bash
# Digests of every bundled scenario's outputs, timing fields aside.
#
#   scripts/output-digests.sh [--bin PATH] [--skip-large] > digests.txt
#   scripts/output-digests.sh [--bin PATH] [--skip-large] --check digests.txt
#
# Runs each scenario under scenarios/ (not the sweeps) with --no-plots into a
# temporary directory and prints one line per output file:
#   <sha256>  <scenario>/<file>
# `summary.json` is hashed with its timing fields (`loop_wall_time_s`,
# `wall_time_s`, `run_wall_time_s`, `agent_steps_per_s`) removed; `timeseries.csv` as written. With --check the
# digests are compared against FILE and every difference is listed; the exit
# code is 1 if any differs. This is how a refactor shows that it changed no
# result (docs/architecture.md, "Refactoring without changing results").
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/shoal
check=""
skip_large=0
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --check) check="$2"; shift 2 ;;
    --skip-large) skip_large=1; shift ;;
    *) echo "unknown argument: $1" >&2; exit 2 ;;
  esac
done
[ -x "$bin" ] || { echo "no binary at $bin (cargo build --release)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out="$tmp/digests.txt"
: > "$out"
for f in $(find scenarios -name '*.toml' -not -path 'scenarios/sweeps/*' | sort); do
  name=${f#scenarios/}
  name=${name%.toml}
  if [ "$skip_large" = 1 ] && [[ "$name" == *-100000 || "$name" == *-10000 ]]; then
    continue
  fi
  dir="$tmp/run/$name"
  # Exit 1 (a diverged run) is an outcome, not a failure of this script.
  "$bin" run "$f" --out "$dir" --no-plots --quiet >/dev/null 2>"$tmp/err" || {
    rc=$?
    if [ "$rc" -ne 1 ]; then cat "$tmp/err" >&2; exit "$rc"; fi
  }
  grep -v -E '"(loop_wall_time_s|wall_time_s|run_wall_time_s|agent_steps_per_s)":' "$dir/summary.json" | sha256sum | sed "s|-\$|$name/summary.json|" >> "$out"
  sha256sum < "$dir/timeseries.csv" | sed "s|-\$|$name/timeseries.csv|" >> "$out"
done
if [ -n "$check" ]; then
  # Only the scenarios run here (--skip-large leaves some out).
  awk '{print $2}' "$out" > "$tmp/names"
  if diff <(grep -F -w -f "$tmp/names" "$check" | sort -k2) <(sort -k2 "$out"); then
    echo "all $(wc -l < "$out") outputs identical"
  else
    echo "outputs differ (< expected, > now)" >&2
    exit 1
  fi
else
  cat "$out"
fi
