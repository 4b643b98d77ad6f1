"""The batched swarm as a TorchRL ``EnvBase``: batch size ``[B]`` and an agent dimension.

``SwarmChemTorchRLEnv(task, num_envs=B)`` wraps :class:`~swarm_chem_env.marl.SwarmBatchEnv`
the way TorchRL's ``VmasEnv`` exposes a VMAS scenario, so MARL code written for VMAS (TorchRL's
multi-agent PPO tutorial, BenchMARL's models) reads it unchanged:

=================================  ====================  =====================================
key                                shape                 spec
=================================  ====================  =====================================
``(group, "observation")``         (B, n_g, D) float32   ``Unbounded`` (D = 23 + 11·K)
``(group, "action")``              (B, n_g, 2) float32   ``Bounded(-v_max, v_max)``
``(group, "reward")``              (B, n_g, 1) float32   ``Unbounded``
``"done"``, ``"terminated"``,      (B, 1) bool           ``Categorical(2)``; ``terminated`` is
``"truncated"``                                          always False, ``truncated`` at the
                                                         task's horizon
``"complete"``, ``"molecules"``    (B, 1) int64          complete target molecules; the
                                                         paper's molecule metric
=================================  ====================  =====================================

``group_by="all"`` (default) puts every robot in one group ``"agents"`` — the species is in the
observation's one-hot, so one shared policy serves every species; ``group_by="species"`` makes
one group per species (``"hydrogen"``, ``"oxygen"``, …), in robot-id order within each.
``check_env_specs`` passes (``tests/test_marl_env.py``). Actions outside the box raise, as in
``swarm_chem_v0`` (a ``TanhNormal`` policy stays inside it).

Seeding: ``set_seed(s)`` makes the swarms' next episodes take seeds s, s + 1, … (each reset
swarm takes the next unused one), so a collector's trajectories are a function of the seed.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from .batch import SwarmBatchEnv

__all__ = ["SwarmChemTorchRLEnv", "GROUPINGS"]

GROUPINGS = ("all", "species")


class SwarmChemTorchRLEnv(EnvBase):
    """B swarms of one task as a TorchRL env (see the module docstring)."""

    def __init__(self, task, num_envs: int = 64, *, seed: int = 0, group_by: str = "all",
                 device="cpu"):
        if group_by not in GROUPINGS:
            raise ValueError(f"group_by: expected one of {list(GROUPINGS)}, found {group_by!r}")
        self.core = SwarmBatchEnv(task, num_envs, seed=seed)
        super().__init__(device=device, batch_size=torch.Size([self.core.num_envs]))
        self.group_by = group_by
        self.group_map = self._groups()
        self._make_specs()

    def _groups(self) -> dict[str, slice | np.ndarray]:
        """Each group's robots: a slice where they are contiguous (a view, no gather)."""
        core = self.core
        if self.group_by == "all":
            return {"agents": slice(0, core.n_agents)}
        names = self.core.config.species_names
        out: dict[str, slice | np.ndarray] = {}
        for s in np.unique(core.species):
            idx = np.flatnonzero(core.species == s)
            contiguous = idx[-1] - idx[0] + 1 == idx.size
            out[names[s]] = slice(int(idx[0]), int(idx[-1]) + 1) if contiguous else idx
        return out

    @staticmethod
    def _size(idx) -> int:
        return idx.stop - idx.start if isinstance(idx, slice) else idx.size

    def _make_specs(self) -> None:
        B = self.batch_size
        core = self.core
        obs, act, rew = Composite(shape=B), Composite(shape=B), Composite(shape=B)
        for g, idx in self.group_map.items():
            shape = B + (self._size(idx),)
            obs[g] = Composite(observation=Unbounded(shape=shape + (core.obs_dim,),
                                                     dtype=torch.float32), shape=shape)
            act[g] = Composite(action=Bounded(-core.v_max, core.v_max, shape=shape + (2,),
                                              dtype=torch.float32), shape=shape)
            rew[g] = Composite(reward=Unbounded(shape=shape + (1,), dtype=torch.float32),
                               shape=shape)
        obs["complete"] = Unbounded(shape=B + (1,), dtype=torch.int64)
        obs["molecules"] = Unbounded(shape=B + (1,), dtype=torch.int64)
        self.observation_spec = obs
        self.action_spec = act
        self.reward_spec = rew
        flag = Categorical(2, shape=B + (1,), dtype=torch.bool)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(),
                                   shape=B)

    # ---- EnvBase ----------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self.core.seed_episodes(0 if seed is None else int(seed))

    def _out(self, with_reward: bool) -> TensorDict:
        core = self.core
        out = {}
        for g, idx in self.group_map.items():
            # one copy each: the core's arrays are overwritten by the next step
            grp = {"observation": torch.from_numpy(np.array(core.obs[:, idx]))}
            if with_reward:
                grp["reward"] = torch.from_numpy(
                    core.reward[:, idx, None].astype(np.float32))
            out[g] = TensorDict(grp, batch_size=self.batch_size + (self._size(idx),))
        done = torch.from_numpy(core.done.copy())[:, None]
        out["done"] = done
        out["truncated"] = done.clone()
        out["terminated"] = torch.zeros_like(done)
        out["complete"] = torch.from_numpy(core.complete.copy())[:, None]
        out["molecules"] = torch.from_numpy(core.molecules)[:, None]
        return TensorDict(out, batch_size=self.batch_size, device=self.device)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(self.batch_size).cpu().numpy()
        self.core.reset(mask)
        return self._out(with_reward=False)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        core = self.core
        if len(self.group_map) == 1:  # one group of every robot: its actions as they come
            (g,) = self.group_map
            v = tensordict.get((g, "action")).detach().cpu().numpy()
        else:
            v = np.empty((core.num_envs, core.n_agents, 2))
            for g, idx in self.group_map.items():
                v[:, idx] = tensordict.get((g, "action")).detach().cpu().numpy()
        core.step_checked(core.check_actions(v))
        return self._out(with_reward=True)
