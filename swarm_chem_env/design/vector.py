"""``BondDesign-v0`` as a Gymnasium ``VectorEnv`` whose ``step`` runs all B swarms in one call.

>>> import gymnasium as gym, swarm_chem_env
>>> envs = gym.make_vec("swarm_chem_env/BondDesign-v0", num_envs=8,
...                     vectorization_mode="vector_entry_point", target="H2O")
>>> obs, infos = envs.reset(seed=0)                    # (8, obs_size)
>>> obs, rewards, terminations, truncations, infos = envs.step(envs.action_space.sample())

Sub-env k is a :class:`~.env.BondDesignEnv` (the same options, observation, reward and info)
whose swarm is slot k of one :class:`~swarm_chem_env.SwarmBatch`: a step applies the B actions,
advances the B swarms ``iterations`` iterations in compiled calls (with the early stop, a
stopped swarm is frozen while the others go on), then scores each. Sub-env k seeded with s
follows ``BondDesign-v0`` seeded with s bit for bit (``tests/test_swarm_batch.py``);
``reset(seed=s)`` seeds sub-env k with s + k, as Gymnasium's ``SyncVectorEnv`` does.

``autoreset_mode``: ``"next_step"`` (Gymnasium's default: the step after a termination
resets that sub-env and ignores its action) or ``"same_step"`` (it resets at once; ``infos``
then carry ``final_obs`` and ``final_info`` — what stable-baselines3's ``VecEnv`` expects,
see :mod:`.sb3`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from gymnasium.vector.utils import batch_space

from .._checks import check_int
from ..swarm_batch import SwarmBatch
from .env import BondDesignEnv
from .episodes import advance_batch
from .swarm import CHECK_EVERY

__all__ = ["BondDesignVectorEnv", "SequentialDesignVectorEnv"]

_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}


class BondDesignVectorEnv(VectorEnv):
    """``num_envs`` BondDesign-v0 envs over one swarm batch (see the module docstring)."""

    def __init__(self, num_envs: int = 8, *, autoreset_mode: str = "next_step",
                 **env_kwargs: Any):
        if autoreset_mode not in _MODES:
            raise ValueError(f"autoreset_mode: expected one of {sorted(_MODES)}, found "
                             f"{autoreset_mode!r}")
        self.num_envs = check_int("num_envs", num_envs, min=1)
        if env_kwargs.get("composition") is not None:
            raise ValueError("composition: each episode builds its own swarm, which one swarm "
                             "batch cannot hold; use swarm_chem_env.design.make."
                             "design_vector_env(...) (its sub-envs step one after the other)")
        self.envs = [BondDesignEnv(**env_kwargs) for _ in range(self.num_envs)]
        first = self.envs[0]
        self.config = first.config
        self._batch = SwarmBatch(self.config, [0] * self.num_envs)
        for k, env in enumerate(self.envs):
            env.sim = self._batch.slot(k)
        self.metadata = {**first.metadata, "autoreset_mode": _MODES[autoreset_mode]}
        self.render_mode = first.render_mode
        self.single_action_space = first.action_space
        self.single_observation_space = first.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, bool)
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, np.float32)

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + k for k in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset(seed=...): expected {self.num_envs} seeds, found "
                                 f"{len(seeds)}")
        infos: dict[str, Any] = {}
        for k, env in enumerate(self.envs):
            self._obs[k], info = env.reset(seed=seeds[k], options=options)
            infos = self._add_info(infos, info, k)
        self._autoreset[:] = False
        return self._obs.copy(), infos

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions: expected shape {self.action_space.shape} (one "
                             f"{self.single_action_space} action per sub-env), found "
                             f"{actions.shape}")
        B = self.num_envs
        rewards = np.zeros(B)
        terms = np.zeros(B, bool)
        truncs = np.zeros(B, bool)
        infos: dict[str, Any] = {}
        stepping = ~self._autoreset
        for k in np.flatnonzero(self._autoreset):  # next-step autoreset: this step resets
            self._obs[k], info = self.envs[k].reset()
            infos = self._add_info(infos, info, k)
        same_step = self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        for k, res in enumerate(self.decide(actions, stepping)):
            if res is None:
                continue
            obs, rewards[k], terms[k], truncs[k], info = res
            if same_step and terms[k]:
                info = {**info, "final_obs": obs, "final_info": dict(info)}
                obs, reset_info = self.envs[k].reset()
                info.update({f"reset_{key}": v for key, v in reset_info.items()})
            self._obs[k] = obs
            infos = self._add_info(infos, info, k)
        self._autoreset = terms | truncs if not same_step else np.zeros(B, bool)
        return self._obs.copy(), rewards, terms, truncs, infos

    def decide(self, actions, stepping=None) -> list[tuple | None]:
        """One decision of every sub-env with ``stepping[k]`` (default all): apply the actions,
        advance those swarms together, score them; returns each sub-env's
        ``(obs, reward, terminated, truncated, info)`` as its own ``step`` would (``None`` where
        not stepping). No autoreset: the caller resets terminated sub-envs."""
        B = self.num_envs
        stepping = np.ones(B, bool) if stepping is None else np.asarray(stepping, bool)
        for k in np.flatnonzero(stepping):
            self.envs[k]._begin_decision(actions[k])
        first = self.envs[0]
        done = advance_batch(self._batch, first.iterations, first.early_stop, CHECK_EVERY,
                             active=stepping)
        return [self.envs[k]._end_decision(int(done[k])) if stepping[k] else None
                for k in range(B)]

    def render(self):
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs) -> None:
        self.envs = []


class SequentialDesignVectorEnv(SyncVectorEnv):
    """``num_envs`` design envs (``env_cls``, default :class:`~.env.BondDesignEnv`) stepped one
    after the other — for what one swarm batch cannot hold (a swarm built per episode, anchors)
    — with the ``decide`` verb of :class:`BondDesignVectorEnv` that the learners use. Autoreset
    in the same step (as stable-baselines3 expects)."""

    env_cls = BondDesignEnv

    def __init__(self, num_envs: int = 8, **env_kwargs: Any):
        n = check_int("num_envs", num_envs, min=1)
        cls = self.env_cls
        super().__init__([lambda: cls(**env_kwargs) for _ in range(n)],
                         autoreset_mode=AutoresetMode.SAME_STEP)

    def decide(self, actions, stepping=None) -> list[tuple | None]:
        """One decision of every sub-env with ``stepping[k]`` (default all): each sub-env's
        ``(obs, reward, terminated, truncated, info)`` as its own ``step`` returns it (``None``
        where not stepping). No autoreset: the caller resets terminated sub-envs."""
        B = self.num_envs
        stepping = np.ones(B, bool) if stepping is None else np.asarray(stepping, bool)
        return [self.envs[k].step(actions[k]) if stepping[k] else None for k in range(B)]
