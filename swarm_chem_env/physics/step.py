"""One whole iteration of the built-in controller as a single compiled call (the fast path).

:meth:`Simulator.step` without velocities and :meth:`Simulator.run` use :func:`advance`; it runs
exactly the same kernels as the step-by-step path (sense → partition → observe → sample → move
→ metrics), only without returning to Python in between. :func:`integrate` is the move alone
(externally commanded velocities); the metrics are their own call
(:func:`swarm_chem_env.metrics.swarm_metrics_kernel`).
"""

from __future__ import annotations

import numba
import numpy as np

from ..metrics import swarm_metrics_kernel
from .arena import visible_neighbours
from .bonds import bond_partition_kernel
from .kinematics import move
from .neighbours import neighbour_lists
from .observation import build_observations, row_size
from .sampler import controller_record, gibbs_velocities

__all__ = ["advance", "advance_many", "advance_batch", "integrate"]


@numba.njit(cache=True)
def advance(pos, vel, heading, species, bonds, counts, bounded, anchor, bound_r, orbitals,
            bound_t, prec, step, seed, lam, arena_params, kinds, kparams, fparams, iparams, mass,
            pair, ids):
    """One iteration in place on pos/vel/heading; returns (bonds, counts, bounded, metrics
    triple)."""
    c = controller_record(fparams, iparams)
    n = pos.shape[0]
    S = orbitals.shape[0]
    start, index, _ = neighbour_lists(pos, lam)
    start, index = visible_neighbours(c.arena, arena_params, pos, start, index)
    nb, nc, nbd = bond_partition_kernel(species, orbitals, bound_t, prec, bonds, counts, start,
                                        index)
    kmax = 0
    for i in range(n):
        kmax = max(kmax, start[i + 1] - start[i])
    obs = np.empty((n, row_size(S, c.n_wall, kmax)), np.float32)
    build_observations(pos, vel, species, orbitals, nb, nc, nbd, bounded, start, index, kmax,
                       c.arena, arena_params, c.n_wall, obs)
    v = gibbs_velocities(obs, ids, step, seed, fparams, iparams, mass, pair, arena_params)
    # the controller's velocities are already within the bound (sat is exact and idempotent)
    integrate(kinds, kparams, pos, vel, heading, v, anchor, c.dt, c.vmax, c.l2)
    ve, rb, mo = swarm_metrics_kernel(vel, nb, nc, nbd, bound_r)
    return nb, nc, nbd, ve, rb, mo


@numba.njit(cache=True)
def integrate(kinds, kparams, pos, vel, heading, v, anchor, dt, vmax, l2):
    """Externally commanded velocities ``v`` (n, 2) moved in place on pos/vel/heading by the
    robots' kinematics (:func:`.kinematics.move`; anchors keep theirs)."""
    move(kinds, kparams, pos, vel, heading, v, anchor, dt, vmax, l2)


@numba.njit(cache=True)
def advance_many(n_steps, pos, vel, heading, species, bonds, counts, bounded, anchor, bound_r,
                 orbitals, bound_t, prec, step, seed, lam, arena_params, kinds, kparams, fparams,
                 iparams, mass, pair, ids, out):
    """``n_steps`` iterations of :func:`advance` in one call, from iteration ``step``; row t of
    ``out`` (n_steps, 4) float64 gets (iteration, velocity error, remaining bonds, molecules).
    Returns the final (bonds, counts, bounded); pos/vel/heading change in place. Bit-identical
    to calling :func:`advance` n_steps times."""
    for t in range(n_steps):
        bonds, counts, bounded, ve, rb, mo = advance(
            pos, vel, heading, species, bonds, counts, bounded, anchor, bound_r, orbitals,
            bound_t, prec, step + t, seed, lam, arena_params, kinds, kparams, fparams, iparams,
            mass, pair, ids)
        out[t, 0] = step + t
        out[t, 1] = ve
        out[t, 2] = rb
        out[t, 3] = mo
    return bonds, counts, bounded


@numba.njit(cache=True)
def advance_batch(n_steps, active, pos, vel, heading, species, bonds, counts, bounded, anchor,
                  bound_r, orbitals, bound_t, prec, steps, seeds, lam, arena_params, kinds,
                  kparams, fparams, iparams, mass, pair, ids, out):
    """B independent swarms of one config, each ``n_steps`` iterations of :func:`advance_many`,
    in one call. Per swarm b (leading axis of every per-swarm array): pos (B, n, 2), vel,
    heading (B, n), bonds (B, n, S, M), counts (B, n, S), bounded (B, n), bound_r (B, n),
    orbitals (B, S, S), bound_t (B, S), steps (B,) int64, seeds (B,) uint64, out (B, n_steps, 4);
    shared: species, anchor, kinds, ids and the parameter tables. Swarms with ``active[b]``
    false are left as they are. Everything changes in place (steps[b] += n_steps); swarm b's
    result is bit-identical to running it alone."""
    for b in range(pos.shape[0]):
        if not active[b]:
            continue
        nb, nc, nbd = advance_many(
            n_steps, pos[b], vel[b], heading[b], species, bonds[b], counts[b], bounded[b],
            anchor, bound_r[b], orbitals[b], bound_t[b], prec, steps[b], seeds[b], lam,
            arena_params, kinds, kparams, fparams, iparams, mass, pair, ids, out[b])
        bonds[b] = nb
        counts[b] = nc
        bounded[b] = nbd
        steps[b] += n_steps

