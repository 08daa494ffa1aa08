"""`shoal.run` and `shoal.check` against the CLI's own outputs, value for
value, and the arrays' memory."""

import json
import sys

import numpy as np
import pytest

import shoal

# Timing fields: this run's wall clock, never equal between two runs.
TIMING = {"agent_steps_per_s", "loop_wall_time_s", "run_wall_time_s", "wall_time_s"}


def untimed(summary):
    return {k: v for k, v in summary.items() if k not in TIMING}


@pytest.mark.parametrize(
    "name",
    ["paper/fig5", "remus/survey", "infante/survey-law-b", "infante/survey-tidal-dvl"],
)
def test_arrays_are_the_cli_timeseries(name, cli, tmp_path):
    out = tmp_path / "run"
    p = cli("run", name, "--out", str(out), "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr
    with open(out / "timeseries.csv") as f:
        header = f.readline().strip().split(",")
    csv = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)

    r = shoal.run(name)
    frames, agents, width = r.data.shape
    assert header == ["t", "agent"] + r.columns
    assert csv.shape == (frames * agents, width + 2)
    rows = csv.reshape(frames, agents, width + 2)
    # The CSV writes each number as the shortest text that reads back to
    # the same f64, so reading it back gives the run's values exactly.
    assert np.array_equal(rows[:, 0, 0], r.t)
    assert np.array_equal(rows[:, :, 1], np.broadcast_to(np.arange(agents), (frames, agents)))
    assert np.array_equal(rows[:, :, 2:], r.data), f"{name}: arrays differ from timeseries.csv"

    with open(out / "summary.json") as f:
        on_disk = json.load(f)
    assert untimed(r.summary) == untimed(on_disk)


def test_named_groups_are_views_of_the_columns():
    r = shoal.run("infante/survey-tidal-dvl")
    assert r.positions.shape == r.data.shape[:2] + (3,)
    assert np.array_equal(r.positions[:, :, 2], r["psi"])
    assert np.array_equal(r.forces[:, :, 1], r["fv"])
    assert r.currents is not None and r.current_estimates is not None
    assert r.fins is None  # INFANTE has thrusters, not fins
    for view in (r.positions, r.velocities, r.errors, r.commands, r.forces, r["ex"]):
        assert np.shares_memory(view, r.data)
    assert r.followers == r.summary["n_followers"] == 5
    with pytest.raises(KeyError, match="no column 'zz'"):
        r["zz"]


def test_remus_attitude_and_fins():
    r = shoal.run("remus/survey")
    assert r.positions.shape[2] == 3 and r.columns[:3] == ["x", "y", "z"]
    assert r.attitude.shape[2] == 3 and r.body_velocities.shape[2] == 6
    assert r.fins is not None and r.actuators is not None
    assert r.forces is None


def test_arrays_are_not_copies():
    r = shoal.run("paper/fig5")
    # The base chain ends in the Rust-owned buffer, not in a numpy array
    # that a copy would have made.
    base = r.data
    while isinstance(base, np.ndarray) and base.base is not None:
        base = base.base
    assert not isinstance(base, np.ndarray), type(base)
    assert np.shares_memory(r.positions, r.data)
    assert not r.data.flags.writeable
    assert r.data.flags.c_contiguous and r.data.dtype == np.float64


def test_check_is_the_cli_json(cli):
    for name in ["paper/fig5", "paper/fig5-h0.3-unstable"]:
        p = cli("check", name, "--json", "--no-pilot")
        report = shoal.check(name)
        code = report.pop("exit_code")
        assert code == p.returncode, name
        assert report == json.loads(p.stdout), name
    assert shoal.check("paper/fig5-h0.3-unstable")["exit_code"] == 1
    assert "h" in shoal.load("paper/fig5").check_text()


def test_overrides_and_sources_agree():
    base = shoal.run("paper/fig5", set={"law.beta": 3.0, "time.duration": 20.0})
    via_list = shoal.run("paper/fig5", set=["law.beta=3.0", "time.duration=20.0"])
    assert np.array_equal(base.data, via_list.data)
    with open("scenarios/paper/fig5.toml") as f:
        text = f.read()
    from_text = shoal.loads(text, name="scenarios/paper/fig5.toml", set={"law.beta": 3.0, "time.duration": 20.0})
    assert np.array_equal(from_text.run().data, base.data)
    if sys.version_info >= (3, 11):
        import tomllib

        tables = tomllib.loads(text)
        tables["law"]["beta"] = 3.0
        tables["time"]["duration"] = 20.0
        assert np.array_equal(shoal.run(tables).data, base.data)
    assert base.t[-1] == 20.0


def test_bundled_names_load():
    names = shoal.bundled()
    assert "paper/fig5" in names and "remus/survey" in names
    assert not any(n.startswith("sweeps") for n in names)
