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

__all__ = ["ObsLayout", "build_observations", "wall_range"]

NBR_FEATURES_BASE = 7  # mask, dx, dy, dvx, dvy, in_partition, saturated (+ S one-hot)


@dataclass(frozen=True)
class ObsLayout:
    """Offsets of every field in an observation row (see the module docstring)."""

    n_species: int
    k_neighbours: int
    n_wall: int = SQUARE_FEATURES  # the arena's wall features

    @property
    def own_size(self) -> int:
        return 3 + 3 * self.n_species

    @property
    def wall_base(self) -> int:
        return self.own_size

    @property
    def nbr_base(self) -> int:
        return self.own_size + self.n_wall

    @property
    def nbr_stride(self) -> int:
        return NBR_FEATURES_BASE + self.n_species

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
def build_observations(pos, vel, species, orbitals, bonds, counts, bounded_new, bounded_prev,
                       nbr_start, nbr_index, k_slots, arena_kind, arena_params, n_wall, out):
    """Fill ``out`` (n, layout.size) float32 with every robot's observation row."""
    n = pos.shape[0]
    S = orbitals.shape[0]
    nb = 3 + 3 * S + n_wall
    stride = 7 + S
    out[:, :] = 0.0
    for i in range(n):
        ti = species[i]
        out[i, 0] = vel[i, 0]
        out[i, 1] = vel[i, 1]
        out[i, 2 + ti] = 1.0
        for k in range(S):
            out[i, 2 + S + k] = counts[i, k]
            out[i, 2 + 2 * S + k] = orbitals[ti, k] - counts[i, k]
        out[i, 2 + 3 * S] = 1.0 if bounded_new[i] else 0.0
        wall_features(arena_kind, arena_params, pos[i, 0], pos[i, 1], out[i], 3 + 3 * S)
        m = min(nbr_start[i + 1] - nbr_start[i], k_slots)
        for s in range(m):
            j = nbr_index[nbr_start[i] + s]
            tj = species[j]
            b = nb + s * stride
            out[i, b] = 1.0
            out[i, b + 1] = pos[j, 0] - pos[i, 0]
            out[i, b + 2] = pos[j, 1] - pos[i, 1]
            out[i, b + 3] = vel[j, 0] - vel[i, 0]
            out[i, b + 4] = vel[j, 1] - vel[i, 1]
            out[i, b + 5 + tj] = 1.0
            inpart = 0.0
            for y in range(counts[i, tj]):
                if bonds[i, tj, y] == j:
                    inpart = 1.0
            out[i, b + 5 + S] = inpart
            out[i, b + 6 + S] = 1.0 if bounded_prev[j] else 0.0
    return out
