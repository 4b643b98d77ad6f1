"""Reward functions for the ``swarm_chem_v0`` ParallelEnv: small injectable callables.

The paper has no reward — its robots follow a fixed controller — so rewards are a modelling
choice of this library, built from the paper's swarm metrics (molecules formed, bonds held).
Pass one as ``parallel_env(..., reward_fn=...)``; the default is
``MoleculeCountReward("delta")``.

Signature
---------
A reward function is any callable

    reward_fn(sim, metrics, prev_metrics) -> float | np.ndarray of shape (n,)

called once per ``env.step``, after the swarm has moved:

* ``sim`` — the env's :class:`~swarm_chem_env.simulator.Simulator` after the step: read
  ``sim.state`` (positions, velocities, species, the bond partition the robots just used, ...)
  and ``sim.config``; do not modify it.
* ``metrics`` — :class:`~swarm_chem_env.simulator.StepMetrics` of this step (``iteration``,
  ``velocity_error``, ``remaining_bonds``, ``molecules``, the paper's metrics, spec §4).
* ``prev_metrics`` — the same for the previous step; after ``reset`` these are the metrics of the
  initial state (no bonds: 0 molecules, every bond remaining; ``iteration`` −1).

Return a scalar for a team reward (every agent gets it) or one value per robot, in robot-id order
(= ``env.possible_agents`` order). Values must be finite. An optional method ``reset(sim)`` is
called at every ``env.reset`` (after the swarm is re-initialised) for rewards that keep state.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["RewardFn", "MoleculeCountReward", "BondSatisfactionReward"]


class RewardFn(Protocol):
    """``(sim, metrics, prev_metrics) -> float | (n,) array`` (see the module docstring)."""

    def __call__(self, sim, metrics, prev_metrics) -> float | np.ndarray: ...


class MoleculeCountReward:
    """Team reward from the number of molecules (saturated bond groups, spec §4.3).

    ``mode="delta"`` (default): molecules_t − molecules_{t−1}, so an episode's return is the
    final molecule count (minus the initial 0) — the signal is sparse but unbiased.
    ``mode="count"``: molecules_t / n_max with n_max = n_robots // 2, an upper bound on the
    number of molecules (each needs at least two robots), so the reward lies in [0, 1].

    Note the metric's iteration-0 artefact (see :mod:`swarm_chem_env.metrics`): with every
    previous partition empty, the first step saturates many one-sided bonds and water reports
    ≈ 70 "molecules", which collapse at the next step; with ``"delta"`` the first two rewards
    are +≈70 and −≈70.
    """

    MODES = ("delta", "count")

    def __init__(self, mode: str = "delta"):
        if mode not in self.MODES:
            raise ValueError(f"MoleculeCountReward: mode expected one of {list(self.MODES)}, "
                             f"found {mode!r}")
        self.mode = mode

    def __call__(self, sim, metrics, prev_metrics) -> float:
        if self.mode == "delta":
            return float(metrics.molecules - prev_metrics.molecules)
        return metrics.molecules / max(1, sim.n // 2)

    def __repr__(self) -> str:
        return f"MoleculeCountReward(mode={self.mode!r})"


class BondSatisfactionReward:
    """Per-robot reward: bonds held in the robot's new partition / its capacity ``bound``.

    In [0, 1]; 1 for a saturated robot. Dense and local (a robot's value depends on its own bond
    lists only), but it rewards bonds, not finished molecules. The capacity is the one in force
    (``sim.tables.bound``: it follows ``set_constraints``).
    """

    def __call__(self, sim, metrics, prev_metrics) -> np.ndarray:
        st = sim.state
        bound = sim.tables.bound[st.species].astype(np.float64)
        return st.bond_counts.sum(axis=1) / bound

    def __repr__(self) -> str:
        return "BondSatisfactionReward()"
