"""The species tables: every per-species array the kernels read, built from a config in one place.

A :class:`SpeciesTables` is frozen (its arrays are read-only) and is what the simulator passes
to the bond partition, the observation builder, the sampler and the metrics. The *bond
constraints* — ``orbitals`` (S, S) and ``bound`` (S,) — can be swapped between two steps with
:meth:`SpeciesTables.with_constraints` (a :class:`~.constraints.Constraints` value, or the two
arrays): the kernels take the arrays as arguments, so nothing is
rebuilt or recompiled, and the bond-slot width ``max_bond`` (the last axis of the bond lists)
stays fixed, so new constraints never reshape the state.

=================  ============  ============================================================
field              shape         meaning
=================  ============  ============================================================
``orbitals``       (S, S) int64  capacity of a robot of type i towards partners of type k
``bound``          (S,) int64    total capacity B^max (the valence) of type i
``mass``           (S,) float64  kinetic-term mass
``charge``         (S,) float64  charge c_i (the interaction strengths are built from it)
``precedence``     (S,) int64    partner types from highest to lowest bond precedence
``pair``           (P, S, S)     per species pair: I_ij [non-bonded, bonded with equal
                   float64       saturation flags, bonded with different flags], the distance
                                 scales and the penalty code (:func:`.potential.pair_table`)
``anchor``         (S,) bool     the species' robots are anchors
``max_bond``       int           bond-slot width M of the state's bond lists
=================  ============  ============================================================
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .constraints import Constraints, constraints_arg
from .potential import P_I_BONDED_DIFF, pair_table

__all__ = ["Constraints", "SpeciesTables", "check_constraints"]


def _frozen(a, dtype) -> np.ndarray:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


def check_constraints(orbitals, bound, n_species: int, max_bond: int
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``(orbitals (S, S), bound (S,))`` read-only int64 arrays.

    Every capacity must lie in ``[0, max_bond]`` (the bond-slot width the state was built with:
    a larger one would not fit the bond lists) and every bound must be ``>= 1``. Nothing else is
    required: a species left with no usable partner simply never bonds, and a bound above the
    usable capacity simply never saturates (the rule handles both). The array form of
    :meth:`Constraints.of <.constraints.Constraints.of>` (``n_species=``, ``max_bond=``).
    """
    c = Constraints.of(bound, orbitals, n_species=n_species, max_bond=max_bond)
    return c.orbitals, c.bound


@dataclass(frozen=True, eq=False)
class SpeciesTables:
    """Per-species arrays of a swarm (see the module docstring); build with :meth:`from_config`."""

    orbitals: np.ndarray
    bound: np.ndarray
    mass: np.ndarray
    charge: np.ndarray
    precedence: np.ndarray
    pair: np.ndarray
    anchor: np.ndarray
    max_bond: int

    @classmethod
    def from_config(cls, config) -> SpeciesTables:
        sp = config.species
        c = Constraints.of([s.bound for s in sp], [s.orbitals for s in sp],
                           n_species=config.n_species, max_bond=config.max_bond)
        return cls(orbitals=c.orbitals, bound=c.bound,
                   mass=_frozen([s.mass for s in sp], np.float64),
                   charge=_frozen([s.charge for s in sp], np.float64),
                   precedence=_frozen(config.precedence_order, np.int64),
                   pair=_frozen(pair_table(config), np.float64),
                   anchor=_frozen([s.anchor for s in sp], np.bool_),
                   max_bond=int(config.max_bond))

    @property
    def interaction(self) -> np.ndarray:
        """I_ij, ``(3, S, S)``: [non-bonded, bonded with equal flags, bonded with different]."""
        return self.pair[:P_I_BONDED_DIFF + 1]

    @property
    def n_species(self) -> int:
        return int(self.bound.shape[0])

    def with_constraints(self, constraints=None, *, bound=None, orbitals=None) -> SpeciesTables:
        """A copy with new bond constraints; the others (masses, charges, precedence,
        interaction strengths) are kept.

        ``constraints``: one :class:`~.constraints.Constraints`: it was checked when built, so
        only its fit (species count, capacities <= ``max_bond``) is checked here. Otherwise
        ``bound`` (S,) and/or ``orbitals`` (S, S) arrays, either omitted to keep the one in
        force, checked as :meth:`Constraints.of <.constraints.Constraints.of>` does.
        """
        c = constraints_arg(constraints, bound, orbitals, self.bond_constraints, self.max_bond)
        return replace(self, orbitals=c.orbitals, bound=c.bound)

    @property
    def bond_constraints(self) -> Constraints:
        """The bond constraints in force, as one :class:`~.constraints.Constraints` value."""
        return Constraints.unchecked(self.bound, self.orbitals)

