"""Adding and removing robots: pure functions of (state, config) -> (state, config).

A swarm's size n is fixed inside a :class:`~swarm_chem_env.simulator.Simulator`, so a robot is
added or removed by building a new :class:`~swarm_chem_env.state.SwarmState` and a config whose
species counts match it (:meth:`SwarmConfig.with_counts`); the caller builds a new simulator from
the two and re-applies the bond constraints in force (:meth:`App._replace_swarm
<swarm_chem_env.play.app.App>` does).

* :func:`add_robot` appends robot n (at rest, no bonds, not saturated, an anchor if its species
  is one) at ``xy``. Ids 0..n-1 are unchanged, so every bond list stays valid.
* :func:`remove_robot` drops robot i: its row goes, every bond to it is dropped from its
  partners' lists (which are compacted, order kept), ids above i move down by one, and a partner
  that lost a bond is no longer saturated.

When the number of anchors changes, the config's ``anchor_positions`` (if it has them) become the
anchors' current positions and scheduled moves of anchors that no longer exist are dropped, so
the config stays valid (it has one position per anchor).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._checks import check_int
from ..configs import ConfigError, SwarmConfig
from ..state import SwarmState

__all__ = ["add_robot", "remove_robot", "species_index"]


def species_index(config: SwarmConfig, species) -> int:
    """The type index of ``species`` (an index or a species name) in ``config``."""
    names = config.species_names
    if isinstance(species, str):
        if species not in names:
            raise ValueError(f"species {species!r}: expected one of {list(names)}")
        return names.index(species)
    if isinstance(species, bool) or not isinstance(species, (int, np.integer)):
        raise ValueError(f"species: expected a type index or a name, found {species!r}")
    if not 0 <= int(species) < len(names):
        raise ValueError(f"species: expected a type index in [0, {len(names)}), found {species}")
    return int(species)


def _recount(config: SwarmConfig, state: SwarmState) -> SwarmConfig:
    """``config`` with the species counts (and anchor places) of ``state``."""
    counts = np.bincount(state.species, minlength=config.n_species)
    by_name = {s.name: int(c) for s, c in zip(config.species, counts, strict=True)}
    n_anchor_old = sum(s.count for s in config.species if s.anchor)
    n_anchor = int(np.count_nonzero(state.anchor))
    if n_anchor == n_anchor_old:
        return config.with_counts(**by_name)
    species = tuple(dataclasses.replace(s, count=by_name[s.name]) for s in config.species)
    positions = config.anchor_positions
    if positions:
        positions = tuple((float(x), float(y)) for x, y in state.positions[state.anchor])
    schedule = tuple(m for m in config.anchor_schedule if m.anchor < n_anchor)
    return dataclasses.replace(config, species=species, anchor_positions=positions,
                               anchor_schedule=schedule)


def add_robot(state: SwarmState, config: SwarmConfig, species, xy) -> tuple[SwarmState,
                                                                              SwarmConfig]:
    """``(new_state, new_config)`` with a robot of ``species`` (index or name) added at ``xy``.

    The new robot has id n (appended), velocity 0, heading 0, no bonds, is not saturated, and
    is an anchor iff its species is. Raises ``ValueError`` (a :class:`ConfigError` when the new
    counts make the config invalid) and leaves the inputs untouched.
    """
    k = species_index(config, species)
    p = np.asarray(xy, np.float64)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ValueError(f"xy: expected a finite (x, y) position in metres, found {xy!r}")
    n, S, M = state.bonds.shape
    st = SwarmState(
        positions=np.concatenate([state.positions, p[None]]),
        velocities=np.concatenate([state.velocities, np.zeros((1, 2))]),
        species=np.concatenate([state.species, np.array([k], np.int32)]).astype(np.int32),
        bonds=np.concatenate([state.bonds, np.full((1, S, M), -1, np.int32)]).astype(np.int32),
        bond_counts=np.concatenate([state.bond_counts, np.zeros((1, S), np.int32)]).astype(
            np.int32),
        bounded=np.concatenate([state.bounded, [False]]).astype(bool),
        anchor=np.concatenate([state.anchor, [bool(config.species[k].anchor)]]).astype(bool),
        step=state.step, seed=state.seed,
        heading=np.concatenate([np.asarray(state.heading, np.float64), [0.0]]))
    return st, _recount(config, st)


def remove_robot(state: SwarmState, config: SwarmConfig, i: int) -> tuple[SwarmState,
                                                                          SwarmConfig]:
    """``(new_state, new_config)`` without robot ``i``; ids above ``i`` move down by one.

    Bonds to ``i`` are dropped from every partner's lists (compacted in order, counts
    decremented) and a partner that lost a bond is marked unsaturated. Raises ``ValueError``
    (a :class:`ConfigError` if the swarm would be empty or invalid) and leaves the inputs
    untouched.
    """
    n, S, M = state.bonds.shape
    i = check_int("robot: the id", i, min=0, max=n - 1)
    if n == 1:
        raise ConfigError("remove_robot: the swarm needs at least one robot")
    valid = np.arange(M)[None, None, :] < state.bond_counts[:, :, None]
    entries = np.where(valid, state.bonds, -1).astype(np.int64)
    drop = entries == i
    lost = drop.any(axis=(1, 2))
    entries[drop] = -1
    entries[entries > i] -= 1
    order = np.argsort(entries < 0, axis=2, kind="stable")  # valid entries first, order kept
    entries = np.take_along_axis(entries, order, axis=2)
    keep = np.arange(n) != i
    st = SwarmState(
        positions=state.positions[keep].copy(), velocities=state.velocities[keep].copy(),
        species=state.species[keep].astype(np.int32),
        bonds=entries[keep].astype(np.int32),
        bond_counts=(entries[keep] >= 0).sum(axis=2).astype(np.int32),
        bounded=(state.bounded & ~lost)[keep].copy(), anchor=state.anchor[keep].copy(),
        step=state.step, seed=state.seed,
        heading=np.asarray(state.heading, np.float64)[keep].copy())
    return st, _recount(config, st)
