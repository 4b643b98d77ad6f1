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

In 3-D (``world.dim`` 3, :func:`_energies3`) every vector has a z component, each proposal
takes three normals, and each sensed wall of the cube adds the disc of its points inside the
sphere of radius 0.8·safezone (:func:`.arena._disc_energy`); the rules are the same.

Because the proposals do not depend on the chain, the 101 energies are computed first, with the
inner loop running over the proposals of one robot against one neighbour (SIMD-friendly), and
the chain is run afterwards.

The kernel reads robots' **observation rows** (:mod:`swarm_chem_env.physics.observation`) only: the
simulator's built-in controller and :class:`swarm_chem_env.agents.GibbsPolicy` are two callers of
:func:`gibbs_velocities`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import NamedTuple

import numba
import numpy as np

from .arena import WallTerm, arena_for, wall_energy, wall_energy3
from .kinematics import saturate, saturate3
from .observation import (
    NBR3_DVX,
    NBR3_DVY,
    NBR3_DVZ,
    NBR3_DX,
    NBR3_DY,
    NBR3_DZ,
    NBR3_TYPE,
    NBR_DVX,
    NBR_DVY,
    NBR_DX,
    NBR_DY,
    NBR_MASK,
    NBR_TYPE,
    OWN3_TYPE,
    OWN_TYPE,
    nbr_stride,
    own_size,
)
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
from .records import Sampler
from .rng import STREAM_MH, fill_neg_log_uniforms, fill_normals, robot_key
from .tables import SpeciesTables

__all__ = ["Controller", "ControllerParams", "controller_params", "controller_record",
           "gibbs_velocities", "proposal_energies", "sampler_tables"]

# float parameter vector
(F_DT, F_VMAX, F_SIGMA, F_TEMP, F_A, F_B, F_C, F_K, F_PHI_SCALE, F_WALL_SCALE, F_WALL_R,
 F_WALL_STEP, F_WALL_Q, F_PENALTY, F_ANCHOR_PENALTY, F_LAMBDA, F_SAFEZONE, F_SIZE) = range(18)
# int parameter vector
I_ITER, I_BURN, I_KINETIC, I_VBOUND, I_PRECISION, I_ARENA, I_NWALL, I_DIM, I_SIZE = range(9)


class ControllerParams(tuple):
    """``(fparams, iparams)`` arrays for :func:`gibbs_velocities` (the controller's scalar
    constants; the per-species arrays come from :class:`~.tables.SpeciesTables`)."""


class Controller(NamedTuple):
    """The controller's scalar constants as one typed record, the form the kernels read them in.

    :func:`controller_record` builds it, inside compiled code, from the ``(fparams, iparams)``
    arrays of :func:`controller_params` (the arrays stay the kernels' arguments: they are
    what :class:`~swarm_chem_env.simulator.Simulator` holds and passes); the ``F_*``/``I_*``
    indices are read there and in :func:`controller_params` only.
    """

    dt: float  # time step (s)
    vmax: float  # velocity bound v_max
    sigma: float  # proposal spread σ
    temp: float  # Metropolis–Hastings temperature T
    A: float  # Coulomb–Buckingham coefficients (:func:`.potential.buckingham_coefficients`)
    B: float
    C: float
    K: float
    phi_scale: float
    wall_scale: float
    wall_r: float  # radius of the wall points around p (wall_radius_factor · safezone)
    wall_step: float
    wall_q: float  # wall charge
    penalty: float  # out-of-range penalty
    anchor_penalty: float
    lam: float  # sensing range λ
    safezone: float
    n_iter: int  # Metropolis–Hastings iterations (n_iter + 1 chain states)
    burn: int  # first chain state of the mean
    kin_bonded: bool  # kinetic rule "bonded"
    l2: bool  # velocity bound "l2"
    single: bool  # float32 pair terms
    arena: int  # arena kind (:mod:`.arena`)
    n_wall: int  # wall features in an observation row


@numba.njit(cache=True)
def controller_record(fparams, iparams):
    """The :class:`Controller` record of :func:`controller_params`' arrays."""
    return Controller(fparams[F_DT], fparams[F_VMAX], fparams[F_SIGMA], fparams[F_TEMP],
                      fparams[F_A], fparams[F_B], fparams[F_C], fparams[F_K],
                      fparams[F_PHI_SCALE], fparams[F_WALL_SCALE], fparams[F_WALL_R],
                      fparams[F_WALL_STEP], fparams[F_WALL_Q], fparams[F_PENALTY],
                      fparams[F_ANCHOR_PENALTY], fparams[F_LAMBDA], fparams[F_SAFEZONE],
                      iparams[I_ITER], iparams[I_BURN], iparams[I_KINETIC] == 1,
                      iparams[I_VBOUND] == 1, iparams[I_PRECISION] == 1, iparams[I_ARENA],
                      iparams[I_NWALL])


class _Scratch(NamedTuple):
    """Per-candidate arrays of :func:`_energies`: the candidates (ux, uy), the energies and
    penalty codes, the consensus sums, the displacements u·dt, and float32 copies (``*32``)
    for float32 pair terms (3-D: :data:`_Scratch3`)."""

    ux: np.ndarray
    uy: np.ndarray
    E: np.ndarray
    pen: np.ndarray
    vrx: np.ndarray
    vry: np.ndarray
    msum: np.ndarray
    udx: np.ndarray
    udy: np.ndarray
    udx32: np.ndarray
    udy32: np.ndarray
    E32: np.ndarray
    pen32: np.ndarray


#: :class:`_Scratch` with the z components of 3-D candidates (``uz``, ``vrz``, ``udz``,
#: ``udz32``): a type of its own, so that the 2-D kernels keep their smaller record.
_Scratch3 = namedtuple("_Scratch3", _Scratch._fields + ("uz", "vrz", "udz", "udz32"))


@numba.njit(cache=True)
def _scratch(m):
    """:class:`_Scratch` arrays for ``m`` candidates."""
    return _Scratch(np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m),
                    np.empty(m), np.empty(m), np.empty(m), np.empty(m, np.float32),
                    np.empty(m, np.float32), np.empty(m, np.float32), np.empty(m, np.float32))


@numba.njit(cache=True)
def _scratch3(m):
    """:data:`_Scratch3` arrays for ``m`` candidates."""
    s = _scratch(m)
    return _Scratch3(s.ux, s.uy, s.E, s.pen, s.vrx, s.vry, s.msum, s.udx, s.udy, s.udx32,
                     s.udy32, s.E32, s.pen32, np.empty(m), np.empty(m), np.empty(m),
                     np.empty(m, np.float32))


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
    i[I_DIM] = w.dim
    return ControllerParams((f, i))


def sampler_tables(config, tables: SpeciesTables | None = None, arena_params=None) -> Sampler:
    """The :data:`.records.Sampler` record of a config (its species ``tables`` and arena
    parameters where the caller holds them already)."""
    f, i = controller_params(config)
    t = SpeciesTables.from_config(config) if tables is None else tables
    ap = arena_for(config).params if arena_params is None else arena_params
    return Sampler(f, i, t.mass, t.pair, ap)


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


class _Lanes(NamedTuple):
    """The pair term's constants in the precision of its SIMD lanes (float32 or float64)."""

    A: float
    B: float
    C: float
    phs: float  # phi_scale
    lam: float  # λ, the range an attracting neighbour must stay within
    one: float
    eps: float  # 1e-9, added to every distance
    zero: float


@numba.njit(cache=True, inline="always")
def _lanes(c):
    """The pair term's constants of the :class:`Controller` ``c`` as float32 and float64
    :class:`_Lanes`."""
    f = np.float32
    return (_Lanes(f(c.A), f(c.B), f(c.C), f(c.phi_scale), f(c.lam), f(1.0), f(1.0e-9), f(0.0)),
            _Lanes(c.A, c.B, c.C, c.phi_scale, c.lam, 1.0, 1.0e-9, 0.0))


@numba.njit(cache=True, inline="always")
def _slot(row, t, pair, ti, sat_i, S):
    """A neighbour slot's type tj, bonded flag, I_ij, distance scale and penalty code, from its
    type one-hot at ``row[t:t + S]`` (then "in my partition", "saturated") and the robot's own
    type ``ti`` and saturation flag."""
    tj = _one_hot_type(row, t, S)
    bonded = row[t + S] > 0.5
    I = _interaction(pair, ti, tj, bonded, sat_i, row[t + S + 1] > 0.5)
    pscale = pair[P_SCALE_BONDED if bonded else P_SCALE_NONBONDED, ti, tj]
    return tj, bonded, I, pscale, pair[P_PENALTY_CODE, ti, tj]


@numba.njit(cache=True, inline="always")
def _pair_terms(nbr, attracting, s, n1, ln):
    """Φ(phs·d; Q) with d = pscale·(‖c + u·dt‖ + eps) of one neighbour ``nbr`` = (cx, cy, Q,
    pscale, penalty code) for every candidate (the float64 arrays of :class:`_Scratch`
    ``s``), in the precision of ``ln`` (:class:`_Lanes`), vectorised over candidates;
    candidates that would leave an attracting neighbour beyond λ (d > λ) get its penalty code.

    Used for float64 pair terms. The float32 ones (the default) are a written-out copy of it in
    :func:`_energies`: measured faster than this generic loop with float32 arrays (min of 400
    calls of :func:`gibbs_velocities` on a 1500-step water state, one thread: 0.70-0.72 ms
    with the copy, 0.77-0.79 ms through this function, 0.74-0.75 ms with the copy as a helper
    of its own), so the copy stays.
    """
    cx, cy, qk, pscale, code = nbr
    udx, udy, E, pen = s.udx, s.udy, s.E, s.pen
    if attracting:  # two loops, so that neither tests `attracting` per candidate
        for k in range(n1):
            dx = cx + udx[k]
            dy = cy + udy[k]
            d = pscale * (math.sqrt(dx * dx + dy * dy) + ln.eps)
            E[k] += phi(ln.phs * d, qk, ln.A, ln.B, ln.C, ln.one)
            pen[k] = max(pen[k], code if d > ln.lam else ln.zero)
    else:  # no penalty to flag (max(pen, 0) == pen: pen stays as it is)
        for k in range(n1):
            dx = cx + udx[k]
            dy = cy + udy[k]
            d = pscale * (math.sqrt(dx * dx + dy * dy) + ln.eps)
            E[k] += phi(ln.phs * d, qk, ln.A, ln.B, ln.C, ln.one)


@numba.njit(cache=True, inline="always")
def _consensus_all(vjx, vjy, mj, s, n1):
    """A bonded neighbour (velocity (vjx, vjy), mass mj) in the consensus ("bonded" kinetic
    rule): for every candidate."""
    for k in range(n1):
        s.vrx[k] += vjx - s.ux[k]
        s.vry[k] += vjy - s.uy[k]
        s.msum[k] += mj


@numba.njit(cache=True, inline="always")
def _consensus_band(rel, vj, mj, pscale, s, c, n1):
    """An attracting neighbour (relative position ``rel`` = (cx, cy), velocity ``vj``, mass
    ``mj``, distance scale ``pscale``) in the consensus for the candidates that leave it in the
    band safezone < d < λ (the code's kinetic rule)."""
    cx, cy = rel
    vjx, vjy = vj
    lam, safez = c.lam, c.safezone
    for k in range(n1):
        dx = cx + s.udx[k]
        dy = cy + s.udy[k]
        d = pscale * (math.sqrt(dx * dx + dy * dy) + 1.0e-9)
        inband = (d < lam) and (d > safez)
        s.vrx[k] += (vjx - s.ux[k]) if inband else 0.0
        s.vry[k] += (vjy - s.uy[k]) if inband else 0.0
        s.msum[k] += mj if inband else 0.0


@numba.njit(cache=True, inline="always")
def _kinetic_term(s, c, consensus, m_i, n1):
    """½M(‖sat(V_rel, 1)‖² + 1e-9) + ½M(v_max − ‖u‖²) for every candidate, into ``s.E``."""
    E, ux, uy, vrx, vry, msum = s.E, s.ux, s.uy, s.vrx, s.vry, s.msum
    vmax, l2 = c.vmax, c.l2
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


@numba.njit(cache=True, inline="always")
def _start(s, c, n1, m_i):
    """Zero the sums (the consensus mass starts at the robot's own, ``m_i``) and store the
    candidates' own displacements u·dt, shared by every pair term (also in float32 when the
    pair terms are)."""
    s.E[:] = 0.0
    s.pen[:] = 0.0
    if c.kin_bonded or c.safezone < c.lam:
        s.vrx[:] = 0.0
        s.vry[:] = 0.0
        s.msum[:] = m_i
    for k in range(n1):
        s.udx[k] = s.ux[k] * c.dt
        s.udy[k] = s.uy[k] * c.dt
    if c.single:
        for k in range(n1):
            s.udx32[k] = np.float32(s.udx[k])
            s.udy32[k] = np.float32(s.udy[k])
            s.E32[k] = 0.0
            s.pen32[k] = 0.0


@numba.njit(cache=True, inline="always")
def _start3(s, c, n1, m_i):
    """:func:`_start` and the z components (3-D)."""
    _start(s, c, n1, m_i)
    s.vrz[:] = 0.0
    for k in range(n1):
        s.udz[k] = s.uz[k] * c.dt
    if c.single:
        for k in range(n1):
            s.udz32[k] = np.float32(s.udz[k])


@numba.njit(cache=True, inline="always")
def _fold32(E, s, c, n1):
    """Fold the float32 pair sums and penalty codes into ``E`` (= ``s.E``, passed as an array:
    the loop then runs as fast as on a local) and ``s.pen``."""
    if c.single:
        for k in range(n1):
            E[k] += np.float64(s.E32[k])
            s.pen[k] = max(s.pen[k], np.float64(s.pen32[k]))


@numba.njit(cache=True, inline="always")
def _penalise(E, s, c, penalised, n1):
    """Apply the penalty codes to ``E`` (= ``s.E``): pen[k] 0 none, 1 the out-of-range
    penalty, 2 the anchor penalty."""
    if penalised:
        for k in range(n1):
            if s.pen[k] > 1.5:
                E[k] = c.anchor_penalty
            elif s.pen[k] > 0.0:
                E[k] = c.penalty


@numba.njit(cache=True, inline="always")
def _wall_term(c):
    """The wall term's constants (:data:`.arena.WallTerm`) of the controller ``c``."""
    return WallTerm(c.dt, c.wall_r, c.wall_step, c.A, c.B, c.C, c.wall_q * c.K, c.wall_scale)


@numba.njit(cache=True, inline="always")
def _finish(row, s, c, sp, ti, consensus, penalised, n1):
    """Fold the float32 pair sums into ``s.E``, then add the kinetic term, apply the penalty
    codes and add the wall term (``sp``: the :data:`.records.Sampler` tables)."""
    mass = sp.mass
    E = s.E
    _fold32(E, s, c, n1)
    _kinetic_term(s, c, consensus, mass[ti], n1)
    _penalise(E, s, c, penalised, n1)
    # wall term, added after the pair and kinetic sum (H = U_st + U_s; addition commutes)
    wall_energy(c.arena, sp.arena_params, row, own_size(mass.shape[0]), s.ux, s.uy,
                _wall_term(c), E)


@numba.njit(cache=True, inline="always")
def _finish3(row, s, c, sp, ti, consensus, penalised, n1):
    """:func:`_finish` in 3-D (the kinetic term of 3-D vectors, the cube's disc walls)."""
    mass = sp.mass
    E = s.E
    _fold32(E, s, c, n1)
    _kinetic_term3(s, c, consensus, mass[ti], n1)
    _penalise(E, s, c, penalised, n1)
    wall_energy3(row, own_size(mass.shape[0], 3), s.ux, s.uy, s.uz, _wall_term(c), E)


@numba.njit(cache=True, error_model="numpy")
def _energies(row, s, c, sp):
    """H_i(u) into ``s.E`` for every candidate velocity (s.ux[k], s.uy[k]) of the robot whose
    row is ``row``.

    ``s``: :func:`_scratch` arrays of the candidates' length (no robot allocates); ``c``: the
    :class:`Controller` record; ``sp``: the :data:`.records.Sampler` tables (masses, the pair
    table, the arena's parameters). The loop over the neighbours stays here, with the float32
    pair loop written out
    (see :func:`_pair_terms`): in helpers of their own it measured 5-15 % slower.
    """
    mass, pair = sp.mass, sp.pair
    S = mass.shape[0]
    nb = own_size(S) + c.n_wall
    stride = nbr_stride(S)
    k_slots = (row.shape[0] - nb) // stride
    n1 = s.ux.shape[0]
    vx = np.float64(row[0])
    vy = np.float64(row[1])
    ti = _one_hot_type(row, OWN_TYPE, S)
    sat_i = row[own_size(S) - 1] > 0.5
    band_possible = c.safezone < c.lam
    _start(s, c, n1, mass[ti])
    f = np.float32
    l32, l64 = _lanes(c)
    consensus = False
    penalised = False
    for sl in range(k_slots):
        b = nb + sl * stride
        if row[b + NBR_MASK] < 0.5:
            break
        tj, bonded, I, pscale, code = _slot(row, b + NBR_TYPE, pair, ti, sat_i, S)
        # p − p_j = (q_i − q_j) + (u − v_j)·dt, with q_j − q_i and v_j − v_i observed
        vjx = vx + np.float64(row[b + NBR_DVX])
        vjy = vy + np.float64(row[b + NBR_DVY])
        cx = -np.float64(row[b + NBR_DX]) - vjx * c.dt
        cy = -np.float64(row[b + NBR_DY]) - vjy * c.dt
        attracting = I > 0.0  # then also flag candidates that would leave it beyond λ
        if c.single:  # float32 pair terms, twice the SIMD lanes: _pair_terms written out, the
            # faster form (measured: see _pair_terms); two loops, neither tests `attracting`
            cx32 = f(cx)
            cy32 = f(cy)
            qk32 = f(-I) * f(c.K)
            ps32 = f(pscale)
            code32 = f(code)
            if attracting:
                for k in range(n1):
                    dx = cx32 + s.udx32[k]
                    dy = cy32 + s.udy32[k]
                    d = ps32 * (math.sqrt(dx * dx + dy * dy) + l32.eps)
                    s.E32[k] += phi(l32.phs * d, qk32, l32.A, l32.B, l32.C, l32.one)
                    s.pen32[k] = max(s.pen32[k], code32 if d > l32.lam else l32.zero)
            else:  # no penalty to flag
                for k in range(n1):
                    dx = cx32 + s.udx32[k]
                    dy = cy32 + s.udy32[k]
                    d = ps32 * (math.sqrt(dx * dx + dy * dy) + l32.eps)
                    s.E32[k] += phi(l32.phs * d, qk32, l32.A, l32.B, l32.C, l32.one)
        else:
            _pair_terms((cx, cy, -I * c.K, pscale, code), attracting, s, n1, l64)
        penalised = penalised or attracting
        if c.kin_bonded:
            if bonded:
                consensus = True
                _consensus_all(vjx, vjy, mass[tj], s, n1)
        elif band_possible and attracting:
            consensus = True
            _consensus_band((cx, cy), (vjx, vjy), mass[tj], pscale, s, c, n1)
    _finish(row, s, c, sp, ti, consensus, penalised, n1)


@numba.njit(cache=True, inline="always")
def _proposals(row, key, c, s, z, zbits, n1):
    """Chain state 0 = the robot's current velocity as stored, then n1 − 1 proposals
    sat(v + σ·n) all centred on it, into ``s.ux``/``s.uy``; the padding past n1 copies
    state 0."""
    vx = np.float64(row[0])
    vy = np.float64(row[1])
    s.ux[0] = vx
    s.uy[0] = vy
    fill_normals(key, z, zbits)
    for k in range(1, n1):
        px, py = saturate(vx + c.sigma * z[2 * k - 2], vy + c.sigma * z[2 * k - 1], c.vmax,
                          c.l2)
        s.ux[k] = px
        s.uy[k] = py
    for k in range(n1, s.ux.shape[0]):
        s.ux[k] = vx
        s.uy[k] = vy


@numba.njit(cache=True, inline="always")
def _chain(ux, uy, E, thr, c, n1):
    """The Metropolis–Hastings chain over the precomputed energies ``E`` with thresholds
    ``thr`` = −ln U; returns sat(mean of the chain states from ``c.burn`` on, v_max)."""
    cur_x = ux[0]
    cur_y = uy[0]
    cur_e = E[0]
    sx = 0.0
    sy = 0.0
    if c.burn == 0:
        sx += cur_x
        sy += cur_y
    # accept iff dE < 0 or U_k < exp(-dE/T), i.e. iff dE < T·(−ln U_k) (−ln U_k > 0)
    for k in range(1, n1):
        if E[k] - cur_e < c.temp * thr[k]:
            cur_x = ux[k]
            cur_y = uy[k]
            cur_e = E[k]
        if k >= c.burn:
            sx += cur_x
            sy += cur_y
    cnt = n1 - c.burn
    return saturate(sx / cnt, sy / cnt, c.vmax, c.l2)


# ---- the same energy in 3-D (world.dim 3): the z components added, the rules unchanged -----

@numba.njit(cache=True, inline="always")
def _pair_terms3(nbr, attracting, ud, E, pen, n1, ln):
    """:func:`_pair_terms` in 3-D: ``nbr`` = (cx, cy, cz, Q·K, pscale, penalty code) in the
    lanes' precision (``ln``), ``ud`` = the candidates' displacements (x, y, z) and ``E``,
    ``pen`` the sums, all arrays of that precision."""
    cx, cy, cz, qk, pscale, code = nbr
    udx, udy, udz = ud
    if attracting:
        for k in range(n1):
            dx = cx + udx[k]
            dy = cy + udy[k]
            dz = cz + udz[k]
            d = pscale * (math.sqrt(dx * dx + dy * dy + dz * dz) + ln.eps)
            E[k] += phi(ln.phs * d, qk, ln.A, ln.B, ln.C, ln.one)
            pen[k] = max(pen[k], code if d > ln.lam else ln.zero)
    else:
        for k in range(n1):
            dx = cx + udx[k]
            dy = cy + udy[k]
            dz = cz + udz[k]
            d = pscale * (math.sqrt(dx * dx + dy * dy + dz * dz) + ln.eps)
            E[k] += phi(ln.phs * d, qk, ln.A, ln.B, ln.C, ln.one)


@numba.njit(cache=True, inline="always")
def _consensus3(rel, vj, mj, pscale, band, s, c, n1):
    """A neighbour in the consensus, 3-D: for every candidate (``band`` false: the "bonded"
    rule) or for those that leave it in the band safezone < d < λ (the code's rule)."""
    cx, cy, cz = rel
    vjx, vjy, vjz = vj
    for k in range(n1):
        inband = True
        if band:
            dx = cx + s.udx[k]
            dy = cy + s.udy[k]
            dz = cz + s.udz[k]
            d = pscale * (math.sqrt(dx * dx + dy * dy + dz * dz) + 1.0e-9)
            inband = (d < c.lam) and (d > c.safezone)
        s.vrx[k] += (vjx - s.ux[k]) if inband else 0.0
        s.vry[k] += (vjy - s.uy[k]) if inband else 0.0
        s.vrz[k] += (vjz - s.uz[k]) if inband else 0.0
        s.msum[k] += mj if inband else 0.0


@numba.njit(cache=True, inline="always")
def _kinetic_term3(s, c, consensus, m_i, n1):
    """:func:`_kinetic_term` in 3-D."""
    E, ux, uy, uz = s.E, s.ux, s.uy, s.uz
    vmax, l2 = c.vmax, c.l2
    if consensus:
        for k in range(n1):
            gx, gy, gz = saturate3(s.vrx[k], s.vry[k], s.vrz[k], 1.0, l2)
            m = s.msum[k]
            E[k] += 0.5 * m * (gx * gx + gy * gy + gz * gz + 1.0e-9) + \
                0.5 * m * (vmax - (ux[k] * ux[k] + uy[k] * uy[k] + uz[k] * uz[k]))
    else:
        e0 = 0.5 * m_i * (0.0 * 0.0 + 0.0 * 0.0 + 0.0 * 0.0 + 1.0e-9)
        for k in range(n1):
            E[k] += e0 + 0.5 * m_i * (vmax - (ux[k] * ux[k] + uy[k] * uy[k] + uz[k] * uz[k]))


@numba.njit(cache=True, error_model="numpy")
def _energies3(row, s, c, sp):
    """:func:`_energies` of a 3-D row (the slot fields ``NBR3_*``): H_i(u) into ``s.E`` for
    every candidate (s.ux[k], s.uy[k], s.uz[k])."""
    mass, pair = sp.mass, sp.pair
    S = mass.shape[0]
    own = own_size(S, 3)
    nb = own + c.n_wall
    stride = nbr_stride(S, 3)
    k_slots = (row.shape[0] - nb) // stride
    n1 = s.ux.shape[0]
    vx = np.float64(row[0])
    vy = np.float64(row[1])
    vz = np.float64(row[2])
    ti = _one_hot_type(row, OWN3_TYPE, S)
    sat_i = row[own - 1] > 0.5
    band_possible = c.safezone < c.lam
    _start3(s, c, n1, mass[ti])
    f = np.float32
    l32, l64 = _lanes(c)
    consensus = False
    penalised = False
    for sl in range(k_slots):
        b = nb + sl * stride
        if row[b + NBR_MASK] < 0.5:
            break
        tj, bonded, I, pscale, code = _slot(row, b + NBR3_TYPE, pair, ti, sat_i, S)
        vjx = vx + np.float64(row[b + NBR3_DVX])
        vjy = vy + np.float64(row[b + NBR3_DVY])
        vjz = vz + np.float64(row[b + NBR3_DVZ])
        cx = -np.float64(row[b + NBR3_DX]) - vjx * c.dt
        cy = -np.float64(row[b + NBR3_DY]) - vjy * c.dt
        cz = -np.float64(row[b + NBR3_DZ]) - vjz * c.dt
        attracting = I > 0.0
        if c.single:
            _pair_terms3((f(cx), f(cy), f(cz), f(-I) * f(c.K), f(pscale), f(code)), attracting,
                         (s.udx32, s.udy32, s.udz32), s.E32, s.pen32, n1, l32)
        else:
            _pair_terms3((cx, cy, cz, -I * c.K, pscale, code), attracting,
                         (s.udx, s.udy, s.udz), s.E, s.pen, n1, l64)
        penalised = penalised or attracting
        if c.kin_bonded:
            if bonded:
                consensus = True
                _consensus3((cx, cy, cz), (vjx, vjy, vjz), mass[tj], pscale, False, s, c, n1)
        elif band_possible and attracting:
            consensus = True
            _consensus3((cx, cy, cz), (vjx, vjy, vjz), mass[tj], pscale, True, s, c, n1)
    _finish3(row, s, c, sp, ti, consensus, penalised, n1)


@numba.njit(cache=True, inline="always")
def _proposals3(row, key, c, s, z, zbits, n1):
    """:func:`_proposals` in 3-D: proposal k takes the normals z[3k − 3 .. 3k − 1]."""
    vx = np.float64(row[0])
    vy = np.float64(row[1])
    vz = np.float64(row[2])
    s.ux[0] = vx
    s.uy[0] = vy
    s.uz[0] = vz
    fill_normals(key, z, zbits)
    sg = c.sigma
    for k in range(1, n1):
        px, py, pz = saturate3(vx + sg * z[3 * k - 3], vy + sg * z[3 * k - 2],
                               vz + sg * z[3 * k - 1], c.vmax, c.l2)
        s.ux[k] = px
        s.uy[k] = py
        s.uz[k] = pz
    for k in range(n1, s.ux.shape[0]):
        s.ux[k] = vx
        s.uy[k] = vy
        s.uz[k] = vz


@numba.njit(cache=True, inline="always")
def _chain3(s, thr, c, n1):
    """:func:`_chain` in 3-D: sat(mean of the chain states from ``c.burn`` on, v_max)."""
    ux, uy, uz, E = s.ux, s.uy, s.uz, s.E
    cur = 0
    sx = 0.0
    sy = 0.0
    sz = 0.0
    if c.burn == 0:
        sx += ux[0]
        sy += uy[0]
        sz += uz[0]
    for k in range(1, n1):
        if E[k] - E[cur] < c.temp * thr[k]:
            cur = k
        if k >= c.burn:
            sx += ux[cur]
            sy += uy[cur]
            sz += uz[cur]
    cnt = n1 - c.burn
    return saturate3(sx / cnt, sy / cnt, sz / cnt, c.vmax, c.l2)


@numba.njit(cache=True, inline="always")
def _buffers(n1, D):
    """The sampler's per-robot arrays for n1 chain states in D dimensions besides the scratch:
    the thresholds and their bits, the normals and their bits; and the scratch's length, n1
    padded to a multiple of 8 (the extra candidates copy candidate 0 and are never used: the
    SIMD loops then have no scalar remainder)."""
    return (np.empty(n1), np.empty(n1), np.empty(n1, np.int64), np.empty(D * (n1 - 1)),
            np.empty(D * (n1 - 1), np.uint64), (n1 + 7) // 8 * 8)


@numba.njit(cache=True, error_model="numpy")
def _gibbs3(obs, robot_ids, step, seed, sp):
    """:func:`gibbs_velocities` of 3-D rows: velocities (n, 3)."""
    c = controller_record(sp.fparams, sp.iparams)
    n = obs.shape[0]
    n1 = c.n_iter + 1
    thr, fbits, expo, z, zbits, m = _buffers(n1, 3)
    s = _scratch3(m)
    out = np.empty((n, 3))
    for i in range(n):
        row = obs[i]
        key = robot_key(seed, STREAM_MH, step, robot_ids[i])
        _proposals3(row, key, c, s, z, zbits, n1)
        _energies3(row, s, c, sp)
        fill_neg_log_uniforms(key, thr, fbits, expo)
        out[i, 0], out[i, 1], out[i, 2] = _chain3(s, thr, c, n1)
    return out


@numba.njit(cache=True, error_model="numpy")
def gibbs_velocities(obs, robot_ids, step, seed, sp):
    """New velocities (n, D) float64 from observation rows (n, obs_size) float32 (D: the
    controller's ``dim``, 2 or 3).

    ``sp`` (:data:`.records.Sampler`, :func:`sampler_tables`): the float/int parameters of
    :func:`controller_params`, the species tables' masses (S,) and pair table (P, S, S), and
    the arena's parameters (:mod:`.arena`).

    ``robot_ids`` and ``step`` key each robot's random draws (with ``seed``), so a robot's new
    velocity depends only on its own row, its id, the step and the seed.
    """
    if sp.iparams[I_DIM] == 3:
        return _gibbs3(obs, robot_ids, step, seed, sp)
    c = controller_record(sp.fparams, sp.iparams)
    n = obs.shape[0]
    n1 = c.n_iter + 1
    thr, fbits, expo, z, zbits, m = _buffers(n1, 2)
    s = _scratch(m)
    out = np.empty((n, 2))
    for i in range(n):
        row = obs[i]
        key = robot_key(seed, STREAM_MH, step, robot_ids[i])
        _proposals(row, key, c, s, z, zbits, n1)
        _energies(row, s, c, sp)
        fill_neg_log_uniforms(key, thr, fbits, expo)
        nx, ny = _chain(s.ux, s.uy, s.E, thr, c, n1)
        out[i, 0] = nx
        out[i, 1] = ny
    return out


def proposal_energies(obs_row, velocities, config) -> np.ndarray:
    """H_i(u) for candidate velocities ``velocities`` (m, D) of the robot observing ``obs_row``
    (D = the config's ``world.dim``).

    The energy the sampler minimises, exposed for study and testing: ``obs_row`` is one row of
    :meth:`Simulator.observations`; the result has one energy per candidate.
    """
    row = np.ascontiguousarray(obs_row, dtype=np.float32)
    u = np.ascontiguousarray(velocities, dtype=np.float64)
    D = config.world.dim
    if u.ndim != 2 or u.shape[1] != D or u.shape[0] < 1:
        raise ValueError(f"proposal_energies: velocities must be (m, {D}), found {u.shape}; "
                         f"fix: pass one velocity row of {D} components per candidate")
    s = _scratch3(u.shape[0]) if D == 3 else _scratch(u.shape[0])
    s.ux[:] = u[:, 0]
    s.uy[:] = u[:, 1]
    c = controller_record(*controller_params(config))
    if D == 3:
        s.uz[:] = u[:, 2]
        _energies3(row, s, c, sampler_tables(config))
    else:
        _energies(row, s, c, sampler_tables(config))
    return s.E
