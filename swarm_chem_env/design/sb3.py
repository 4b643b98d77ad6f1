"""``BondDesign-v0`` as a stable-baselines3 ``VecEnv``: B episodes, one compiled batch per step.

>>> from swarm_chem_env.design.sb3 import BondDesignVecEnv
>>> from stable_baselines3 import PPO
>>> venv = BondDesignVecEnv(8, target="CH4")               # the rl extra (stable-baselines3)
>>> PPO("MlpPolicy", venv, n_steps=16).learn(256)           # doctest: +SKIP

It drives the sub-envs of a :class:`~.vector.BondDesignVectorEnv` (so every option of
``BondDesign-v0`` works) with SB3's conventions: per-env info dicts, the episode ended by a
termination reset at once with its last observation in ``info["terminal_observation"]``, seeds
from ``venv.seed(s)`` (s + k for sub-env k) used at the next reset. Sub-env k follows
``DummyVecEnv`` over ``BondDesign-v0`` bit for bit, without a process per env.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .vector import BondDesignVectorEnv

__all__ = ["BondDesignVecEnv"]


class BondDesignVecEnv(VecEnv):
    """stable-baselines3 ``VecEnv`` of ``num_envs`` BondDesign-v0 envs (see module docstring)."""

    def __init__(self, num_envs: int = 8, **env_kwargs: Any):
        self.vector = BondDesignVectorEnv(num_envs, **env_kwargs)
        self.envs = self.vector.envs
        super().__init__(num_envs, self.vector.single_observation_space,
                         self.vector.single_action_space)
        self._actions: np.ndarray | None = None
        self._buf = np.zeros((num_envs,) + self.observation_space.shape, np.float32)

    def reset(self) -> np.ndarray:
        for k, env in enumerate(self.envs):
            opts = self._options[k] or None
            self._buf[k], self.reset_infos[k] = env.reset(seed=self._seeds[k], options=opts)
        self._reset_seeds()
        self._reset_options()
        return self._buf.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait(): call step_async(actions) first")
        n = self.num_envs
        rewards = np.zeros(n, np.float32)
        dones = np.zeros(n, bool)
        infos: list[dict] = []
        for k, (obs, r, term, trunc, info) in enumerate(self.vector.decide(self._actions)):
            rewards[k] = r
            dones[k] = term or trunc
            info = dict(info)
            if dones[k]:
                info["terminal_observation"] = obs
                info["TimeLimit.truncated"] = bool(trunc and not term)
                obs, self.reset_infos[k] = self.envs[k].reset()
            self._buf[k] = obs
            infos.append(info)
        self._actions = None
        return self._buf.copy(), rewards, dones, infos

    def close(self) -> None:
        self.vector.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            setattr(self.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs
                   ) -> list[Any]:
        return [getattr(self.envs[i], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [env.render() for env in self.envs]
