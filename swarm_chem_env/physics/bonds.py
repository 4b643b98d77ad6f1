"""The bond partition (Octet rule), exactly as the authors' ``updateBinding`` (spec §2.3).

Each robot i rebuilds its bond lists every step from what it senses: its neighbours within λ in
increasing distance, each with the partition that neighbour held at the *previous* step. For
each neighbour j:

* *room*: j still has a free slot for i's type, |P_j[t_i]| < O_j[t_i], and j's bonds of types
  of higher precedence than t_i plus its t_i-bonds are below B_j^max (lower-precedence bonds do
  not count: they could be displaced);
* *connected*: i is already in j's previous partition (existing bonds persist);
* *cycle*: some robot in j's partition is already one of i's candidates (no triangles).

j becomes a candidate iff (room or connected) and not cycle. The candidates are then trimmed in
precedence order (highest type index first by default; by charge with
``precedence="charge"``), each type keeping at most min(O_i[k], B_i^max − bonds so far) of its
nearest candidates. i is *saturated* (``bounded``) iff it ends with B_i^max bonds.

Bonds are directed: i's list and j's list are computed independently, so in transients i may list
j while j does not list i. :func:`update_bonds` is the public entry point; the simulator calls
the compiled :func:`bond_partition_kernel` directly.
"""

from __future__ import annotations

import numba
import numpy as np

from .neighbours import neighbour_lists

__all__ = ["update_bonds", "bond_partition_kernel", "empty_bonds"]


@numba.njit(cache=True)
def bond_partition_kernel(species, orbitals, bound, prec_order, prev_bonds, prev_counts,
                          nbr_start, nbr_index):
    """New ``(bonds, counts, bounded)`` for every robot; neighbour lists must be sorted.

    species (n,) · orbitals (S, S) [type, partner type] · bound (S,) · prec_order (S,) partner
    types from highest to lowest precedence · prev_bonds (n, S, M) · prev_counts (n, S).
    """
    n = species.shape[0]
    S = orbitals.shape[0]
    M = prev_bonds.shape[2]
    rank = np.empty(S, np.int64)
    for r in range(S):
        rank[prec_order[r]] = r
    bonds = np.full((n, S, M), -1, np.int32)
    counts = np.zeros((n, S), np.int32)
    bounded = np.zeros(n, np.bool_)
    mark = np.full(n, -1, np.int64)  # mark[j] == i  <=>  j is among i's candidates
    max_nb = 0
    for i in range(n):
        max_nb = max(max_nb, nbr_start[i + 1] - nbr_start[i])
    cand = np.empty((S, max(max_nb, 1)), np.int64)
    ncand = np.zeros(S, np.int64)
    for i in range(n):
        ti = species[i]
        ncand[:] = 0
        for s in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_index[s]
            tj = species[j]
            # room: j's t_i-list plus its lists of higher precedence than t_i
            used = prev_counts[j, ti]
            room = used < orbitals[tj, ti]
            higher = 0
            for k in range(S):
                if rank[k] < rank[ti]:
                    higher += prev_counts[j, k]
            room = room and (used + higher < bound[tj])
            connected = False
            cycle = False
            for k in range(S):
                for y in range(prev_counts[j, k]):
                    b = prev_bonds[j, k, y]
                    if b == i:
                        connected = True
                    elif mark[b] == i:
                        cycle = True
            if (room or connected) and not cycle:
                cand[tj, ncand[tj]] = j
                ncand[tj] += 1
                mark[j] = i
        total = 0
        for r in range(S):
            k = prec_order[r]
            take = min(ncand[k], orbitals[ti, k], bound[ti] - total)
            for y in range(take):
                bonds[i, k, y] = cand[k, y]
            counts[i, k] = take
            total += take
        bounded[i] = total == bound[ti]
    return bonds, counts, bounded


def empty_bonds(n: int, n_species: int, max_orbital: int):
    """Empty bond lists ``(bonds (n, S, M) = -1, counts (n, S) = 0)``."""
    return (np.full((n, n_species, max_orbital), -1, np.int32),
            np.zeros((n, n_species), np.int32))


def update_bonds(positions, species, prev_bonds, prev_counts, config):
    """One step of the bond rule for every robot, in isolation.

    Parameters
    ----------
    positions : (n, 2) float array, metres — the positions robots sense each other at.
    species : (n,) int array of type indices into ``config.species``.
    prev_bonds : (n, S, M) int array — every robot's previous bond lists per partner type, in
        order, padded with -1 (M ≥ the largest orbital capacity).
    prev_counts : (n, S) int array — the number of valid entries of each list.
    config : :class:`~swarm_chem_env.configs.SwarmConfig` (orbitals, bounds, λ, precedence).

    Returns
    -------
    (bonds, counts, bounded) : the new lists (n, S, M) int32, counts (n, S) int32 and the
    saturation flags (n,) bool.
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    n = pos.shape[0] if pos.ndim == 2 else -1
    S = config.n_species
    if pos.ndim != 2 or pos.shape[1] not in (2, 3) or n < 1:
        raise ValueError(f"update_bonds: positions must have shape (n, 2) or (n, 3), found "
                         f"{pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("update_bonds: positions contain NaN or inf")
    sp = np.asarray(species)
    if sp.shape != (n,) or not np.issubdtype(sp.dtype, np.integer):
        raise ValueError(f"update_bonds: species must be ({n},) integers, found {sp.shape} "
                         f"{sp.dtype}")
    if sp.min() < 0 or sp.max() >= S:
        raise ValueError(f"update_bonds: species must be type indices in [0, {S}), found "
                         f"[{sp.min()}, {sp.max()}]")
    pb = np.asarray(prev_bonds)
    pc = np.asarray(prev_counts)
    if pb.ndim != 3 or pb.shape[:2] != (n, S) or pb.shape[2] < config.max_orbital:
        raise ValueError(f"update_bonds: prev_bonds must have shape ({n}, {S}, M>="
                         f"{config.max_orbital}), found {pb.shape}")
    if pc.shape != (n, S):
        raise ValueError(f"update_bonds: prev_counts must have shape ({n}, {S}), found {pc.shape}")
    if pc.min() < 0 or pc.max() > pb.shape[2]:
        raise ValueError(f"update_bonds: prev_counts must lie in [0, {pb.shape[2]}]")
    valid = np.arange(pb.shape[2])[None, None, :] < pc[:, :, None]
    if np.any(valid & ((pb < 0) | (pb >= n))):
        raise ValueError(f"update_bonds: prev_bonds entries within counts must be robot ids in "
                         f"[0, {n})")
    orb = np.array([s.orbitals for s in config.species], dtype=np.int64)
    bound = np.array([s.bound for s in config.species], dtype=np.int64)
    prec = np.array(config.precedence_order, dtype=np.int64)
    start, index, _ = neighbour_lists(pos, float(config.world.sensing))
    bonds, counts, bounded = bond_partition_kernel(
        sp.astype(np.int64), orb, bound, prec, np.ascontiguousarray(pb, dtype=np.int32),
        np.ascontiguousarray(pc, dtype=np.int32), start, index)
    M = pb.shape[2]
    return bonds[:, :, :M], counts, bounded
