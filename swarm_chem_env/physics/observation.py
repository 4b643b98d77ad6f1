"""What a robot senses: the local observation vector shared by the env, the policy and the core.

One float32 row per robot, laid out by :class:`ObsLayout` (S species types, K neighbour slots):

=====================  ===============  ======================================================
slice                  size             content
=====================  ===============  ======================================================
``own_velocity``       2                own velocity v_i (m/s)
``own_type``           S                own species, one-hot
``bonds_used``         S                own bonds held per partner type (new partition)
``bonds_free``         S                own free slots per partner type, O_i[k] − used[k]
``own_saturated``      1                1 if own partition is full (|B_i| = B_i^max)
``walls``              F (square: 8)    the arena's wall features (:mod:`.arena`); square:
                                        ``wall_offset`` (4) signed offsets to the walls
                                        x=−W, x=+W, y=−W, y=+W (0 where beyond
                                        ``wall_range``), ``wall_mask`` (4) 1 where that wall
                                        is within ``wall_range``
neighbour slot s       7 + S each       [mask, Δx, Δy, Δvx, Δvy, type one-hot (S),
(s = 0..K−1)                            in my partition, saturated] for the s-th nearest
                                        neighbour within λ (Δ = neighbour − own); zeros past
                                        the last neighbour
=====================  ===============  ======================================================

"saturated" for a neighbour is the flag it broadcast with its previous partition — the same
snapshot the bond rule reads (spec §2.2). Neighbours beyond the K nearest are not observed.

The built-in controller of :class:`~swarm_chem_env.simulator.Simulator` consumes these very rows
(with K = the largest neighbourhood of the step), so a policy that sees them can reproduce it bit
for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .arena import SQUARE_FEATURES, wall_features, wall_range

__all__ = ["ObsLayout", "build_observations", "wall_range", "own_size", "nbr_stride",
           "row_size"]

# ---- the row's offsets, declared once: ObsLayout, build_observations, the sampler and
# step.advance read them (S species types; a neighbour slot's fields from its base b) -----------
OWN_TYPE = 2  # row[0:2] own velocity, row[OWN_TYPE:OWN_TYPE + S] own type one-hot
NBR_MASK, NBR_DX, NBR_DY, NBR_DVX, NBR_DVY, NBR_TYPE = range(6)  # b + these; the type one-hot
# is b + NBR_TYPE .. + S, then b + NBR_TYPE + S "in my partition", b + NBR_TYPE + S + 1 saturated
NBR_FEATURES_BASE = 7  # mask, dx, dy, dvx, dvy, in_partition, saturated (+ S one-hot)


@numba.njit(cache=True, inline="always")
def own_size(S):
    """Length of the own block (velocity, type, bonds used, bonds free, saturated), which is
    also the base of the wall features; the saturated flag is its last entry."""
    return 3 + 3 * S


@numba.njit(cache=True, inline="always")
def nbr_stride(S):
    """Length of one neighbour slot."""
    return NBR_FEATURES_BASE + S


@numba.njit(cache=True, inline="always")
def row_size(S, n_wall, k_slots):
    """Length of a row with ``n_wall`` wall features and ``k_slots`` neighbour slots."""
    return own_size(S) + n_wall + k_slots * nbr_stride(S)


@dataclass(frozen=True)
class ObsLayout:
    """Offsets of every field in an observation row (see the module docstring)."""

    n_species: int
    k_neighbours: int
    n_wall: int = SQUARE_FEATURES  # the arena's wall features

    @property
    def own_size(self) -> int:
        return own_size.py_func(self.n_species)

    @property
    def wall_base(self) -> int:
        return self.own_size

    @property
    def nbr_base(self) -> int:
        return self.own_size + self.n_wall

    @property
    def nbr_stride(self) -> int:
        return nbr_stride.py_func(self.n_species)

    @property
    def size(self) -> int:
        return self.nbr_base + self.k_neighbours * self.nbr_stride

    def slices(self) -> dict[str, slice]:
        S = self.n_species
        return {
            "own_velocity": slice(0, 2),
            "own_type": slice(2, 2 + S),
            "bonds_used": slice(2 + S, 2 + 2 * S),
            "bonds_free": slice(2 + 2 * S, 2 + 3 * S),
            "own_saturated": slice(2 + 3 * S, 3 + 3 * S),
            "walls": slice(self.wall_base, self.nbr_base),
            "wall_offset": slice(self.wall_base, self.wall_base + 4),
            "wall_mask": slice(self.wall_base + 4, self.wall_base + 8),
            "neighbours": slice(self.nbr_base, self.size),
        }

    def neighbours(self, obs: np.ndarray) -> np.ndarray:
        """View of the neighbour block as ``(..., K, 7 + S)``."""
        return obs[..., self.nbr_base:self.size].reshape(
            obs.shape[:-1] + (self.k_neighbours, self.nbr_stride))


@numba.njit(cache=True)
def build_observations(state, orbitals, part, sensed, walls, out):
    """Fill ``out`` (n, layout.size) float32 with every robot's observation row.

    ``state`` (:data:`.records.StepState`): positions, velocities, species and the previous
    step's saturated flags (what the neighbours broadcast); ``orbitals`` (S, S); ``part``
    (:data:`.records.Partition`): the new partition; ``sensed`` (:data:`.records.Sensed`):
    the neighbour lists and the K slots to fill; ``walls`` (:data:`.records.Walls`)."""
    pos, vel, species, bounded_prev = state.pos, state.vel, state.species, state.bounded
    bonds, counts, bounded_new = part.bonds, part.counts, part.bounded
    nbr_start, nbr_index, k_slots = sensed.start, sensed.index, sensed.k_slots
    arena_kind, arena_params, n_wall = walls.kind, walls.params, walls.n_wall
    n = pos.shape[0]
    S = orbitals.shape[0]
    nb = own_size(S) + n_wall
    stride = nbr_stride(S)
    out[:, :] = 0.0
    for i in range(n):
        ti = species[i]
        out[i, 0] = vel[i, 0]
        out[i, 1] = vel[i, 1]
        out[i, OWN_TYPE + ti] = 1.0
        for k in range(S):
            out[i, 2 + S + k] = counts[i, k]
            out[i, 2 + 2 * S + k] = orbitals[ti, k] - counts[i, k]
        out[i, own_size(S) - 1] = 1.0 if bounded_new[i] else 0.0
        wall_features(arena_kind, arena_params, pos[i, 0], pos[i, 1], out[i], own_size(S))
        m = min(nbr_start[i + 1] - nbr_start[i], k_slots)
        for s in range(m):
            j = nbr_index[nbr_start[i] + s]
            tj = species[j]
            b = nb + s * stride
            out[i, b + NBR_MASK] = 1.0
            out[i, b + NBR_DX] = pos[j, 0] - pos[i, 0]
            out[i, b + NBR_DY] = pos[j, 1] - pos[i, 1]
            out[i, b + NBR_DVX] = vel[j, 0] - vel[i, 0]
            out[i, b + NBR_DVY] = vel[j, 1] - vel[i, 1]
            out[i, b + NBR_TYPE + tj] = 1.0
            inpart = 0.0
            for y in range(counts[i, tj]):
                if bonds[i, tj, y] == j:
                    inpart = 1.0
            out[i, b + NBR_TYPE + S] = inpart
            out[i, b + NBR_TYPE + S + 1] = 1.0 if bounded_prev[j] else 0.0
    return out
