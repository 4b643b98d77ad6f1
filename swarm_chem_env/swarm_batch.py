"""Many independent swarms of one config, advanced together in one compiled call.

The design search, the design env's vector form and the learners run thousands of *small*
swarms (36 robots × 1000 iterations). One :class:`~swarm_chem_env.Simulator` per swarm pays a
trip from Python into the compiled step per iteration or chunk; a :class:`SwarmBatch` stacks B
swarms — their own seeds, their own bond constraints — along a leading axis and runs
``n`` iterations of all of them in one call (:func:`~swarm_chem_env.physics.step.advance_batch`).
Swarm b's trajectory is bit-identical to a ``Simulator(config, seed=seeds[b])`` under the same
constraints (``tests/test_swarm_batch.py``).

>>> from swarm_chem_env import SwarmBatch
>>> batch = SwarmBatch("water", seeds=[1, 2, 3])
>>> rows = batch.advance(500)                 # (3, 500, 4): iteration, vel. error, bonds, molecules
>>> batch.census(0)                           # doctest: +SKIP

Not batched: anchor schedules (each swarm would need its moves at its own step; use a
``Simulator``) and the metric columns computed in Python (``connected``, ``chain_length``):
:meth:`advance` returns the paper's three metrics only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ._checks import check_int
from .configs import load_config
from .metrics import census as _census
from .physics.constraints import Constraints, constraints_arg
from .physics.step import StepArena, StepControl, StepState, StepTables, advance_batch
from .simulator import Simulator
from .state import SwarmState

__all__ = ["OneSwarm", "SwarmBatch", "SwarmSlot"]


def _readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view: the kernels then see the same array types as a Simulator's frozen
    species tables, so the batch reuses the single swarm's compiled step (no second compile)."""
    v = a.view()
    v.flags.writeable = False
    return v


class SwarmBatch:
    """B swarms of one config (see the module docstring).

    Parameters
    ----------
    config : SwarmConfig, preset name or YAML path (the same for every swarm).
    seeds : one seed per swarm (B = len(seeds)).
    constraints : optional, one :class:`~swarm_chem_env.Constraints` or an
        ``(orbitals (S, S), bound (S,))`` pair per swarm, or ``None`` entries for the
        config's own; validated as :meth:`Simulator.set_constraints` does.
    """

    def __init__(self, config, seeds: Sequence[int], constraints: Sequence | None = None):
        self.config = load_config(config)
        if self.config.anchor_schedule:
            raise ValueError("SwarmBatch: this config has an anchor_schedule, which a batch does "
                             "not run (each swarm would need its moves at its own step); use one "
                             "Simulator per swarm")
        seeds = list(seeds)
        if not seeds:
            raise ValueError("SwarmBatch: expected at least one seed, found none")
        if constraints is not None and len(constraints) != len(seeds):
            raise ValueError(f"SwarmBatch: expected one constraints entry per seed "
                             f"({len(seeds)}), found {len(constraints)}")
        self._sim = Simulator(self.config, seed=seeds[0])  # the template: tables and parameters
        self._config_tables = self._sim.tables
        B, n = len(seeds), self._sim.n
        c = self.config
        S, M = c.n_species, c.max_bond
        D = c.world.dim
        self.positions = np.empty((B, n, D))
        self.velocities = np.empty((B, n, D))
        self.heading = np.empty((B, n))
        self.bonds = np.empty((B, n, S, M), np.int32)
        self.bond_counts = np.empty((B, n, S), np.int32)
        self.bounded = np.empty((B, n), bool)
        self.steps = np.zeros(B, np.int64)
        self.seeds = np.zeros(B, np.uint64)
        self.orbitals = np.empty((B, S, S), np.int64)
        self.bound = np.empty((B, S), np.int64)
        self._bound_r = np.empty((B, n), np.int32)
        for b, seed in enumerate(seeds):
            self.reset(b, seed, None if constraints is None else constraints[b])

    @property
    def size(self) -> int:
        """B, the number of swarms."""
        return int(self.positions.shape[0])

    @property
    def n(self) -> int:
        """Robots per swarm."""
        return int(self.positions.shape[1])

    def _index(self, b) -> int:
        return check_int("swarm", b, min=0, max=self.size - 1)

    # ---- per swarm ------------------------------------------------------------------------
    def reset(self, b: int, seed: int, constraints=None) -> None:
        """Swarm ``b`` back to the initial state of ``seed`` under ``constraints``
        (a :class:`~swarm_chem_env.Constraints` or ``(bound, orbitals)``; default the
        config's)."""
        b = self._index(b)
        sim = self._sim
        sim.reset(seed)
        st = sim.state
        self.positions[b], self.velocities[b], self.heading[b] = (st.positions, st.velocities,
                                                                  st.heading)
        self.bonds[b], self.bond_counts[b], self.bounded[b] = st.bonds, st.bond_counts, st.bounded
        self.steps[b] = st.step
        self.seeds[b] = np.uint64(st.seed)
        if constraints is None:
            constraints = self._config_tables.bond_constraints
        if isinstance(constraints, Constraints):
            self.set_constraints(b, constraints)
        else:
            bound, orbitals = constraints
            self.set_constraints(b, bound=bound, orbitals=orbitals)

    def set_constraints(self, b: int, constraints=None, *, bound=None, orbitals=None) -> None:
        """Swap swarm ``b``'s bond constraints between two steps (as
        :meth:`Simulator.set_constraints`: one :class:`~swarm_chem_env.Constraints`, or the
        arrays by name, either omitted to keep swarm ``b``'s; validated, nothing
        recompiled)."""
        b = self._index(b)
        c = constraints_arg(constraints, bound, orbitals, self.bond_constraints(b),
                            self.config.max_bond)
        self.orbitals[b], self.bound[b] = c.orbitals, c.bound
        self._bound_r[b] = c.bound[self._sim.state.species]

    def constraints(self, b: int) -> Constraints:
        """Swarm ``b``'s bond constraints in force (the same value as
        :meth:`bond_constraints`)."""
        return self.bond_constraints(b)

    def bond_constraints(self, b: int) -> Constraints:
        """Swarm ``b``'s bond constraints in force as one :class:`~swarm_chem_env.Constraints`
        (a copy)."""
        b = self._index(b)
        return Constraints.unchecked(self.bound[b], self.orbitals[b])

    def state(self, b: int, copy: bool = True) -> SwarmState:
        """Swarm ``b``'s state (a copy; ``copy=False``: views into the batch, valid until the
        next :meth:`advance` or :meth:`reset`)."""
        b = self._index(b)
        st = self._sim.state
        view = SwarmState(positions=self.positions[b], velocities=self.velocities[b],
                          species=st.species, bonds=self.bonds[b],
                          bond_counts=self.bond_counts[b], bounded=self.bounded[b],
                          anchor=st.anchor, step=int(self.steps[b]), seed=int(self.seeds[b]),
                          heading=self.heading[b])
        return view.copy() if copy else view

    def slot(self, b: int) -> SwarmSlot:
        """Swarm ``b`` as a one-swarm handle (:class:`SwarmSlot`)."""
        return SwarmSlot(self, self._index(b))

    def census(self, b: int) -> dict:
        """Swarm ``b``'s census (formula → count, Hill order), as :meth:`Simulator.census`."""
        b = self._index(b)
        return _census(self._sim.state.species, self.bonds[b], self.bond_counts[b],
                       self.bounded[b], self.config.symbols)

    # ---- all swarms -----------------------------------------------------------------------
    def advance(self, steps: int, active=None) -> np.ndarray:
        """Run ``steps`` iterations of every swarm (or of those where ``active`` (B,) bool is
        true) in one compiled call; returns the metric rows ``(B, steps, 4)`` float64
        (iteration, velocity error, remaining bonds, molecules; rows of inactive swarms are
        NaN)."""
        steps = check_int("steps", steps, min=1)
        if active is None:
            act = np.ones(self.size, bool)
        else:
            act = np.asarray(active)
            if act.shape != (self.size,) or act.dtype != bool:
                raise ValueError(f"active: expected a bool array of shape ({self.size},), found "
                                 f"{act.dtype} {act.shape}")
        sim = self._sim
        st = sim.state
        k = sim.kernel_inputs
        t = sim.tables
        out = np.full((self.size, steps, 4), np.nan)
        advance_batch(
            steps, act,
            StepState(self.positions, self.velocities, self.heading, st.species, st.anchor,
                      self.bonds, self.bond_counts, self.bounded),
            StepTables(self._bound_r, _readonly(self.orbitals), _readonly(self.bound),
                       t.precedence, t.mass, t.pair),
            StepControl(self.config.world.sensing, k.f_params, k.i_params, k.ids, self.seeds),
            StepArena(k.arena_params, k.kinds, k.kinematics_params), self.steps, out)
        return out


@runtime_checkable
class OneSwarm(Protocol):
    """The verbs of one swarm that the design envs and episode runners use, declared once:
    a :class:`~swarm_chem_env.Simulator` has them, and so has one swarm of a batch
    (:class:`SwarmSlot`)."""

    config: Any

    @property
    def state(self) -> SwarmState: ...

    @property
    def n(self) -> int: ...

    @property
    def constraints(self) -> Constraints: ...

    @property
    def bond_constraints(self) -> Constraints: ...

    def reset(self, seed: int) -> SwarmState: ...

    def set_constraints(self, constraints=None, *, bound=None, orbitals=None) -> None: ...

    def census(self) -> dict: ...

    def advance(self, steps: int) -> Any: ...


class SwarmSlot:
    """One swarm of a :class:`SwarmBatch`, with the :class:`Simulator` verbs of
    :class:`OneSwarm` (``state``, ``reset``, ``set_constraints``, ``constraints``, ``census``,
    ``advance``): the design env's vector form gives each sub-env one. ``advance`` moves this
    swarm alone; the vector env advances the whole batch at once instead."""

    def __init__(self, batch: SwarmBatch, b: int):
        self.batch, self.b = batch, b
        self.config = batch.config

    @property
    def state(self) -> SwarmState:
        return self.batch.state(self.b, copy=False)

    @property
    def n(self) -> int:
        return self.batch.n

    @property
    def constraints(self) -> Constraints:
        return self.batch.constraints(self.b)

    @property
    def bond_constraints(self) -> Constraints:
        return self.batch.bond_constraints(self.b)

    def reset(self, seed: int) -> SwarmState:
        """The initial state of ``seed``; the constraints in force are kept (as
        :meth:`Simulator.reset`)."""
        self.batch.reset(self.b, seed, self.batch.bond_constraints(self.b))
        return self.state

    def set_constraints(self, constraints=None, *, bound=None, orbitals=None) -> None:
        self.batch.set_constraints(self.b, constraints, bound=bound, orbitals=orbitals)

    def census(self) -> dict:
        return self.batch.census(self.b)

    def advance(self, steps: int) -> None:
        active = np.zeros(self.batch.size, bool)
        active[self.b] = True
        self.batch.advance(steps, active)
