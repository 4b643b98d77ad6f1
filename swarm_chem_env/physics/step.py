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
from .observation import build_observations
from .sampler import F_DT, F_VMAX, I_ARENA, I_NWALL, I_VBOUND, gibbs_velocities

__all__ = ["advance", "integrate"]


@numba.njit(cache=True)
def advance(pos, vel, heading, species, bonds, counts, bounded, anchor, bound_r, orbitals,
            bound_t, prec, step, seed, lam, arena_params, kinds, kparams, fparams, iparams, mass,
            pair, ids):
    """One iteration in place on pos/vel/heading; returns (bonds, counts, bounded, metrics
    triple)."""
    n = pos.shape[0]
    S = orbitals.shape[0]
    start, index, _ = neighbour_lists(pos, lam)
    start, index = visible_neighbours(iparams[I_ARENA], arena_params, pos, start, index)
    nb, nc, nbd = bond_partition_kernel(species, orbitals, bound_t, prec, bonds, counts, start,
                                        index)
    kmax = 0
    for i in range(n):
        kmax = max(kmax, start[i + 1] - start[i])
    n_wall = iparams[I_NWALL]
    obs = np.empty((n, 3 + 3 * S + n_wall + kmax * (7 + S)), np.float32)
    build_observations(pos, vel, species, orbitals, nb, nc, nbd, bounded, start, index, kmax,
                       iparams[I_ARENA], arena_params, n_wall, obs)
    v = gibbs_velocities(obs, ids, step, seed, fparams, iparams, mass, pair, arena_params)
    # the controller's velocities are already within the bound (sat is exact and idempotent)
    integrate(kinds, kparams, pos, vel, heading, v, anchor, fparams[F_DT], fparams[F_VMAX],
              iparams[I_VBOUND] == 1)
    ve, rb, mo = swarm_metrics_kernel(vel, nb, nc, nbd, bound_r)
    return nb, nc, nbd, ve, rb, mo


@numba.njit(cache=True)
def integrate(kinds, kparams, pos, vel, heading, v, anchor, dt, vmax, l2):
    """Externally commanded velocities ``v`` (n, 2) moved in place on pos/vel/heading by the
    robots' kinematics (:func:`.kinematics.move`; anchors keep theirs)."""
    move(kinds, kparams, pos, vel, heading, v, anchor, dt, vmax, l2)
