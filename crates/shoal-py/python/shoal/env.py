"""A PettingZoo ``ParallelEnv`` on :class:`shoal.Fleet`: learn to fly a
formation (docs/python.md, "A multi-agent environment"). Needs
``pettingzoo`` (and through it ``gymnasium``).

>>> from shoal.env import FormationEnv
>>> env = FormationEnv("paper/fig5")
>>> obs, infos = env.reset(seed=1)
>>> obs["follower_1"].shape      # own errors, then 4 heard neighbours
(36,)

* **Agents**: the chosen followers (all by default), named
  ``follower_<i>`` with ``i`` numbered from 1 as in the CLI's outputs; the
  others keep the scenario's law.
* **Actions**: one command per agent per control period ``h``, in the
  law's kind (an acceleration for second-order laws, m/s²; a velocity for
  first-order ones, m/s), clipped to ``±action_limit`` per coordinate; the
  scenario's safety filter, if any, still filters it. An agent without an
  action in a step keeps its previous command.
* **Observations** (float64): the agent's own tracking error and velocity
  error now (``2·w``: ``w`` = 2, or 3 with a heading or depth), then up to
  ``neighbours`` of the neighbours it *heard* at the last control sample
  (:attr:`shoal.Fleet.heard`: through the scenario's channel, so lost
  packets leave a neighbour out and delayed ones are stale), nearest
  first by heard planar distance, the leader among them where the graph
  links it; each as ``2·w + 4`` values: 1 (present), the copy's age (s),
  the neighbour's formation-shifted position and velocity relative to the
  agent's own broadcast (0 where the pair holds its formation), and the
  planar offset to it (m); all zeros for a slot left empty. With the
  ideal channel the copies are of the last sample (age 0); the action
  taken on them acts at the next sample, so an agent always decides one
  control period behind the law it replaces.
* **Reward**: minus the agent's horizontal position error, ``−‖(e_x,
  e_y)‖`` in metres, after the step: a formation held exactly scores 0.
* **Episode**: ends at the scenario's duration (truncation for every
  agent) or when the run diverges (termination); ``max_steps`` ends it
  sooner.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, Mapping, Optional, Tuple, Union

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from . import Fleet, Overrides, Scenario


class FormationEnv(ParallelEnv):
    """Followers of a shoal scenario as PettingZoo agents (see the module
    docs)."""

    metadata = {"name": "shoal_formation_v0", "render_modes": []}

    def __init__(
        self,
        scenario: Union[str, Mapping[str, Any]],
        set: Overrides = None,
        followers: Optional[Iterable[int]] = None,
        neighbours: int = 4,
        action_limit: float = 2.0,
        max_steps: Optional[int] = None,
    ) -> None:
        if isinstance(scenario, Scenario):
            raise TypeError("give the scenario's name, path or dict (reset(seed) re-reads it with that seed)")
        self._fleet = Fleet(scenario, set)
        n = self._fleet.followers
        ids = list(range(1, n + 1)) if followers is None else [int(i) for i in followers]
        for i in ids:
            if not 1 <= i <= n:
                raise ValueError(f"follower {i}: followers are numbered 1 to {n}")
        if not action_limit > 0:
            raise ValueError(f"action_limit must be > 0, got {action_limit}")
        self._ids = ids
        self._index = {f"follower_{i}": i for i in ids}
        self.possible_agents = list(self._index)
        self.agents: list = []
        self._pad = max(0, int(neighbours))
        w = self._fleet.width
        self._w = w
        self._entry = 2 * w + 4
        self._obs_space = spaces.Box(-np.inf, np.inf, shape=(2 * w + self._pad * self._entry,), dtype=np.float64)
        self._act_space = spaces.Box(-action_limit, action_limit, shape=(w,), dtype=np.float64)
        self._limit = float(action_limit)
        self._max_steps = max_steps
        self._steps = 0

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space

    def _observe(self) -> Dict[str, np.ndarray]:
        s = self._fleet.state  # (1 + n, 5, w): leader first
        own = np.concatenate([s[1:, 2, :], s[1:, 3, :]], axis=1)  # errors, (n, 2w)
        h = self._fleet.heard
        rows = np.concatenate([np.ones((h.age.size, 1)), h.age[:, None], h.position, h.velocity, h.offset], axis=1)
        dist = np.hypot(h.offset[:, 0], h.offset[:, 1])
        out: Dict[str, np.ndarray] = {}
        w, e = self._w, self._entry
        for name in self.agents:
            i = self._index[name]
            o = np.zeros(2 * w + self._pad * e)
            o[: 2 * w] = own[i - 1]
            if self._pad:
                lo, hi = np.searchsorted(h.receiver, [i, i + 1])
                near = lo + np.argsort(dist[lo:hi], kind="stable")[: self._pad]
                o[2 * w : 2 * w + near.size * e] = rows[near].ravel()
            out[name] = o
        return out

    def _rewards(self) -> Dict[str, float]:
        e = self._fleet.errors
        return {a: -float(np.hypot(e[self._index[a], 0], e[self._index[a], 1])) for a in self.agents}

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None) -> Tuple[Dict[str, np.ndarray], Dict[str, dict]]:
        self._fleet.reset(seed)
        self.agents = list(self.possible_agents)
        self._steps = 0
        return self._observe(), {a: {} for a in self.agents}

    def step(self, actions: Dict[str, Any]):
        ids, rows = [], []
        for name, a in actions.items():
            if name not in self._index:
                raise KeyError(f"no agent {name!r}; agents: {', '.join(self.possible_agents)}")
            ids.append(self._index[name])
            rows.append(np.clip(np.asarray(a, dtype=np.float64).reshape(self._w), -self._limit, self._limit))
        if ids:
            self._fleet.command(ids, np.array(rows))
        running = self._fleet.step(1)
        self._steps += 1
        obs = self._observe()
        rewards = self._rewards()
        diverged = self._fleet.diverged
        over = not running or (self._max_steps is not None and self._steps >= self._max_steps)
        terminations = {a: diverged for a in self.agents}
        truncations = {a: over and not diverged for a in self.agents}
        infos = {a: {"t": self._fleet.t} for a in self.agents}
        if diverged or over:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    @property
    def fleet(self) -> Fleet:
        """The fleet underneath (its state, time, the followers not flown)."""
        return self._fleet
