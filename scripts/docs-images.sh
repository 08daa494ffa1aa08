#!/usr/bin/env bash
# Regenerates every picture under docs/img from the bundled scenarios and
# sweeps, so that each one is what the current code draws:
#
#   scripts/docs-images.sh [--bin PATH]
#
# Each line below names the scenario (or sweep), the plot it writes and the
# picture it becomes. Run it after a change to the plots or to a bundled
# scenario's results (tests/golden/output-digests.txt changing is the sign).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/shoal
if [ "${1:-}" = "--bin" ]; then bin="$2"; fi
[ -x "$bin" ] || { echo "no binary at $bin (cargo build --release)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# `run NAME` and `sweep NAME` write into $tmp/NAME once.
run() {
  [ -d "$tmp/$1" ] && return 0
  # Exit 1 is a run that diverged or broke a safety limit: still drawn.
  "$bin" run "$1" --out "$tmp/$1" --quiet || [ $? -eq 1 ]
}
# `run_as TAG NAME ARGS...`: the scenario with overrides, into $tmp/TAG.
run_as() {
  local tag=$1 name=$2
  shift 2
  [ -d "$tmp/$tag" ] && return 0
  "$bin" run "$name" --out "$tmp/$tag" --quiet "$@" || [ $? -eq 1 ]
}
sweep() {
  [ -d "$tmp/$1" ] && return 0
  "$bin" sweep "scenarios/$1.toml" --out "$tmp/$1" --quiet
}
# copy SOURCE-DIR PLOT PICTURE
copy() { cp "$tmp/$1/$2.png" "docs/img/$3.png"; echo "docs/img/$3.png  <- $1/$2.png"; }
for fig in fig4 fig5 fig6 fig7; do
  run "paper/$fig"
  copy "paper/$fig" trajectories "$fig-trajectories"
  copy "paper/$fig" error_y "$fig-error_y"
done
copy paper/fig5 bound fig5-bound
copy paper/fig6 connectivity fig6-connectivity
run infante/survey-gyre-dvl
copy infante/survey-gyre-dvl current current-gyre-estimates
for s in current-infante-unknown current-infante-dvl current-remus-unknown; do
  sweep "sweeps/$s"
  copy "sweeps/$s" settling_time_heatmap "$s"
done
run infante/acoustic-law-b
copy infante/acoustic-law-b separation separation-acoustic-law-b
run remus/survey
copy remus/survey attitude remus-survey-attitude
copy remus/survey actuators remus-survey-actuators
run swarm/circle-swap
copy swarm/circle-swap trajectories circle-swap-right-hand
run_as circle-swap-no-crowd swarm/circle-swap --set safety.crowd=none
copy circle-swap-no-crowd trajectories circle-swap-no-crowd-rule
