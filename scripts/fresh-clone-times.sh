#!/usr/bin/env bash
# Times README.md's two commands on a fresh clone of HEAD (its own target
# directory; crates.io downloads come from cargo's cache when present) and
# prints the figures README.md gives: the first command (the release build
# and Fig. 5), the second (every test, reusing that build), and the sum.
#
#   scripts/fresh-clone-times.sh
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
git clone -q . "$tmp/shoal"
cd "$tmp/shoal"
unset CARGO_TARGET_DIR
minutes() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", (b - a) / 60 }'; }
t0=$(date +%s.%N)
cargo run --release -- run paper/fig5 > /dev/null 2>&1
t1=$(date +%s.%N)
cargo test --workspace --release > /dev/null 2>&1
t2=$(date +%s.%N)
echo "first command: $(minutes "$t0" "$t1") min"
echo "second command: $(minutes "$t1" "$t2") min"
echo "clone to every test passed: $(minutes "$t0" "$t2") min"
