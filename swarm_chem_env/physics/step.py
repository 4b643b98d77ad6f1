"""One whole iteration of the built-in controller as a single compiled call (the fast path).

:meth:`Simulator.step` without velocities and :meth:`Simulator.run` use :func:`advance`; it runs
exactly the same kernels as the step-by-step path (sense → observe → Gibbs → integrate →
metrics), only without returning to Python in between.
"""

from __future__ import annotations

import numba
import numpy as np

from .bonds import bond_partition_kernel
from .sampler import F_DT, F_VMAX, I_VBOUND, _saturate, gibbs_velocities
from ..metrics import swarm_metrics_kernel
from .neighbours import neighbour_lists
from .observation import build_observations

__all__ = ["advance", "integrate"]


@numba.njit(cache=True)
def advance(pos, vel, species, bonds, counts, bounded, anchor, bound_r, orbitals, bound_t, prec,
            step, seed, lam, half_width, wall_rng, fparams, iparams, mass, charge, ids):
    """One iteration in place on pos/vel; returns (bonds, counts, bounded, metrics triple)."""
    n = pos.shape[0]
    S = orbitals.shape[0]
    start, index, _ = neighbour_lists(pos, lam)
    nb, nc, nbd = bond_partition_kernel(species, orbitals, bound_t, prec, bonds, counts, start,
                                        index)
    kmax = 0
    for i in range(n):
        kmax = max(kmax, start[i + 1] - start[i])
    obs = np.empty((n, 3 + 3 * S + 8 + kmax * (7 + S)), np.float32)
    build_observations(pos, vel, species, orbitals, nb, nc, nbd, bounded, start, index, kmax,
                       half_width, wall_rng, obs)
    v = gibbs_velocities(obs, ids, step, seed, S, fparams, iparams, mass, charge)
    # the controller's velocities are already within the bound (sat is exact and idempotent)
    ve, rb, mo = integrate(pos, vel, v, anchor, nb, nc, nbd, bound_r, fparams[F_DT],
                           fparams[F_VMAX], iparams[I_VBOUND] == 1)
    return nb, nc, nbd, ve, rb, mo


@numba.njit(cache=True)
def integrate(pos, vel, v, anchor, bonds, counts, bounded, bound_r, dt, vmax, l2):
    """Externally commanded velocities ``v`` (n, 2): the velocity bound sat(v, v_max) (the
    identity on commands inside it), Euler in place on pos/vel (anchors keep theirs), then the
    metrics triple of the updated state."""
    for i in range(pos.shape[0]):
        if not anchor[i]:
            x, y = _saturate(v[i, 0], v[i, 1], vmax, l2)
            vel[i, 0] = x
            vel[i, 1] = y
            pos[i, 0] += x * dt
            pos[i, 1] += y * dt
    return swarm_metrics_kernel(vel, bonds, counts, bounded, bound_r)
