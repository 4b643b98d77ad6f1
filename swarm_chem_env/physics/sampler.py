"""The paper's controller: Gibbs random field potential + Metropolis–Hastings velocity sampler.

Paper Sec. III-B (potential H_i = unary wall term + pairwise Coulomb–Buckingham terms + kinetic
term) and Sec. III-C / Algorithm 2 (sampler), with the authors' code's constants and rules
(spec §2.4, §2.5):

* each candidate velocity u is scored on one-step predictions p = q_i + u·dt and
  p_j = q_j + v_j·dt;
* pair term Φ(0.7·(‖p − p_j‖ + 1e-9); −I_ij) per neighbour, or a flat 10⁴ if an attracting
  neighbour would end up beyond λ;
* wall term Σ Φ(‖p − o‖/2; +16) over wall points o sampled every 0.1 m on the walls' chords
  inside a circle of radius 0.8·safezone around p;
* kinetic term ½M(‖sat(V_rel, 1)‖² + 1e-9) + ½M(v_max − ‖u‖²), where V_rel, M gather the
  neighbours in the consensus band (empty for the shipped safezone = λ);
* 100 proposals u = sat(v_i + 0.2·n), n ~ N(0, I), all centred on the current velocity; accept if
  ΔE < 0 or U < exp(−ΔE/T); the new velocity is sat(mean of chain states 60…100, v_max).

Because the proposals do not depend on the chain, the 101 energies are computed first, with the
inner loop running over the proposals of one robot against one neighbour (SIMD-friendly), and
the chain is run afterwards.

The kernel reads robots' **observation rows** (:mod:`swarm_chem_env.physics.observation`) only: the
simulator's built-in controller and :class:`agents.gibbs.GibbsPolicy` are two callers of
:func:`gibbs_velocities`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .potential import buckingham_coefficients
from .rng import STREAM_MH, fill_neg_log_uniforms, fill_normals, robot_key

__all__ = ["ControllerParams", "controller_params", "gibbs_velocities", "saturate_rows",
           "proposal_energies"]

# float parameter vector
(F_DT, F_VMAX, F_SIGMA, F_TEMP, F_A, F_B, F_C, F_K, F_PAIR_SCALE, F_WALL_SCALE, F_WALL_R,
 F_WALL_STEP, F_WALL_Q, F_NONBONDED, F_H_STRENGTH, F_BONDED_FACTOR, F_PENALTY, F_LAMBDA,
 F_SAFEZONE, F_SIZE) = range(20)
# int parameter vector
I_ITER, I_BURN, I_HTYPE, I_INTERACTION, I_KINETIC, I_VBOUND, I_PRECISION, I_SIZE = range(8)


class ControllerParams(tuple):
    """``(fparams, iparams, mass, charge)`` arrays for :func:`gibbs_velocities`."""


def controller_params(config) -> ControllerParams:
    """Pack a :class:`~swarm_chem_env.configs.SwarmConfig` into the kernel's parameter arrays."""
    w, c = config.world, config.controller
    a, b, cc, k = buckingham_coefficients(c.epsilon, c.epsilon0, c.r0, c.alpha)
    f = np.zeros(F_SIZE)
    f[F_DT], f[F_VMAX], f[F_SIGMA], f[F_TEMP] = w.dt, w.v_max, c.proposal_sigma, c.temperature
    f[F_A], f[F_B], f[F_C], f[F_K] = a, b, cc, k
    f[F_PAIR_SCALE], f[F_WALL_SCALE] = c.pair_scale, c.wall_scale
    f[F_WALL_R], f[F_WALL_STEP], f[F_WALL_Q] = c.wall_radius_factor * w.safezone, c.wall_step, \
        c.wall_charge
    f[F_NONBONDED], f[F_H_STRENGTH], f[F_BONDED_FACTOR] = c.nonbonded_strength, \
        c.hydrogen_strength, c.bonded_factor
    f[F_PENALTY], f[F_LAMBDA], f[F_SAFEZONE] = c.out_of_range_penalty, w.sensing, w.safezone
    i = np.zeros(I_SIZE, np.int64)
    i[I_ITER], i[I_BURN] = c.mh_iterations, c.burn_in_index
    i[I_HTYPE] = -1 if c.hydrogen_type is None else c.hydrogen_type
    i[I_INTERACTION] = 1 if c.interaction == "paper" else 0
    i[I_KINETIC] = 1 if c.kinetic == "bonded" else 0
    i[I_VBOUND] = 1 if c.velocity_bound == "l2" else 0
    i[I_PRECISION] = 1 if c.precision == "float32" else 0
    mass = np.array([s.mass for s in config.species], np.float64)
    charge = np.array([s.charge for s in config.species], np.float64)
    return ControllerParams((f, i, mass, charge))


@numba.njit(cache=True, inline="always")
def _saturate(x, y, a, l2):
    """sat(v, a): per-axis L∞ box clip keeping direction (code), or Euclidean clip (l2)."""
    if l2:
        nrm = math.sqrt(x * x + y * y)
        if nrm > a:
            s = a / nrm
            return x * s, y * s
        return x, y
    ax = abs(x)
    ay = abs(y)
    # rescale keeping direction; the dominant axis lands exactly on ±a (as the authors'
    # v·a/|v| does), the other is kept within a, so that sat(sat(v)) == sat(v) bit for bit.
    # Selects only, no branches (candidates near v_max are clipped at random, which a branch
    # predictor cannot follow); max(m, a) is m whenever the clipped value is selected.
    xdom = ax >= ay
    r = a / max(ax if xdom else ay, a)
    cx = math.copysign(a if xdom else min(ax * r, a), x)
    cy = math.copysign(min(ay * r, a) if xdom else a, y)
    big = ax > a or ay > a
    return (cx if big else x), (cy if big else y)


@numba.njit(cache=True)
def saturate_rows(v, a, l2):
    """sat() applied to every row of v (n, 2); returns a new array."""
    out = np.empty_like(v)
    for i in range(v.shape[0]):
        out[i, 0], out[i, 1] = _saturate(v[i, 0], v[i, 1], a, l2)
    return out


@numba.njit(cache=True, inline="always")
def _phi(d, q, A, B, C, K):
    inv = 1.0 / d
    inv2 = inv * inv
    return A + B * d + C * (inv2 * inv2 * inv2) + q * K * inv


@numba.njit(cache=True, error_model="numpy")
def _wall_energy(off, ux_or_uy, dt, r, step, A, B, C, K, wq, wscale, E):
    """Add the wall term of one wall (signed offset ``off`` along its normal) to E[k]."""
    r2 = r * r
    for k in range(E.shape[0]):
        h = off - ux_or_uy[k] * dt
        h2 = h * h
        if h2 < r2:
            s = math.sqrt(r2 - h2)
            dc = math.sqrt(h2 + s * s) + 1.0e-9  # the two chord ends
            acc = 2.0 * _phi(dc * wscale, wq, A, B, C, K)
            t = -s + step
            while t < s:
                dd = math.sqrt(h2 + t * t) + 1.0e-9
                acc += _phi(dd * wscale, wq, A, B, C, K)
                t += step
            E[k] += acc


@numba.njit(cache=True, error_model="numpy")
def _energies(row, S, ux, uy, E, pen, vrx, vry, msum, udx, udy, udx32, udy32, E32, pen32,
              fparams, iparams, mass, charge):
    """H_i(u) for every candidate velocity (ux[k], uy[k]) of the robot whose row is ``row``.

    Every argument after ``E`` is a scratch array of the same length (``*32``: float32), passed
    in so that no robot allocates.
    """
    nb = 3 + 3 * S + 8
    stride = 7 + S
    k_slots = (row.shape[0] - nb) // stride
    n1 = ux.shape[0]
    dt = fparams[F_DT]
    vmax = fparams[F_VMAX]
    A = fparams[F_A]
    B = fparams[F_B]
    C = fparams[F_C]
    K = fparams[F_K]
    pscale = fparams[F_PAIR_SCALE]
    lam = fparams[F_LAMBDA]
    safez = fparams[F_SAFEZONE]
    h_type = iparams[I_HTYPE]
    paper = iparams[I_INTERACTION] == 1
    kin_bonded = iparams[I_KINETIC] == 1
    l2 = iparams[I_VBOUND] == 1
    band_possible = safez < lam
    vx = np.float64(row[0])
    vy = np.float64(row[1])
    ti = 0
    for k in range(S):
        if row[2 + k] > 0.5:
            ti = k
    sat_i = row[2 + 3 * S] > 0.5
    ci = charge[ti]
    E[:] = 0.0
    pen[:] = 0.0
    single = iparams[I_PRECISION] == 1
    for k in range(n1):  # own displacement u·dt, shared by every pair term
        udx[k] = ux[k] * dt
        udy[k] = uy[k] * dt
    if single:
        for k in range(n1):
            udx32[k] = np.float32(udx[k])
            udy32[k] = np.float32(udy[k])
            E32[k] = 0.0
            pen32[k] = 0.0
    one32 = np.float32(1.0)
    eps32 = np.float32(1.0e-9)
    ps32 = np.float32(pscale)
    lam32 = np.float32(lam)
    A32 = np.float32(A)
    B32 = np.float32(B)
    C32 = np.float32(C)
    K32 = np.float32(K)
    consensus = False
    penalised = False
    if kin_bonded or band_possible:
        vrx[:] = 0.0
        vry[:] = 0.0
        msum[:] = mass[ti]
    for s in range(k_slots):
        b = nb + s * stride
        if row[b] < 0.5:
            break
        tj = 0
        for k in range(S):
            if row[b + 5 + k] > 0.5:
                tj = k
        bonded = row[b + 5 + S] > 0.5
        sat_j = row[b + 6 + S] > 0.5
        cj = charge[tj]
        if paper:
            I = abs(ci * cj) if bonded else -abs(ci * cj)
        elif bonded:
            I = ci * cj * (fparams[F_BONDED_FACTOR] if sat_j == sat_i else 1.0)
        elif h_type >= 0 and (ti == h_type or tj == h_type):
            I = fparams[F_H_STRENGTH]
        else:
            I = fparams[F_NONBONDED]
        # p − p_j = (q_i − q_j) + (u − v_j)·dt, with q_j − q_i and v_j − v_i observed
        vjx = vx + np.float64(row[b + 3])
        vjy = vy + np.float64(row[b + 4])
        cx = -np.float64(row[b + 1]) - vjx * dt
        cy = -np.float64(row[b + 2]) - vjy * dt
        q = -I
        attracting = I > 0.0  # then also flag candidates that would leave it beyond λ
        if single:  # float32 pair loop, written out here (inlined) for twice the SIMD lanes
            cx32 = np.float32(cx)
            cy32 = np.float32(cy)
            qk32 = np.float32(q) * K32
            for k in range(n1):  # vectorised over candidates
                dx = cx32 + udx32[k]
                dy = cy32 + udy32[k]
                d = ps32 * (math.sqrt(dx * dx + dy * dy) + eps32)
                inv = one32 / d
                inv2 = inv * inv
                E32[k] += A32 + B32 * d + C32 * (inv2 * inv2 * inv2) + qk32 * inv
                pen32[k] = one32 if (attracting and d > lam32) else pen32[k]
        else:
            for k in range(n1):
                dx = cx + udx[k]
                dy = cy + udy[k]
                d = pscale * (math.sqrt(dx * dx + dy * dy) + 1.0e-9)
                E[k] += _phi(d, q, A, B, C, K)
                pen[k] = 1.0 if (attracting and d > lam) else pen[k]
        if attracting:
            penalised = True
        if kin_bonded:
            if bonded:
                consensus = True
                mj = mass[tj]
                for k in range(n1):
                    vrx[k] += vjx - ux[k]
                    vry[k] += vjy - uy[k]
                    msum[k] += mj
        elif band_possible and I > 0.0:
            consensus = True
            mj = mass[tj]
            for k in range(n1):
                dx = cx + udx[k]
                dy = cy + udy[k]
                d = pscale * (math.sqrt(dx * dx + dy * dy) + 1.0e-9)
                inband = (d < lam) and (d > safez)
                vrx[k] += (vjx - ux[k]) if inband else 0.0
                vry[k] += (vjy - uy[k]) if inband else 0.0
                msum[k] += mj if inband else 0.0
    if single:
        for k in range(n1):
            E[k] += np.float64(E32[k])
            pen[k] = max(pen[k], np.float64(pen32[k]))
    if consensus:
        for k in range(n1):
            gx, gy = _saturate(vrx[k], vry[k], 1.0, l2)
            m = msum[k]
            E[k] += 0.5 * m * (gx * gx + gy * gy + 1.0e-9) + \
                0.5 * m * (vmax - (ux[k] * ux[k] + uy[k] * uy[k]))
    else:  # no neighbour in the consensus band: V_rel = 0, M = m_i (the shipped configs)
        m = mass[ti]
        e0 = 0.5 * m * (0.0 * 0.0 + 0.0 * 0.0 + 1.0e-9)
        for k in range(n1):
            E[k] += e0 + 0.5 * m * (vmax - (ux[k] * ux[k] + uy[k] * uy[k]))
    if penalised:
        for k in range(n1):
            if pen[k] > 0.0:
                E[k] = fparams[F_PENALTY]
    # wall term, added after the pair and kinetic sum (H = U_st + U_s; addition commutes)
    wb = 3 + 3 * S
    for w in range(4):
        if row[wb + 4 + w] > 0.5:
            _wall_energy(np.float64(row[wb + w]), ux if w < 2 else uy, dt, fparams[F_WALL_R],
                         fparams[F_WALL_STEP], A, B, C, K, fparams[F_WALL_Q],
                         fparams[F_WALL_SCALE], E)


@numba.njit(cache=True, error_model="numpy")
def gibbs_velocities(obs, robot_ids, step, seed, n_species, fparams, iparams, mass, charge):
    """New velocities (n, 2) float64 from observation rows (n, obs_size) float32.

    ``robot_ids`` and ``step`` key each robot's random draws (with ``seed``), so a robot's new
    velocity depends only on its own row, its id, the step and the seed.
    """
    n = obs.shape[0]
    vmax = fparams[F_VMAX]
    sigma = fparams[F_SIGMA]
    temp = fparams[F_TEMP]
    n1 = iparams[I_ITER] + 1
    burn = iparams[I_BURN]
    l2 = iparams[I_VBOUND] == 1
    # energies are computed for a multiple of 8 candidates (the extra ones copy candidate 0 and
    # are never used): the SIMD loops then have no scalar remainder
    n1p = (n1 + 7) // 8 * 8
    ux = np.empty(n1p)
    uy = np.empty(n1p)
    E = np.empty(n1p)
    pen = np.empty(n1p)
    vrx = np.empty(n1p)
    vry = np.empty(n1p)
    msum = np.empty(n1p)
    udx = np.empty(n1p)
    udy = np.empty(n1p)
    udx32 = np.empty(n1p, np.float32)
    udy32 = np.empty(n1p, np.float32)
    E32 = np.empty(n1p, np.float32)
    pen32 = np.empty(n1p, np.float32)
    thr = np.empty(n1)
    fbits = np.empty(n1)
    expo = np.empty(n1, np.int64)
    z = np.empty(2 * (n1 - 1))
    zbits = np.empty(2 * (n1 - 1), np.uint64)
    out = np.empty((n, 2))
    for i in range(n):
        row = obs[i]
        vx = np.float64(row[0])
        vy = np.float64(row[1])
        key = robot_key(seed, STREAM_MH, step, robot_ids[i])
        # chain state 0 is the current velocity as stored; proposals all centred on it
        ux[0] = vx
        uy[0] = vy
        fill_normals(key, z, zbits)
        for k in range(1, n1):
            px, py = _saturate(vx + sigma * z[2 * k - 2], vy + sigma * z[2 * k - 1], vmax, l2)
            ux[k] = px
            uy[k] = py
        for k in range(n1, n1p):
            ux[k] = vx
            uy[k] = vy
        _energies(row, n_species, ux, uy, E, pen, vrx, vry, msum, udx, udy, udx32, udy32, E32,
                  pen32, fparams, iparams, mass, charge)
        # Metropolis–Hastings chain over the precomputed energies
        cur_x = ux[0]
        cur_y = uy[0]
        cur_e = E[0]
        sx = 0.0
        sy = 0.0
        if burn == 0:
            sx += cur_x
            sy += cur_y
        # accept iff dE < 0 or U_k < exp(-dE/T), i.e. iff dE < T·(−ln U_k) (−ln U_k > 0)
        fill_neg_log_uniforms(key, thr, fbits, expo)
        for k in range(1, n1):
            if E[k] - cur_e < temp * thr[k]:
                cur_x = ux[k]
                cur_y = uy[k]
                cur_e = E[k]
            if k >= burn:
                sx += cur_x
                sy += cur_y
        cnt = n1 - burn
        nx, ny = _saturate(sx / cnt, sy / cnt, vmax, l2)
        out[i, 0] = nx
        out[i, 1] = ny
    return out


def proposal_energies(obs_row, velocities, config) -> np.ndarray:
    """H_i(u) for candidate velocities ``velocities`` (m, 2) of the robot observing ``obs_row``.

    The energy the sampler minimises, exposed for study and testing: ``obs_row`` is one row of
    :meth:`Simulator.observations`; the result has one energy per candidate.
    """
    row = np.ascontiguousarray(obs_row, dtype=np.float32)
    u = np.ascontiguousarray(velocities, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 2 or u.shape[0] < 1:
        raise ValueError(f"proposal_energies: velocities must be (m, 2), found {u.shape}")
    f, i, mass, charge = controller_params(config)
    m = u.shape[0]
    bufs = [np.empty(m) for _ in range(7)] + [np.empty(m, np.float32) for _ in range(4)]
    E = bufs[0]
    _energies(row, config.n_species, np.ascontiguousarray(u[:, 0]),
              np.ascontiguousarray(u[:, 1]), E, *bufs[1:], f, i, mass, charge)
    return E
