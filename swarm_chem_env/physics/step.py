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
from .records import (
    Motion,
    Partition,
    Sampler,
    Sensed,
    StepArena,
    StepControl,
    StepState,
    StepTables,
    Walls,
)
from .sampler import controller_record, gibbs_velocities

__all__ = ["Motion", "StepArena", "StepControl", "StepState", "StepTables", "advance",
           "advance_batch", "advance_many", "integrate"]


@numba.njit(cache=True)
def advance(state, tables, control, arena, step):
    """One iteration (iteration ``step``) in place on the state's pos/vel/heading; returns
    (the state with the new bond lists, velocity error, remaining bonds, molecules)."""
    pos, vel, heading, species = state.pos, state.vel, state.heading, state.species
    orbitals, ap = tables.orbitals, arena.params
    c = controller_record(control.fparams, control.iparams)
    n = pos.shape[0]
    S = orbitals.shape[0]
    start, index, _ = neighbour_lists(pos, control.lam)
    start, index = visible_neighbours(c.arena, ap, pos, start, index)
    nb, nc, nbd = bond_partition_kernel(species, orbitals, tables.bound_t, tables.prec,
                                        state.bonds, state.counts, start, index)
    kmax = 0
    for i in range(n):
        kmax = max(kmax, start[i + 1] - start[i])
    obs = np.empty((n, row_size(S, c.n_wall, kmax, pos.shape[1])), np.float32)
    build_observations(state, orbitals, Partition(nb, nc, nbd), Sensed(start, index, kmax),
                       Walls(c.arena, ap, c.n_wall), obs)
    v = gibbs_velocities(obs, control.ids, step, control.seed,
                         Sampler(control.fparams, control.iparams, tables.mass, tables.pair, ap))
    # the controller's velocities are already within the bound (sat is exact and idempotent)
    integrate(state, arena, v, Motion(c.dt, c.vmax, c.l2))
    ve, rb, mo = swarm_metrics_kernel(vel, nb, nc, nbd, tables.bound_r)
    return StepState(pos, vel, heading, species, state.anchor, nb, nc, nbd), ve, rb, mo


@numba.njit(cache=True)
def integrate(state, arena, v, motion):
    """Externally commanded velocities ``v`` (n, D) moved in place on the state's
    pos/vel/heading by the robots' kinematics (:func:`.kinematics.move`; anchors keep theirs;
    ``motion``: :data:`.records.Motion`)."""
    move(state, arena, v, motion)


@numba.njit(cache=True)
def advance_many(n_steps, state, tables, control, arena, step, out):
    """``n_steps`` iterations of :func:`advance` in one call, from iteration ``step``; row t of
    ``out`` (n_steps, 4) float64 gets (iteration, velocity error, remaining bonds, molecules).
    Returns the final state record (its bond lists); pos/vel/heading change in place.
    Bit-identical to calling :func:`advance` n_steps times."""
    for t in range(n_steps):
        state, ve, rb, mo = advance(state, tables, control, arena, step + t)
        out[t, 0] = step + t
        out[t, 1] = ve
        out[t, 2] = rb
        out[t, 3] = mo
    return state


@numba.njit(cache=True)
def advance_batch(n_steps, active, state, tables, control, arena, steps, out):
    """B independent swarms of one config, each ``n_steps`` iterations of :func:`advance_many`,
    in one call. The records hold every swarm (leading axis b of every per-swarm array): state
    pos (B, n, D), vel, heading (B, n), bonds (B, n, S, M), counts (B, n, S), bounded (B, n);
    tables bound_r (B, n), orbitals (B, S, S), bound_t (B, S); control seed (B,) uint64; steps
    (B,) int64, out (B, n_steps, 4); shared: species, anchor, ids, the other tables and the
    arena. Swarms with ``active[b]`` false are left as they are. Everything changes in place
    (steps[b] += n_steps); swarm b's result is bit-identical to running it alone."""
    for b in range(state.pos.shape[0]):
        if not active[b]:
            continue
        one = advance_many(
            n_steps,
            StepState(state.pos[b], state.vel[b], state.heading[b], state.species, state.anchor,
                      state.bonds[b], state.counts[b], state.bounded[b]),
            StepTables(tables.bound_r[b], tables.orbitals[b], tables.bound_t[b], tables.prec,
                       tables.mass, tables.pair),
            StepControl(control.lam, control.fparams, control.iparams, control.ids,
                        control.seed[b]),
            arena, steps[b], out[b])
        state.bonds[b] = one.bonds
        state.counts[b] = one.counts
        state.bounded[b] = one.bounded
        steps[b] += n_steps
