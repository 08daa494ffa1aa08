"""Scenario mistakes raise `shoal.ScenarioError` with what the CLI names."""

import os
import re

import pytest

import shoal

# `error: FILE:LINE:COL: field `F`: MESSAGE` (line, column and field where known).
CLI_ERROR = re.compile(r"^error: (?P<file>[^:]+)(?::(?P<line>\d+):(?P<col>\d+))?: (?:field `(?P<field>[^`]+)`: )?(?P<msg>.*)$")


def cli_error(p):
    assert p.returncode == 2, p.stderr
    m = CLI_ERROR.match(p.stderr.strip().splitlines()[0])
    assert m, p.stderr
    line = m["line"] and int(m["line"])
    col = m["col"] and int(m["col"])
    return m["file"], line, col, m["field"], m["msg"]


def raised(call):
    with pytest.raises(shoal.ScenarioError) as info:
        call()
    e = info.value
    return e.file, e.line, e.column, e.field, e.message


BAD = """\
description = "a mistake on line 6"
[time]
duration = 10.0
h = 0.1
dt = 0.01
record_interval = -1.0
"""


def test_a_bad_file_names_what_the_cli_names(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD)
    want = cli_error(cli("check", str(bad)))
    got = raised(lambda: shoal.load(str(bad)))
    assert got == want
    assert got[1] is not None and got[3] is not None, got
    # The same text given as a string names the file it is said to be.
    assert raised(lambda: shoal.loads(BAD, name=str(bad))) == want


def test_a_wrong_override_key_names_what_the_cli_names(cli):
    want = cli_error(cli("check", "paper/fig5", "--set", "law.bogus=3"))
    got = raised(lambda: shoal.load("paper/fig5", set={"law.bogus": 3}))
    assert got == want
    assert got[3] == "law.bogus"


def test_malformed_toml_and_unknown_names(cli, tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[time\nduration = 1\n")
    assert raised(lambda: shoal.load(str(bad))) == cli_error(cli("check", str(bad)))
    e = raised(lambda: shoal.load("paper/no-such-figure"))
    assert e[0].endswith("no-such-figure") and "not a bundled scenario" in e[4]


def test_str_is_the_cli_line(cli):
    p = cli("check", "paper/fig5", "--set", "time.dt=0.07")
    with pytest.raises(shoal.ScenarioError) as info:
        shoal.load("paper/fig5", set={"time.dt": 0.07})
    assert "error: " + str(info.value) == p.stderr.strip().splitlines()[0]
    assert isinstance(info.value, ValueError)


def test_bad_override_values_are_refused_in_python():
    with pytest.raises(TypeError, match="not a TOML"):
        shoal.load("paper/fig5", set={"law.beta": object()})


def test_an_installed_wheel_reads_bundled_names_from_its_own_copy(tmp_path, monkeypatch):
    if not os.path.isdir(shoal._PACKAGED):
        pytest.skip("the source layer has no scenarios copy (only the wheel does)")
    # Neither ./scenarios nor the source tree the wheel was built from.
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(shoal._shoal, "bundled_dir", lambda: str(tmp_path / "gone"))
    sc = shoal.load("paper/fig5")
    assert sc.path.startswith(shoal._PACKAGED), sc.path
    assert shoal.bundled_dir() == shoal._PACKAGED
    assert "remus/survey" in shoal.bundled()
    assert sc.check()["exit_code"] == 0
