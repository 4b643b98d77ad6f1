"""The species tables: every per-species array the kernels read, built from a config in one place.

A :class:`SpeciesTables` is frozen (its arrays are read-only) and is what the simulator passes
to the bond partition, the observation builder, the sampler and the metrics. The *bond
constraints* — ``orbitals`` (S, S) and ``bound`` (S,) — can be swapped between two steps with
:meth:`SpeciesTables.with_constraints`: the kernels take the arrays as arguments, so nothing is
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

import numbers
from dataclasses import dataclass

import numpy as np

from .potential import P_I_BONDED_DIFF, pair_table

__all__ = ["SpeciesTables", "check_constraints"]


def _frozen(a, dtype) -> np.ndarray:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


def _int_matrix(where: str, value, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(value)
    if a.shape != shape:
        raise ValueError(f"{where}: expected shape {shape}, found {a.shape}")
    if a.size and not (np.issubdtype(a.dtype, np.integer) or (
            np.issubdtype(a.dtype, np.floating) and np.all(np.isfinite(a))
            and np.all(a == np.round(a)))):
        raise ValueError(f"{where}: expected integers, found {a.tolist()!r}")
    if a.dtype == object:
        if not all(isinstance(x, numbers.Integral) and not isinstance(x, bool)
                   for x in a.ravel()):
            raise ValueError(f"{where}: expected integers, found {a.tolist()!r}")
    return a.astype(np.int64)


def check_constraints(orbitals, bound, n_species: int, max_bond: int
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``(orbitals (S, S), bound (S,))`` int64 arrays.

    Every capacity must lie in ``[0, max_bond]`` (the bond-slot width the state was built with:
    a larger one would not fit the bond lists) and every bound must be ``>= 1``. Nothing else is
    required: a species left with no usable partner simply never bonds, and a bound above the
    usable capacity simply never saturates (the rule handles both).
    """
    S, M = int(n_species), int(max_bond)
    orb = _int_matrix("orbitals", orbitals, (S, S))
    bnd = _int_matrix("bound", bound, (S,))
    if orb.size and (orb.min() < 0 or orb.max() > M):
        raise ValueError(
            f"orbitals: expected capacities in [0, {M}] (max_bond, the bond-slot width), "
            f"found {orb.tolist()}; lower them, or build the simulator with a config whose "
            f"max_bond is at least {int(orb.max())}")
    if bnd.size and bnd.min() < 1:
        raise ValueError(f"bound: expected total capacities >= 1, found {bnd.tolist()}")
    return orb, bnd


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
        orb, bnd = check_constraints([s.orbitals for s in sp], [s.bound for s in sp],
                                     config.n_species, config.max_bond)
        return cls(orbitals=_frozen(orb, np.int64), bound=_frozen(bnd, np.int64),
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

    def with_constraints(self, orbitals=None, bound=None) -> SpeciesTables:
        """A copy with new bond constraints (validated by :func:`check_constraints`); the
        others (masses, charges, precedence, interaction strengths) are kept."""
        orb, bnd = check_constraints(self.orbitals if orbitals is None else orbitals,
                                     self.bound if bound is None else bound, self.n_species,
                                     self.max_bond)
        return SpeciesTables(orbitals=_frozen(orb, np.int64), bound=_frozen(bnd, np.int64),
                             mass=self.mass, charge=self.charge, precedence=self.precedence,
                             pair=self.pair, anchor=self.anchor, max_bond=self.max_bond)

    def constraints(self) -> tuple[np.ndarray, np.ndarray]:
        """``(orbitals, bound)`` in force (read-only views)."""
        return self.orbitals, self.bound
