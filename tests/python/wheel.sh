#!/usr/bin/env bash
# The Python package as a user gets it: maturin builds the abi3 wheel,
# pip installs it into a fresh virtual environment, and pytest runs
# crates/shoal-py/tests against the installed package (not the source
# tree). Needs python3 with venv and PyPI; removes everything it made.
# Usage: tests/python/wheel.sh [path/to/shoal CLI]
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
cli=${1:-target/release/shoal}
python=${SHOAL_PYTHON:-python3}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
"$python" -m venv "$scratch/venv"
py="$scratch/venv/bin/python"
"$py" -m pip install --quiet maturin==1.16.0 -r crates/shoal-py/requirements-test.txt
"$scratch/venv/bin/maturin" build --release --strip --quiet \
    --manifest-path crates/shoal-py/Cargo.toml --out "$scratch/wheels"
wheel=$(ls "$scratch"/wheels/shoal-*-abi3-*.whl)
echo "wheel: $(basename "$wheel") ($(du -h "$wheel" | cut -f1))"
"$py" -m pip install --quiet "$wheel"
# The installed package, not crates/shoal-py/python.
(cd "$scratch" && "$py" -c 'import shoal, sys; assert "site-packages" in shoal.__file__, shoal.__file__; print("installed:", shoal.__file__)')
SHOAL_BIN="$root/$cli" "$py" -m pytest -q -p no:cacheprovider crates/shoal-py/tests
