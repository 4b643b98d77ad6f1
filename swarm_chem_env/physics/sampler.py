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
simulator's built-in controller and :class:`swarm_chem_env.agents.GibbsPolicy` are two callers of
:func:`gibbs_velocities`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .arena import arena_for, wall_energy
from .kinematics import saturate
from .potential import (
    P_I_BONDED_DIFF,
    P_I_BONDED_SAME,
    P_I_NONBONDED,
    P_PENALTY_CODE,
    P_SCALE_BONDED,
    P_SCALE_NONBONDED,
    buckingham_coefficients,
    phi,
)
from .rng import STREAM_MH, fill_neg_log_uniforms, fill_normals, robot_key
from .tables import SpeciesTables

__all__ = ["ControllerParams", "controller_params", "gibbs_velocities", "proposal_energies"]

# float parameter vector
(F_DT, F_VMAX, F_SIGMA, F_TEMP, F_A, F_B, F_C, F_K, F_PHI_SCALE, F_WALL_SCALE, F_WALL_R,
 F_WALL_STEP, F_WALL_Q, F_PENALTY, F_ANCHOR_PENALTY, F_LAMBDA, F_SAFEZONE, F_SIZE) = range(18)
# int parameter vector
I_ITER, I_BURN, I_KINETIC, I_VBOUND, I_PRECISION, I_ARENA, I_NWALL, I_SIZE = range(8)


class ControllerParams(tuple):
    """``(fparams, iparams)`` arrays for :func:`gibbs_velocities` (the controller's scalar
    constants; the per-species arrays come from :class:`~.tables.SpeciesTables`)."""


def controller_params(config) -> ControllerParams:
    """Pack a :class:`~swarm_chem_env.configs.SwarmConfig`'s world and controller constants into
    the kernel's parameter arrays."""
    w, c = config.world, config.controller
    a, b, cc, k = buckingham_coefficients(c.epsilon, c.epsilon0, c.r0, c.alpha)
    arena = arena_for(config)
    f = np.zeros(F_SIZE)
    f[F_DT], f[F_VMAX], f[F_SIGMA], f[F_TEMP] = w.dt, w.v_max, c.proposal_sigma, c.temperature
    f[F_A], f[F_B], f[F_C], f[F_K] = a, b, cc, k
    f[F_PHI_SCALE], f[F_WALL_SCALE] = c.phi_scale, c.wall_scale
    f[F_WALL_R], f[F_WALL_STEP], f[F_WALL_Q] = c.wall_radius_factor * w.safezone, c.wall_step, \
        c.wall_charge
    f[F_PENALTY], f[F_LAMBDA], f[F_SAFEZONE] = c.out_of_range_penalty, w.sensing, w.safezone
    f[F_ANCHOR_PENALTY] = c.out_of_range_penalty if c.anchor_penalty is None else \
        c.anchor_penalty
    i = np.zeros(I_SIZE, np.int64)
    i[I_ITER], i[I_BURN] = c.mh_iterations, c.burn_in_index
    i[I_KINETIC] = 1 if c.kinetic == "bonded" else 0
    i[I_VBOUND] = 1 if c.velocity_bound == "l2" else 0
    i[I_PRECISION] = 1 if c.precision == "float32" else 0
    i[I_ARENA], i[I_NWALL] = arena.kind, arena.n_features
    return ControllerParams((f, i))


# ---- the energy of a robot's candidate velocities, in small inlined pieces ------------------

@numba.njit(cache=True, inline="always")
def _one_hot_type(row, base, S):
    """The type index of a one-hot block row[base:base + S]."""
    t = 0
    for k in range(S):
        if row[base + k] > 0.5:
            t = k
    return t


@numba.njit(cache=True, inline="always")
def _interaction(pair, ti, tj, bonded, sat_i, sat_j):
    """I_ij from the species tables' pair table (:func:`.potential.pair_table`)."""
    if bonded:
        return pair[P_I_BONDED_SAME if sat_i == sat_j else P_I_BONDED_DIFF, ti, tj]
    return pair[P_I_NONBONDED, ti, tj]


@numba.njit(cache=True, inline="always")
def _pair_terms(cx, cy, qk, udx, udy, E, pen, n1, attracting, pscale, lam, A, B, C, one, eps,
                phs, code, zero):
    """Φ(phs·d; Q) with d = pscale·(‖c + u·dt‖ + eps) of one neighbour for every candidate, in
    the precision of the arrays (float32 or float64), vectorised over candidates; candidates
    that would leave an attracting neighbour beyond λ (d > λ) get its penalty code."""
    for k in range(n1):
        dx = cx + udx[k]
        dy = cy + udy[k]
        d = pscale * (math.sqrt(dx * dx + dy * dy) + eps)
        E[k] += phi(phs * d, qk, A, B, C, one)
        pen[k] = max(pen[k], code if (attracting and d > lam) else zero)


@numba.njit(cache=True, inline="always")
def _consensus_all(vjx, vjy, mj, ux, uy, vrx, vry, msum, n1):
    """A bonded neighbour in the consensus ("bonded" kinetic rule): for every candidate."""
    for k in range(n1):
        vrx[k] += vjx - ux[k]
        vry[k] += vjy - uy[k]
        msum[k] += mj


@numba.njit(cache=True, inline="always")
def _consensus_band(cx, cy, vjx, vjy, mj, ux, uy, udx, udy, vrx, vry, msum, n1, pscale, lam,
                    safez):
    """An attracting neighbour in the consensus for the candidates that leave it in the band
    safezone < d < λ (the code's kinetic rule)."""
    for k in range(n1):
        dx = cx + udx[k]
        dy = cy + udy[k]
        d = pscale * (math.sqrt(dx * dx + dy * dy) + 1.0e-9)
        inband = (d < lam) and (d > safez)
        vrx[k] += (vjx - ux[k]) if inband else 0.0
        vry[k] += (vjy - uy[k]) if inband else 0.0
        msum[k] += mj if inband else 0.0


@numba.njit(cache=True, inline="always")
def _kinetic_term(E, ux, uy, vrx, vry, msum, consensus, m_i, vmax, l2, n1):
    """½M(‖sat(V_rel, 1)‖² + 1e-9) + ½M(v_max − ‖u‖²) for every candidate."""
    if consensus:
        for k in range(n1):
            gx, gy = saturate(vrx[k], vry[k], 1.0, l2)
            m = msum[k]
            E[k] += 0.5 * m * (gx * gx + gy * gy + 1.0e-9) + \
                0.5 * m * (vmax - (ux[k] * ux[k] + uy[k] * uy[k]))
    else:  # no neighbour in the consensus band: V_rel = 0, M = m_i (the shipped configs)
        e0 = 0.5 * m_i * (0.0 * 0.0 + 0.0 * 0.0 + 1.0e-9)
        for k in range(n1):
            E[k] += e0 + 0.5 * m_i * (vmax - (ux[k] * ux[k] + uy[k] * uy[k]))


@numba.njit(cache=True, error_model="numpy")
def _energies(row, ux, uy, E, pen, vrx, vry, msum, udx, udy, udx32, udy32, E32, pen32,
              fparams, iparams, mass, pair, arena_params):
    """H_i(u) for every candidate velocity (ux[k], uy[k]) of the robot whose row is ``row``.

    Every argument after ``E`` up to ``pen32`` is a scratch array of the same length (``*32``:
    float32), passed in so that no robot allocates.
    """
    S = mass.shape[0]
    wb = 3 + 3 * S
    nb = wb + iparams[I_NWALL]
    stride = 7 + S
    k_slots = (row.shape[0] - nb) // stride
    n1 = ux.shape[0]
    dt = fparams[F_DT]
    A = fparams[F_A]
    B = fparams[F_B]
    C = fparams[F_C]
    K = fparams[F_K]
    phs = fparams[F_PHI_SCALE]
    lam = fparams[F_LAMBDA]
    safez = fparams[F_SAFEZONE]
    kin_bonded = iparams[I_KINETIC] == 1
    band_possible = safez < lam
    single = iparams[I_PRECISION] == 1
    vx = np.float64(row[0])
    vy = np.float64(row[1])
    ti = _one_hot_type(row, 2, S)
    sat_i = row[2 + 3 * S] > 0.5
    E[:] = 0.0
    pen[:] = 0.0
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
    phs32 = np.float32(phs)
    zero32 = np.float32(0.0)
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
        tj = _one_hot_type(row, b + 5, S)
        bonded = row[b + 5 + S] > 0.5
        sat_j = row[b + 6 + S] > 0.5
        I = _interaction(pair, ti, tj, bonded, sat_i, sat_j)
        pscale = pair[P_SCALE_BONDED if bonded else P_SCALE_NONBONDED, ti, tj]
        code = pair[P_PENALTY_CODE, ti, tj]
        # p − p_j = (q_i − q_j) + (u − v_j)·dt, with q_j − q_i and v_j − v_i observed
        vjx = vx + np.float64(row[b + 3])
        vjy = vy + np.float64(row[b + 4])
        cx = -np.float64(row[b + 1]) - vjx * dt
        cy = -np.float64(row[b + 2]) - vjy * dt
        q = -I
        attracting = I > 0.0  # then also flag candidates that would leave it beyond λ
        if single:  # float32 pair terms: twice the SIMD lanes (written out: see _pair_terms)
            cx32 = np.float32(cx)
            cy32 = np.float32(cy)
            qk32 = np.float32(q) * K32
            ps32 = np.float32(pscale)
            code32 = np.float32(code)
            if attracting:  # two loops, so that neither tests `attracting` per candidate
                for k in range(n1):
                    dx = cx32 + udx32[k]
                    dy = cy32 + udy32[k]
                    d = ps32 * (math.sqrt(dx * dx + dy * dy) + eps32)
                    E32[k] += phi(phs32 * d, qk32, A32, B32, C32, one32)
                    pen32[k] = max(pen32[k], code32 if d > lam32 else zero32)
            else:  # no penalty to flag (max(pen, 0) == pen: pen stays as it is)
                for k in range(n1):
                    dx = cx32 + udx32[k]
                    dy = cy32 + udy32[k]
                    d = ps32 * (math.sqrt(dx * dx + dy * dy) + eps32)
                    E32[k] += phi(phs32 * d, qk32, A32, B32, C32, one32)
        else:
            _pair_terms(cx, cy, q * K, udx, udy, E, pen, n1, attracting, pscale, lam, A, B, C,
                        1.0, 1.0e-9, phs, code, 0.0)
        if attracting:
            penalised = True
        if kin_bonded:
            if bonded:
                consensus = True
                _consensus_all(vjx, vjy, mass[tj], ux, uy, vrx, vry, msum, n1)
        elif band_possible and I > 0.0:
            consensus = True
            _consensus_band(cx, cy, vjx, vjy, mass[tj], ux, uy, udx, udy, vrx, vry, msum, n1,
                            pscale, lam, safez)
    if single:
        for k in range(n1):
            E[k] += np.float64(E32[k])
            pen[k] = max(pen[k], np.float64(pen32[k]))
    _kinetic_term(E, ux, uy, vrx, vry, msum, consensus, mass[ti], fparams[F_VMAX],
                  iparams[I_VBOUND] == 1, n1)
    if penalised:  # pen[k]: 0 none, 1 the out-of-range penalty, 2 the anchor penalty
        for k in range(n1):
            if pen[k] > 1.5:
                E[k] = fparams[F_ANCHOR_PENALTY]
            elif pen[k] > 0.0:
                E[k] = fparams[F_PENALTY]
    # wall term, added after the pair and kinetic sum (H = U_st + U_s; addition commutes)
    wall_energy(iparams[I_ARENA], arena_params, row, wb, ux, uy, dt, fparams[F_WALL_R], fparams[F_WALL_STEP],
                A, B, C, fparams[F_WALL_Q] * K, fparams[F_WALL_SCALE], E)


@numba.njit(cache=True, error_model="numpy")
def gibbs_velocities(obs, robot_ids, step, seed, fparams, iparams, mass, pair, arena_params):
    """New velocities (n, 2) float64 from observation rows (n, obs_size) float32.

    ``fparams``/``iparams``: :func:`controller_params`; ``mass`` (S,) and ``pair`` (P, S, S):
    the species tables' masses and pair table; ``arena_params``: the arena's
    (:mod:`.arena`).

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
            px, py = saturate(vx + sigma * z[2 * k - 2], vy + sigma * z[2 * k - 1], vmax, l2)
            ux[k] = px
            uy[k] = py
        for k in range(n1, n1p):
            ux[k] = vx
            uy[k] = vy
        _energies(row, ux, uy, E, pen, vrx, vry, msum, udx, udy, udx32, udy32, E32, pen32,
                  fparams, iparams, mass, pair, arena_params)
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
        nx, ny = saturate(sx / cnt, sy / cnt, vmax, l2)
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
    f, i = controller_params(config)
    tables = SpeciesTables.from_config(config)
    m = u.shape[0]
    bufs = [np.empty(m) for _ in range(7)] + [np.empty(m, np.float32) for _ in range(4)]
    E = bufs[0]
    _energies(row, np.ascontiguousarray(u[:, 0]), np.ascontiguousarray(u[:, 1]), E, *bufs[1:],
              f, i, tables.mass, tables.pair, arena_for(config).params)
    return E
