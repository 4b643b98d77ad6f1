"""Bond design with one agent per species: a PettingZoo ``ParallelEnv`` over ``BondDesign-v0``.

>>> from swarm_chem_env.design.parallel import BondDesignParallelEnv
>>> env = BondDesignParallelEnv(target="C2H8N2")      # agents: hydrogen, nitrogen, carbon
>>> obs, infos = env.reset(seed=0)
>>> actions = {a: env.action_space(a).sample() for a in env.agents}
>>> obs, rewards, terminations, truncations, infos = env.step(actions)

The agents are the swarm's species types (``possible_agents``: their names, in type order).
Each chooses **its own** bond constraints — ``MultiDiscrete([max_bond] + [max_bond + 1] * S)``:
``[bound − 1, capacity towards type 0, ..., towards type S − 1]``, the agent's row of the
single-agent action — and the robots are driven by the paper's controller. A step joins the S
rows in type order into one :class:`~.env.BondDesignEnv` action, so the same seed and the same
rows give the single-agent env's episode bit for bit.

* **observation** (per agent): the single-agent observation (the target, the swarm, the
  constraints in force, the molecules; :mod:`.env`) followed by a one-hot of the agent's type;
  ``state()``: the single-agent observation.
* **reward**: the team's — the same graded (or exact) score for every agent.
* **termination**: after ``decisions`` decisions, for all agents at once; no truncation.
* ``infos[agent]``: fixed-shape numbers, so that TorchRL and RLlib batch them: ``exact``,
  ``graded``, ``iterations``, ``decision``, ``class_id`` (−1 before the first decision),
  ``bound`` (S,) and ``orbitals`` (S, S) (canonical, as applied; zeros before the first
  decision). The single-agent ``info`` with the census and the target is ``env.last_info``.

Every option is :class:`~.env.BondDesignEnv`'s (``target``, ``species``, ``iterations``,
``decisions``, ``max_bond``, ``reward``, ``early_stop``, ``preset``, ``render_mode``).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .env import BondDesignEnv

__all__ = ["BondDesignParallelEnv", "parallel_env"]


class BondDesignParallelEnv(ParallelEnv):
    """One agent per species choosing its own bond constraints (see the module docstring)."""

    metadata = {"name": "bond_design_parallel_v0", "render_modes": ["rgb_array"],
                "render_fps": 4, "is_parallelizable": True}

    def __init__(self, **env_kwargs: Any):
        self.design = BondDesignEnv(**env_kwargs)
        d = self.design
        self.render_mode = d.render_mode
        self.possible_agents = [s.name for s in d.config.species]
        self.agents: list[str] = []
        S, mb = d.S, d.max_bond
        self._row = spaces.MultiDiscrete(np.array([mb] + [mb + 1] * S, np.int64))
        self._obs_space = spaces.Box(0.0, 1.0, (d.observation_space.shape[0] + S,), np.float32)
        self.state_space = d.observation_space
        self._state = np.zeros(d.observation_space.shape, np.float32)
        self.last_info: dict[str, Any] = {}

    @functools.cache  # noqa: B019 - PettingZoo's recommended pattern
    def observation_space(self, agent: str) -> spaces.Box:
        self._index(agent)
        return self._obs_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.MultiDiscrete:
        self._index(agent)
        return self._row

    def _index(self, agent: str) -> int:
        try:
            return self.possible_agents.index(agent)
        except ValueError:
            raise KeyError(f"agent: expected one of {self.possible_agents}, found "
                           f"{agent!r}") from None

    def _observations(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        self._state = obs
        S = self.design.S
        out = {}
        for k, a in enumerate(self.possible_agents):
            onehot = np.zeros(S, np.float32)
            onehot[k] = 1.0
            out[a] = np.concatenate([obs, onehot])
        return out

    def _infos(self, info: dict) -> dict[str, dict]:
        self.last_info = info
        S = self.design.S
        num = {"exact": float(info["exact"]), "graded": float(info["graded"]),
               "iterations": int(info["iterations"]), "decision": int(info["decision"]),
               "class_id": int(info.get("class_id", -1)),
               "bound": np.asarray(info.get("bound", np.zeros(S)), np.int64),
               "orbitals": np.asarray(info.get("orbitals", np.zeros((S, S))), np.int64)}
        return {a: {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in num.items()}
                for a in self.agents}

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, info = self.design.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return self._observations(obs), self._infos(info)

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step(): the episode has ended; call reset()")
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self.agents]
        if missing or extra:
            raise ValueError(f"actions: expected one action per agent {self.agents}, found "
                             f"keys {sorted(actions)} (missing {missing}, unknown {extra})")
        rows = []
        for a in self.possible_agents:
            row = np.asarray(actions[a])
            if row.shape != self._row.shape or not self._row.contains(row.astype(np.int64)):
                raise ValueError(f"actions[{a!r}]: expected an element of {self._row} "
                                 f"([bound - 1, capacity per type]), found {row.tolist()}")
            rows.append(row.astype(np.int64))
        obs, reward, terminated, truncated, info = self.design.step(np.concatenate(rows))
        agents = self.agents
        observations = self._observations(obs)
        rewards = {a: float(reward) for a in agents}
        terms = {a: bool(terminated) for a in agents}
        truncs = {a: bool(truncated) for a in agents}
        infos = self._infos(info)
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        return self._state.copy()

    def render(self):
        return self.design.render()

    def close(self) -> None:
        self.design.close()


def parallel_env(**env_kwargs: Any) -> BondDesignParallelEnv:
    """PettingZoo-style factory: ``parallel_env(target="C2H8N2")``."""
    return BondDesignParallelEnv(**env_kwargs)
