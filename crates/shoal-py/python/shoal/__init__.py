"""shoal from Python: the CLI's scenarios, errors, ``check`` and ``run``,
with the time series as numpy arrays over the Rust buffers (docs/python.md).

>>> import shoal
>>> r = shoal.run("paper/fig5")
>>> r.positions.shape            # (time, agent, component); agent 0 the leader
(1001, 6, 2)
>>> r.summary["outcome"]["status"]
'completed'

Scenarios come from a path or a bundled name (``load``), TOML text
(``loads``) or a dict of the file's tables (``load``), each with
``--set``-style overrides (``set={"law.beta": 3}``). A mistake in any of
them raises :class:`ScenarioError` with the file, line, column and field the
CLI names.
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Dict, Iterable, List, Mapping, NamedTuple, Optional, Union

import numpy as _np

__all__ = [
    "ScenarioError",
    "Scenario",
    "Result",
    "load",
    "loads",
    "check",
    "run",
    "bundled",
    "bundled_dir",
    "sweep",
    "tune",
    "Fleet",
    "Heard",
]


class ScenarioError(ValueError):
    """A mistake in a scenario: what ``shoal`` on the command line reports
    with exit code 2.

    Attributes: ``file`` (the path, or the name given for text and dicts),
    ``line`` and ``column`` (1-based, ``None`` when the mistake is about the
    file as a whole), ``field`` (dotted, e.g. ``"time.dt"``, or ``None``) and
    ``message``. ``str(err)`` is the CLI's line after ``error:``.
    """

    def __init__(
        self,
        message: str,
        file: str,
        line: Optional[int] = None,
        column: Optional[int] = None,
        field: Optional[str] = None,
    ) -> None:
        self.message = message
        self.file = file
        self.line = line
        self.column = column
        self.field = field
        where = file if line is None else f"{file}:{line}:{column}"
        what = message if field is None else f"field `{field}`: {message}"
        super().__init__(f"{where}: {what}")


from . import _shoal  # noqa: E402  (ScenarioError must exist first: Rust raises it)

Overrides = Union[Mapping[str, Any], Iterable[str], None]


def _overrides(set: Overrides) -> List[str]:
    """``{"law.beta": 3}`` or ``["law.beta=3"]`` as the CLI's ``--set`` strings."""
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


def _toml_value(v: Any) -> str:
    """A Python value as a TOML value (what ``--set key=value`` reads)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return _json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, _np.generic):
        return _toml_value(v.item())
    raise TypeError(f"override value {v!r} is not a TOML number, string, boolean or array")


class Scenario:
    """A validated scenario (read by the same code as ``shoal run``)."""

    __slots__ = ("_raw",)

    def __init__(self, raw: "_shoal.RawScenario") -> None:
        self._raw = raw

    @property
    def path(self) -> str:
        """The file it was read from (or the name given for text)."""
        return self._raw.path

    def check(self, pilot: bool = False) -> Dict[str, Any]:
        """``shoal check --json`` as a dict, plus ``"exit_code"`` (what the
        CLI would exit with: 0 every condition holds, 1 not). With ``pilot``
        the wall-time estimate of a short pilot run is included, as the CLI
        does unless ``--no-pilot``."""
        text, code = self._raw.check(pilot)
        report = _json.loads(text)
        report["exit_code"] = code
        return report

    def check_text(self) -> str:
        """``shoal check``'s text report."""
        return self._raw.check_text()

    def run(self) -> "Result":
        """Runs the scenario in memory (no files). The interpreter lock is
        released while it runs; Ctrl-C stops it and raises
        ``KeyboardInterrupt``."""
        t, values, columns, summary = self._raw.run()
        return Result(t, values, list(columns), _json.loads(summary))

    def __repr__(self) -> str:
        return f"shoal.Scenario({self.path!r})"


# Column groups of the time series, by the vehicle's coordinates: the
# names as `timeseries.csv`'s header has them.
_GROUPS = {
    "positions": (("x", "y", "z"), ("x", "y", "psi"), ("x", "y")),
    "velocities": (("vx", "vy", "vz"), ("vx", "vy", "r"), ("vx", "vy")),
    "errors": (("ex", "ey", "ez"), ("ex", "ey", "epsi"), ("ex", "ey")),
    "velocity_errors": (("evx", "evy", "evz"), ("evx", "evy", "er"), ("evx", "evy")),
    "commands": (("ux", "uy", "uz"), ("ux", "uy", "upsi"), ("ux", "uy")),
    "forces": (("fu", "fv", "fr"),),
    "fins": (("delta_r", "delta_s", "rpm"),),
    "attitude": (("phi", "theta", "psi"),),
    "body_velocities": (("u", "v", "w", "p", "q", "r"),),
    "actuators": (("delta_r_actual", "delta_s_actual", "rpm_actual"),),
    "currents": (("cx", "cy"),),
    "current_estimates": (("cx_est", "cy_est"),),
}


class Result:
    """A run's time series and summary.

    ``data`` has shape ``(time, agent, column)`` (agent 0 the leader, then
    the followers in order; ``columns`` the CSV's after ``t`` and
    ``agent``) and lives in the Rust buffer the run filled: no copy was
    made. ``r["ex"]`` is one column, shape ``(time, agent)``; the named
    groups (``positions``, ``velocities``, ``errors``, ``velocity_errors``,
    ``commands`` and, where the vehicle has them, ``forces``, ``fins``,
    ``attitude``, ``body_velocities``, ``actuators``, ``currents``,
    ``current_estimates``) are slices ``(time, agent, component)`` of the
    same memory. ``summary`` is ``summary.json`` as a dict.
    """

    def __init__(self, t: _np.ndarray, data: _np.ndarray, columns: List[str], summary: Dict[str, Any]) -> None:
        self.t = t
        self.data = data
        self.columns = columns
        self.summary = summary
        for a in (t, data):
            a.flags.writeable = False

    def __getitem__(self, name: str) -> _np.ndarray:
        try:
            c = self.columns.index(name)
        except ValueError:
            raise KeyError(f"no column {name!r}; columns: {', '.join(self.columns)}") from None
        return self.data[:, :, c]

    def _group(self, name: str) -> Optional[_np.ndarray]:
        for names in _GROUPS[name]:
            if names[0] in self.columns:
                first = self.columns.index(names[0])
                k = len(names)
                if tuple(self.columns[first : first + k]) == names:
                    return self.data[:, :, first : first + k]
        return None

    def __getattr__(self, name: str) -> Optional[_np.ndarray]:
        if name in _GROUPS:
            return self._group(name)
        raise AttributeError(name)

    @property
    def followers(self) -> int:
        """Followers in the run (agents less the leader)."""
        return self.data.shape[1] - 1

    def __repr__(self) -> str:
        f, a, c = self.data.shape
        status = self.summary.get("outcome", {}).get("status")
        return f"shoal.Result({f} frames, {a} agents, {c} columns, outcome {status!r})"


# The wheel's copy of the bundled scenarios (a link to the source tree's
# `scenarios/` in the repository; maturin packs the files it points to).
_PACKAGED = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "scenarios")


def _resolve(name: str) -> str:
    """A bundled name as the CLI reads it (``./scenarios``, then the source
    tree the package was built from), else the wheel's copy."""
    if _os.path.exists(name) or _os.path.isdir("scenarios"):
        return name
    rel = name if name.endswith(".toml") else name + ".toml"
    packaged = _os.path.join(_PACKAGED, rel)
    if not _os.path.isfile(_os.path.join(_shoal.bundled_dir(), rel)) and _os.path.isfile(packaged):
        return packaged
    return name


def load(source: Union[str, "_os.PathLike[str]", Mapping[str, Any]], set: Overrides = None) -> Scenario:
    """Reads a scenario: a path, a bundled name (``"paper/fig5"``) or a dict
    of the file's tables (``{"time": {"duration": 60.0}, ...}``), with
    overrides applied first."""
    if isinstance(source, Mapping):
        return Scenario(_shoal.RawScenario.from_json(_json.dumps(source), "<dict>", _overrides(set)))
    return Scenario(_shoal.RawScenario.load(_resolve(_os.fspath(source)), _overrides(set)))


def loads(text: str, name: str = "<string>", set: Overrides = None) -> Scenario:
    """Reads a scenario from TOML text; ``name`` stands for its file in
    errors."""
    return Scenario(_shoal.RawScenario.parse(text, name, _overrides(set)))


def _scenario(source: Union[Scenario, str, "_os.PathLike[str]", Mapping[str, Any]], set: Overrides) -> Scenario:
    if isinstance(source, Scenario):
        if set:
            raise TypeError("overrides go to shoal.load; this scenario is already read")
        return source
    return load(source, set)


def check(source: Union[Scenario, str, Mapping[str, Any]], set: Overrides = None, pilot: bool = False) -> Dict[str, Any]:
    """``shoal check --json`` as a dict (see :meth:`Scenario.check`)."""
    return _scenario(source, set).check(pilot)


def run(source: Union[Scenario, str, Mapping[str, Any]], set: Overrides = None) -> Result:
    """Runs a scenario in memory (see :meth:`Scenario.run`)."""
    return _scenario(source, set).run()


def _columns(path: str) -> Dict[str, _np.ndarray]:
    """A CSV file's columns: float arrays where every cell is a number (an
    empty cell is NaN), string arrays otherwise."""
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    out: Dict[str, _np.ndarray] = {}
    for k, name in enumerate(header):
        cells = [r[k] if k < len(r) else "" for r in body]
        try:
            out[name] = _np.array([float(c) if c != "" else _np.nan for c in cells], dtype=_np.float64)
        except ValueError:
            out[name] = _np.array(cells, dtype=str)
    return out


def _in_dir(out: Optional[str], work):
    """Calls ``work(dir)`` in ``out``, or in a scratch directory removed
    afterwards when ``out`` is None."""
    import tempfile

    if out is not None:
        _os.makedirs(out, exist_ok=True)
        return work(_os.fspath(out))
    with tempfile.TemporaryDirectory(prefix="shoal-") as d:
        return work(d)


def sweep(source: Union[str, "_os.PathLike[str]"], out: Optional[str] = None, jobs: Optional[int] = None) -> Dict[str, Any]:
    """Runs a sweep file (a path or a bundled name such as
    ``"sweeps/beta-h-fig5"``) as ``shoal sweep`` does, ``jobs`` runs in
    parallel inside Rust. Returns ``{"results": {column: array}, "summary":
    {column: array}, "sweep": sweep.json as a dict, "diverged": int,
    "out": out}``; without ``out`` the files go to a scratch directory that
    is removed (``out`` is then None)."""

    def work(d: str) -> Dict[str, Any]:
        diverged = _shoal.sweep(_resolve(_os.fspath(source)), d, jobs)
        with open(_os.path.join(d, "sweep.json")) as f:
            manifest = _json.load(f)
        return {
            "results": _columns(_os.path.join(d, "results.csv")),
            "summary": _columns(_os.path.join(d, "summary.csv")),
            "sweep": manifest,
            "diverged": diverged,
            "out": out,
        }

    return _in_dir(out, work)


def tune(
    source: Union[str, "_os.PathLike[str]"],
    budget: int = 300,
    objective: str = "rms_error",
    seeds: int = 1,
    seed: int = 0,
    gains: Optional[Iterable[str]] = None,
    bounds: Union[Mapping[str, Any], Iterable[str], None] = None,
    jobs: Optional[int] = None,
    out: Optional[str] = None,
) -> Dict[str, Any]:
    """Tunes a scenario's gains as ``shoal tune`` does (CMA-ES subject to
    every ``check`` condition; candidates evaluated in parallel inside
    Rust). ``bounds`` as ``{"b": (0.1, 10)}`` or ``["b=0.1:10"]``. Returns
    ``tune.json`` as a dict plus ``"history"`` (``history.csv``'s columns as
    arrays), ``"tuned"`` (``tuned.toml``'s text, None when no candidate
    met the conditions) and ``"out"``."""
    if isinstance(bounds, Mapping):
        bound_list = [f"{k}={lo}:{hi}" for k, (lo, hi) in bounds.items()]
    else:
        bound_list = [str(b) for b in (bounds or [])]
    gain_list = None if gains is None else [str(g) for g in gains]

    def work(d: str) -> Dict[str, Any]:
        wrote = _shoal.tune(_resolve(_os.fspath(source)), d, objective, budget, seeds, seed, gain_list, bound_list, jobs)
        with open(_os.path.join(d, "tune.json")) as f:
            result = _json.load(f)
        result["history"] = _columns(_os.path.join(d, "history.csv"))
        tuned = _os.path.join(d, "tuned.toml")
        if wrote and _os.path.exists(tuned):
            with open(tuned) as f:
                result["tuned"] = f.read()
        else:
            result["tuned"] = None
        result["out"] = out
        return result

    return _in_dir(out, work)


class Heard(NamedTuple):
    """What every follower held of its neighbours at the last control
    sample (:attr:`Fleet.heard`): one entry per held copy, receivers in
    order. ``receiver`` and ``sender`` are numbered from 1 (``sender`` 0 is
    the leader); ``age`` is the copy's age at that sample (s); the rest is
    the sender's state relative to the receiver's own broadcast of that
    sample: ``position`` ``ξ_j − ξ_i`` (formation-shifted, so 0 where the
    pair holds its formation; a heading difference wrapped to (−π, π]),
    ``velocity`` ``ξ̇_j − ξ̇_i``, and ``offset`` the planar ``(x_j − x_i,
    y_j − y_i)`` in metres."""

    receiver: _np.ndarray
    sender: _np.ndarray
    age: _np.ndarray
    position: _np.ndarray
    velocity: _np.ndarray
    offset: _np.ndarray


class Fleet:
    """A scenario's fleet stepped from Python: the engine of ``shoal run``,
    advanced ``k`` control periods per :meth:`step`, looked at between
    steps, with chosen followers flown by commands set from Python while
    the others keep their law.

    ``state`` is a read-only array of shape ``(1 + followers, 5, width)``:
    agent 0 the leader, then the followers; along the second axis
    ``position``, ``velocity``, ``error``, ``velocity_error``, ``command``
    (the leader's last three are zero); ``width`` is 2, or 3 with a heading
    or depth. Followers are numbered from 1 as in the CLI's outputs.

    A follower given a command by :meth:`command` takes it at every sample
    from the next on, instead of its law's (law output and formation
    feed-forward both replaced): an acceleration for second-order laws, a
    velocity for first-order ones; the scenario's safety filter, if any,
    still filters it. :meth:`release` gives it back to its law.

    Stepping to the end without commands gives the run's own states, bit
    for bit (``tests/test_fleet.py``).
    """

    def __init__(self, source: Union[Scenario, str, Mapping[str, Any]], set: Overrides = None, seed: Optional[int] = None) -> None:
        if isinstance(source, Scenario):
            if set or seed is not None:
                raise TypeError("overrides and seeds go with a scenario's name, path or dict")
            self._source: Any = None
            self._scenario = source
        else:
            self._source = source
            self._set = _overrides(set)
            self._scenario = self._read(seed)
        self._raw = _shoal.RawFleet(self._scenario._raw)

    def _read(self, seed: Optional[int]) -> Scenario:
        extra = [] if seed is None else [f"seed={int(seed)}"]
        return load(self._source, self._set + extra)

    def reset(self, seed: Optional[int] = None) -> None:
        """Back to ``t = 0``; with ``seed``, the scenario's ``seed`` (every
        random draw: layouts, graphs, losses, noise) set to it."""
        if seed is not None:
            if self._source is None:
                raise TypeError("a Fleet made from a Scenario cannot change its seed; make it from a name, path or dict")
            self._scenario = self._read(seed)
        self._raw = _shoal.RawFleet(self._scenario._raw)

    def step(self, k: int = 1) -> bool:
        """Advances ``k`` control periods; ``False`` once the run has ended
        (its duration reached, or diverged)."""
        if k < 0:
            raise ValueError(f"k must be >= 0, got {k}")
        return self._raw.step(int(k))

    @property
    def state(self) -> _np.ndarray:
        s = self._raw.state()
        s.flags.writeable = False
        return s

    @property
    def heard(self) -> Heard:
        """What each follower's law used of its neighbours at the last
        control sample, through the scenario's channel: stale copies where
        packets were delayed, none from a neighbour never heard; with a
        perfect channel every neighbour's broadcast, age 0 (see
        :class:`Heard`). Empty before the first step."""
        h = self._raw.heard()
        h.flags.writeable = False
        w = self._raw.width
        return Heard(
            h[:, 0].astype(_np.int64),
            h[:, 1].astype(_np.int64),
            h[:, 2],
            h[:, 3 : 3 + w],
            h[:, 3 + w : 3 + 2 * w],
            h[:, 3 + 2 * w : 5 + 2 * w],
        )

    @property
    def positions(self) -> _np.ndarray:
        return self.state[:, 0, :]

    @property
    def velocities(self) -> _np.ndarray:
        return self.state[:, 1, :]

    @property
    def errors(self) -> _np.ndarray:
        return self.state[:, 2, :]

    def command(self, followers: Union[int, Iterable[int]], commands: Any) -> None:
        """Flies ``followers`` (numbered from 1) by ``commands``, one row of
        ``width`` per follower (a single row for a single follower)."""
        ids = self._ids(followers)
        rows = _np.asarray(commands, dtype=_np.float64).reshape(len(ids), -1)
        if not _np.all(_np.isfinite(rows)):
            raise ValueError("commands must be finite")
        self._raw.command([int(i) - 1 for i in ids], rows.tolist())

    def release(self, followers: Union[int, Iterable[int], None] = None) -> None:
        """Gives ``followers`` (numbered from 1; all when None) back to their law."""
        ids = range(1, self.followers + 1) if followers is None else self._ids(followers)
        self._raw.release([int(i) - 1 for i in ids])

    def _ids(self, followers: Union[int, Iterable[int]]) -> List[int]:
        """Follower numbers (from 1), checked."""
        ids = [followers] if isinstance(followers, (int, _np.integer)) else list(followers)
        for i in ids:
            if not 1 <= int(i) <= self.followers:
                raise ValueError(f"follower {i}: followers are numbered 1 to {self.followers}")
        return [int(i) for i in ids]

    @property
    def t(self) -> float:
        """Simulated time (s)."""
        return self._raw.t

    @property
    def samples(self) -> int:
        """Control samples taken."""
        return self._raw.samples

    @property
    def followers(self) -> int:
        return self._raw.followers

    @property
    def width(self) -> int:
        return self._raw.width

    @property
    def diverged(self) -> bool:
        return self._raw.diverged

    @property
    def scenario(self) -> Scenario:
        return self._scenario

    def __repr__(self) -> str:
        return f"shoal.Fleet({self._scenario.path!r}, t={self.t}, {self.followers} followers)"


def bundled_dir() -> str:
    """Where bundled scenario names are looked up: ``./scenarios`` when the
    current directory has one, else the source tree the package was built
    from, else the wheel's own copy."""
    built = _shoal.bundled_dir()
    if _os.path.isdir(built) or not _os.path.isdir(_PACKAGED):
        return built
    return _PACKAGED


def bundled() -> List[str]:
    """The bundled scenario names (``paper/fig5``, ...), sweeps left out."""
    root = bundled_dir()
    names = []
    for dirpath, _, files in _os.walk(root):
        for f in files:
            if f.endswith(".toml"):
                rel = _os.path.relpath(_os.path.join(dirpath, f), root)[: -len(".toml")]
                if not rel.startswith("sweeps"):
                    names.append(rel.replace(_os.sep, "/"))
    return sorted(names)


__version__ = _shoal.__version__
