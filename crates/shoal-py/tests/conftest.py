"""Shared fixtures: the `shoal` CLI to compare against, run from the
repository root so bundled names and the paths in messages are the same
for both."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session", autouse=True)
def at_repository_root():
    old = os.getcwd()
    os.chdir(ROOT)
    yield ROOT
    os.chdir(old)


@pytest.fixture(scope="session")
def cli():
    """Runs the `shoal` binary (`SHOAL_BIN`, set by tests/python.rs, or the
    release build) and returns the completed process."""
    exe = os.environ.get("SHOAL_BIN", str(ROOT / "target" / "release" / "shoal"))
    if not os.path.exists(exe):
        pytest.fail(f"the shoal CLI is not built at {exe} (set SHOAL_BIN or `cargo build --release`)")

    def call(*args):
        return subprocess.run([exe, *args], cwd=ROOT, capture_output=True, text=True, timeout=600)

    return call
