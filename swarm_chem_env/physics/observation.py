"""What a robot senses: the local observation vector shared by the env, the policy and the core.

One float32 row per robot, laid out by :class:`ObsLayout` (S species types, K neighbour slots,
D = ``world.dim``, 2 or 3; the 2-D row is the 3-D row without its z entries):

=====================  ===============  ======================================================
slice                  size (2-D, 3-D)  content
=====================  ===============  ======================================================
``own_velocity``       D (2, 3)         own velocity v_i (m/s)
``own_type``           S                own species, one-hot
``bonds_used``         S                own bonds held per partner type (new partition)
``bonds_free``         S                own free slots per partner type, O_i[k] − used[k]
``own_saturated``      1                1 if own partition is full (|B_i| = B_i^max)
``walls``              F (square: 4D,   the arena's wall features (:mod:`.arena`); square
                       8 or 12)         (2-D) / cube (3-D): ``wall_offset`` (2D) signed
                                        offsets to the walls x=−W, x=+W, y=−W, y=+W
                                        (3-D: then z=−W, z=+W; 0 where beyond
                                        ``wall_range``), ``wall_mask`` (2D) 1 where that wall
                                        is within ``wall_range``
neighbour slot s       3 + 2D + S each  [mask, Δq (D: Δx, Δy[, Δz]), Δv (D: Δvx, Δvy[,
(s = 0..K−1)           (7 + S, 9 + S)   Δvz]), type one-hot (S), in my partition, saturated]
                                        for the s-th nearest neighbour within λ (Δ =
                                        neighbour − own); zeros past the last neighbour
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
def own_size(S, D=2):
    """Length of the own block (velocity (D), type, bonds used, bonds free, saturated), which
    is also the base of the wall features; the saturated flag is its last entry."""
    return D + 1 + 3 * S


@numba.njit(cache=True, inline="always")
def nbr_stride(S, D=2):
    """Length of one neighbour slot: mask, Δq (D), Δv (D), type one-hot (S), in my partition,
    saturated."""
    return 3 + 2 * D + S


@numba.njit(cache=True, inline="always")
def row_size(S, n_wall, k_slots, D=2):
    """Length of a row with ``n_wall`` wall features and ``k_slots`` neighbour slots."""
    return own_size(S, D) + n_wall + k_slots * nbr_stride(S, D)


# the 3-D slot's fields from its base b (the 2-D ones are NBR_* above): b + 1..3 Δq, b + 4..6
# Δv, then the type one-hot, "in my partition", saturated
NBR3_DX, NBR3_DY, NBR3_DZ, NBR3_DVX, NBR3_DVY, NBR3_DVZ, NBR3_TYPE = range(1, 8)
OWN3_TYPE = 3  # row[0:3] own velocity, row[3:3 + S] own type one-hot


@dataclass(frozen=True)
class ObsLayout:
    """Offsets of every field in an observation row (see the module docstring); ``dim`` is
    the space's dimension (2 or 3: velocities and neighbour offsets have ``dim`` entries)."""

    n_species: int
    k_neighbours: int
    n_wall: int = SQUARE_FEATURES  # the arena's wall features
    dim: int = 2

    @property
    def own_size(self) -> int:
        return own_size.py_func(self.n_species, self.dim)

    @property
    def wall_base(self) -> int:
        return self.own_size

    @property
    def nbr_base(self) -> int:
        return self.own_size + self.n_wall

    @property
    def nbr_stride(self) -> int:
        return nbr_stride.py_func(self.n_species, self.dim)

    @property
    def size(self) -> int:
        return self.nbr_base + self.k_neighbours * self.nbr_stride

    def slices(self) -> dict[str, slice]:
        S, D = self.n_species, self.dim
        w = self.wall_base
        return {
            "own_velocity": slice(0, D),
            "own_type": slice(D, D + S),
            "bonds_used": slice(D + S, D + 2 * S),
            "bonds_free": slice(D + 2 * S, D + 3 * S),
            "own_saturated": slice(D + 3 * S, D + 1 + 3 * S),
            "walls": slice(w, self.nbr_base),
            "wall_offset": slice(w, w + 2 * D),
            "wall_mask": slice(w + 2 * D, w + 4 * D),
            "neighbours": slice(self.nbr_base, self.size),
        }

    def slot_slices(self) -> dict[str, slice]:
        """The fields of one neighbour slot (offsets within the slot)."""
        S, D = self.n_species, self.dim
        t = 1 + 2 * D
        return {"mask": slice(0, 1), "offset": slice(1, 1 + D), "velocity": slice(1 + D, t),
                "type": slice(t, t + S), "in_partition": slice(t + S, t + S + 1),
                "saturated": slice(t + S + 1, t + S + 2)}

    def neighbours(self, obs: np.ndarray) -> np.ndarray:
        """View of the neighbour block as ``(..., K, 3 + 2·dim + S)``."""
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
    D = pos.shape[1]
    S = orbitals.shape[0]
    own = own_size(S, D)
    nb = own + n_wall
    stride = nbr_stride(S, D)
    t0 = 1 + 2 * D  # a slot's type one-hot
    three = D == 3
    out[:, :] = 0.0
    for i in range(n):
        ti = species[i]
        out[i, 0] = vel[i, 0]
        out[i, 1] = vel[i, 1]
        if three:
            out[i, 2] = vel[i, 2]
        out[i, D + ti] = 1.0
        for k in range(S):
            out[i, D + S + k] = counts[i, k]
            out[i, D + 2 * S + k] = orbitals[ti, k] - counts[i, k]
        out[i, own - 1] = 1.0 if bounded_new[i] else 0.0
        wall_features(arena_kind, arena_params, pos[i], out[i], own)
        m = min(nbr_start[i + 1] - nbr_start[i], k_slots)
        for s in range(m):
            j = nbr_index[nbr_start[i] + s]
            tj = species[j]
            b = nb + s * stride
            out[i, b + NBR_MASK] = 1.0
            out[i, b + NBR_DX] = pos[j, 0] - pos[i, 0]
            out[i, b + NBR_DY] = pos[j, 1] - pos[i, 1]
            if three:  # the 3-D slot: Δz after Δy, the velocities shifted by one
                out[i, b + NBR3_DZ] = pos[j, 2] - pos[i, 2]
            out[i, b + 1 + D] = vel[j, 0] - vel[i, 0]
            out[i, b + 2 + D] = vel[j, 1] - vel[i, 1]
            if three:
                out[i, b + NBR3_DVZ] = vel[j, 2] - vel[i, 2]
            out[i, b + t0 + tj] = 1.0
            inpart = 0.0
            for y in range(counts[i, tj]):
                if bonds[i, tj, y] == j:
                    inpart = 1.0
            out[i, b + t0 + S] = inpart
            out[i, b + t0 + S + 1] = 1.0 if bounded_prev[j] else 0.0
    return out
