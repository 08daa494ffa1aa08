"""`shoal.sweep` and `shoal.tune` against the CLI's own files."""

import json

import numpy as np
import pytest

import shoal
from conftest import ROOT

# Wall-clock columns and fields: never equal between two runs.
WALL = {"loop_wall_time_s", "wall_time_s"}


def csv_columns(path):
    return shoal._columns(str(path))


def same(a, b):
    """Equal arrays, NaN (an empty CSV cell) equal to NaN."""
    if a.dtype.kind == "f" and b.dtype.kind == "f":
        return np.array_equal(a, b, equal_nan=True)
    return np.array_equal(a, b)


def test_sweep_results_are_the_cli_results(cli, tmp_path):
    out = tmp_path / "cli"
    p = cli("sweep", "sweeps/beta-h-fig5", "--out", str(out), "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr
    want = csv_columns(out / "results.csv")
    got = shoal.sweep("sweeps/beta-h-fig5", jobs=2)
    assert got["out"] is None
    assert set(got["results"]) == set(want)
    for name, column in want.items():
        if name in WALL:
            continue
        assert same(got["results"][name], column), name
    assert len(got["results"]["run"]) == 6 * 7
    assert got["sweep"] == json.loads((out / "sweep.json").read_text())
    # Kept where asked.
    kept = shoal.sweep("sweeps/beta-h-fig5", out=str(tmp_path / "kept"))
    assert (tmp_path / "kept" / "results.csv").exists() and kept["out"] == str(tmp_path / "kept")


def test_tune_is_the_cli_tune(cli, tmp_path):
    out = tmp_path / "cli"
    args = ["tune", "paper/fig5", "--budget", "12", "--bounds", "beta=1.6:4", "--out", str(out)]
    p = cli(*args, "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr
    got = shoal.tune("paper/fig5", budget=12, bounds={"beta": (1.6, 4)})
    history = got.pop("history")
    tuned = got.pop("tuned")
    assert got.pop("out") is None
    assert got == json.loads((out / "tune.json").read_text())
    want = csv_columns(out / "history.csv")
    for name, column in want.items():
        assert same(history[name], column), name
    assert tuned == (out / "tuned.toml").read_text()


def test_bad_requests_raise_value_error():
    with pytest.raises(ValueError, match="budget"):
        shoal.tune("paper/fig5", budget=1)
    with pytest.raises(ValueError, match="objective"):
        shoal.tune("paper/fig5", objective="fastest")
    with pytest.raises(shoal.ScenarioError):
        shoal.sweep(str(ROOT / "scenarios/paper/fig5.toml"))
