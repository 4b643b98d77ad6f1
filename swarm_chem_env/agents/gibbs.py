"""The paper's GRF–MH controller as a policy over local observations (paper Sec. III, Alg. 2).

``GibbsPolicy(config)`` maps an observations dict ``{agent: obs}`` to an actions dict
``{agent: velocity}`` for all agents at once, in one compiled call
(:func:`swarm_chem_env.physics.sampler.gibbs_velocities`). Each robot's action is a function of its
own observation row, its index in ``possible_agents``, the policy's step counter and seed only —
nothing global. It is the very kernel the simulator's built-in controller runs, so

    env = swarm_chem_env.parallel_env("water")
    obs, infos = env.reset(seed=7)
    policy = GibbsPolicy(env.config, seed=7)
    while env.agents:
        obs, rew, term, trunc, infos = env.step(policy(obs))

follows the same trajectory, bit for bit, as ``Simulator("water", seed=7).run(...)`` — as long as
no robot has more than ``k_neighbours`` neighbours within λ (beyond K, the policy only sees, and
only reacts to, its K nearest neighbours, while the built-in controller sees them all).

Actions are float64 arrays (full precision, inside the float32 Box action space's bounds) so that
no rounding separates the two callers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from swarm_chem_env._checks import check_int
from swarm_chem_env.batch import BatchedDict, batch_of
from swarm_chem_env.configs import load_config
from swarm_chem_env.physics.arena import arena_for
from swarm_chem_env.physics.observation import ObsLayout
from swarm_chem_env.physics.sampler import gibbs_velocities, sampler_tables

__all__ = ["GibbsPolicy", "RandomPolicy"]


class GibbsPolicy:
    """Gibbs random field + Metropolis–Hastings velocity sampler over local observations.

    Parameters
    ----------
    config : the env's ``SwarmConfig`` (``env.config``) — species masses/charges and the
        controller constants; nothing about the current state.
    seed : keys the random draws; use the env's reset seed to reproduce the built-in controller.
    agents : agent names in robot-id order (default: the env's ``possible_agents`` for config).
    """

    def __init__(self, config, seed: int | None = None, agents: Sequence[str] | None = None):
        self.config = load_config(config)
        self._sampler = sampler_tables(self.config)  # the kernel's tables, built once
        self._n_wall = arena_for(self.config).n_features
        self.agents = list(agents) if agents is not None else list(self.config.robot_names)
        self._index = {a: i for i, a in enumerate(self.agents)}
        self._ids = np.arange(len(self.agents), dtype=np.int64)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        """Restart the step counter (call with the env's seed at every ``env.reset``)."""
        seed = self.config.seed if seed is None else seed
        self.seed = check_int("GibbsPolicy seed", seed, min=0)
        self.step = 0

    def act(self, obs: np.ndarray, robot_ids: np.ndarray, step: int) -> np.ndarray:
        """Batched form: observation rows (m, obs_size) -> velocities (m, D) float64."""
        obs = np.ascontiguousarray(obs, dtype=np.float32)
        S = self.config.n_species
        lay = ObsLayout(S, 0, self._n_wall, self.config.world.dim)
        if obs.ndim != 2 or obs.shape[1] < lay.size or (obs.shape[1] - lay.size) % lay.nbr_stride:
            raise ValueError(f"GibbsPolicy: observation rows of an env with {S} species "
                             f"expected, found shape {obs.shape}")
        return gibbs_velocities(obs, np.ascontiguousarray(robot_ids, np.int64), int(step),
                                np.uint64(self.seed), self._sampler)

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``{agent: observation}`` (any subset of agents, any order) -> ``{agent: velocity}``.

        The env's observation dict is a :class:`~swarm_chem_env.batch.BatchedDict`: its rows
        are used as one array without stacking; the actions come back as a BatchedDict too.
        """
        rows = batch_of(observations, self.agents)
        if rows is not None:  # every agent, in robot-id order
            names, ids = self.agents, self._ids
        else:
            names = list(observations)
            try:
                ids = np.array([self._index[a] for a in names], np.int64)
            except KeyError as exc:
                raise KeyError(f"GibbsPolicy: unknown agent {exc.args[0]!r}; expected names "
                               f"like {self.agents[:2]}") from None
            rows = np.stack([observations[a] for a in names]) if names else np.zeros((0, 1))
        v = self.act(rows, ids, self.step) if len(names) else \
            np.zeros((0, self.config.world.dim))
        self.step += 1
        return BatchedDict(names, v)


class RandomPolicy:
    """Uniform random velocity commands in the action box, from a seeded generator."""

    def __init__(self, config, seed: int | None = None):
        self.config = load_config(config)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(self.config.seed if seed is None else seed)

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        vmax = self.config.world.v_max
        D = self.config.world.dim
        v = self.rng.uniform(-vmax, vmax, size=(len(observations), D)).astype(np.float32)
        return BatchedDict(list(observations), v)
