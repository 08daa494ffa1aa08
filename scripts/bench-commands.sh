#!/usr/bin/env bash
# The whole command against the loop, for every bench scenario: wall time and
# peak memory of `shoal check` and of `shoal run --no-plots`, and the loop
# time the run reports. Prints a Markdown table (docs/performance.md).
#
#   scripts/bench-commands.sh [--bin PATH] [SCENARIO ...]
#
# Needs GNU time (/usr/bin/time, Debian package `time`) for the peak memory.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/shoal
if [ "${1:-}" = "--bin" ]; then bin="$2"; shift 2; fi
[ -x "$bin" ] || { echo "no binary at $bin (cargo build --release)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "needs GNU time at /usr/bin/time" >&2; exit 2; }
list=("$@")
if [ ${#list[@]} -eq 0 ]; then
  mapfile -t list < <(ls scenarios/bench/*.toml | sed 's|scenarios/||; s|\.toml$||' | sort -t- -k4,4n -k1,3)
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| scenario | check | check peak | loop | whole run | run / loop | run peak |"
echo "|---|---|---|---|---|---|---|"
for sc in "${list[@]}"; do
  /usr/bin/time -f "%e %M" -o "$tmp/c" "$bin" check "$sc" > /dev/null || true
  /usr/bin/time -f "%e %M" -o "$tmp/r" "$bin" run "$sc" --no-plots --quiet --out "$tmp/out" > /dev/null || true
  # GNU time's last line (a first one says so when the exit code is not 0).
  read -r c_wall c_kb < <(tail -n1 "$tmp/c")
  read -r r_wall r_kb < <(tail -n1 "$tmp/r")
  loop=$(sed -n 's/^  "loop_wall_time_s": \([0-9.e+-]*\),\{0,1\}$/\1/p' "$tmp/out/summary.json")
  awk -v s="$sc" -v cw="$c_wall" -v ck="$c_kb" -v l="$loop" -v rw="$r_wall" -v rk="$r_kb" 'BEGIN {
    printf "| %s | %.2f s | %.0f MB | %.2f s | %.2f s | %.2f | %.0f MB |\n", s, cw, ck / 1024, l, rw, rw / l, rk / 1024
  }'
  rm -rf "$tmp/out"
done
