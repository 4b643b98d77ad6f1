"""The Coulomb–Buckingham pair potential (paper Eq. 7) and the interaction strengths.

Φ(r; Q) = ε [ 6/(α−6) · e^α · (1 − r/r0) − α/(α−6) · (r0/r)^6 ] + Q / (4π ε0 r)

exactly as the authors code it (spec §2.4): the "exponential" is e^α times (1 − r/r0), linear in
r, and with α = 1 the r⁻⁶ term is repulsive. With the code's constants (ε = ε0 = 0.04, r0 = 0.8,
α = 1): Φ(r; Q) = −0.130478 + 0.163097 r + 0.00209715 r⁻⁶ + 1.989437 Q / r.

A pair (i, j) at scaled distance d contributes Φ(d; Q = −I_ij): positive interaction strength
I attracts. :func:`interaction_strength` gives I_ij from the bond state, and
:func:`interaction_matrices` lifts it to ``[n_species, n_species]`` matrices.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import fixedmath

__all__ = [
    "phi",
    "coulomb_buckingham",
    "buckingham_coefficients",
    "interaction_strength",
    "interaction_matrices",
    "pair_table",
    "P_I_NONBONDED", "P_I_BONDED_SAME", "P_I_BONDED_DIFF", "P_SCALE_NONBONDED", "P_SCALE_BONDED",
    "P_PENALTY_CODE",
]

# rows of the pair table (pair_table): interaction strengths, distance scales, penalty code
(P_I_NONBONDED, P_I_BONDED_SAME, P_I_BONDED_DIFF, P_SCALE_NONBONDED, P_SCALE_BONDED,
 P_PENALTY_CODE, P_SIZE) = range(7)


def buckingham_coefficients(epsilon=0.04, epsilon0=0.04, r0=0.8, alpha=1.0):
    """(a, b, c, k) with Φ(r; Q) = a + b·r + c·r⁻⁶ + k·Q/r — the expanded form the kernels use."""
    # the fixed exp and r0⁶ by multiplication: libm's exp/pow differ by CPU in the last bit
    a = epsilon * (6.0 / (alpha - 6.0)) * fixedmath.exp.py_func(alpha)
    b = -a / r0
    r0_3 = r0 * r0 * r0
    c = -epsilon * (alpha / (alpha - 6.0)) * (r0_3 * r0_3)
    k = 1.0 / (4.0 * math.pi * epsilon0)
    return a, b, c, k


@numba.njit(cache=True, inline="always")
def phi(d, qk, A, B, C, one):
    """Φ(d; Q) = A + B·d + C·d⁻⁶ + qk/d with ``qk`` = Q·K: the one implementation of the
    Coulomb–Buckingham function, used by every kernel (inlined) and by
    :func:`coulomb_buckingham`. ``one`` is 1 in the arithmetic's precision (float32 or float64),
    so that the float32 pair loop stays in float32."""
    inv = one / d
    inv2 = inv * inv
    return A + B * d + C * (inv2 * inv2 * inv2) + qk * inv


def coulomb_buckingham(r, q, epsilon=0.04, epsilon0=0.04, r0=0.8, alpha=1.0):
    """Φ(r; Q) of the paper's Eq. 7 as coded, from :func:`buckingham_coefficients` and
    :func:`phi`; broadcasts over numpy arrays."""
    r = np.asarray(r, dtype=np.float64)
    if np.any(r <= 0):
        raise ValueError(f"coulomb_buckingham: expected distances r > 0, found min {r.min()}")
    A, B, C, K = buckingham_coefficients(epsilon, epsilon0, r0, alpha)
    return phi.py_func(r, np.asarray(q, dtype=np.float64) * K, A, B, C, 1.0)


def interaction_strength(ti, tj, ci, cj, bonded, same_bounded, mode, nonbonded, h_strength,
                         h_type, bonded_factor):
    """I_ij (spec §2.4): mode 0 = code rules, 1 = paper text.

    code: −0.5 by default; +7 if either robot is hydrogen; c_i c_j (× 5/3 when both robots'
    saturation flags agree) if j is in i's bond partition, overriding the others.
    paper: +|c_i c_j| if bonded (attract), −|c_i c_j| otherwise (repel).
    """
    if mode == 1:
        return abs(ci * cj) if bonded else -abs(ci * cj)
    if bonded:
        return ci * cj * (bonded_factor if same_bounded else 1.0)
    if h_type >= 0 and (ti == h_type or tj == h_type):
        return h_strength
    return nonbonded


def interaction_matrices(config):
    """The one place the interaction rule is applied; the kernels read these matrices.

    ``(nonbonded, bonded_same, bonded_diff)`` — I for every species pair, ``(S, S)`` each.

    ``bonded_same`` applies when both robots' saturation flags agree, ``bonded_diff`` otherwise.
    """
    c = config.controller
    S = config.n_species
    mode = 1 if c.interaction == "paper" else 0
    h = -1 if c.hydrogen_type is None else c.hydrogen_type
    out = np.zeros((3, S, S))
    for i, si in enumerate(config.species):
        for j, sj in enumerate(config.species):
            args = (si.charge, sj.charge)
            for m, (bonded, same) in enumerate(((False, True), (True, True), (True, False))):
                out[m, i, j] = interaction_strength(i, j, *args, bonded, same, mode,
                                                    c.nonbonded_strength, c.hydrogen_strength, h,
                                                    c.bonded_factor)
    factor = c.anchor_bonded_factor
    if factor is not None:  # the Gazebo rule: I = c_i c_anchor · factor when bonded to an anchor
        for i, si in enumerate(config.species):
            for j, sj in enumerate(config.species):
                if si.anchor or sj.anchor:
                    out[1, i, j] = out[2, i, j] = si.charge * sj.charge * factor
    return out[0], out[1], out[2]


def pair_table(config) -> np.ndarray:
    """Everything the energy reads per species pair (i, j), ``(P_SIZE, S, S)`` float64:

    ===================  =====================================================================
    row                  value
    ===================  =====================================================================
    ``P_I_NONBONDED``    I_ij, j not in i's partition (:func:`interaction_matrices`)
    ``P_I_BONDED_SAME``  I_ij, bonded, both saturation flags equal
    ``P_I_BONDED_DIFF``  I_ij, bonded, flags differ
    ``P_SCALE_*``        the distance scale s of the pair term Φ(phi_scale · s·(r + 1e-9)):
                         ``pair_scale`` (non-bonded), ``pair_scale_bonded`` (bonded; towards an
                         anchor ``pair_scale_anchor``); the numerical model uses 0.7 for all
    ``P_PENALTY_CODE``   1: the out-of-range penalty, 2: the anchor penalty (j is an anchor and
                         ``anchor_penalty`` is set)
    ===================  =====================================================================
    """
    c = config.controller
    S = config.n_species
    out = np.zeros((P_SIZE, S, S))
    out[P_I_NONBONDED], out[P_I_BONDED_SAME], out[P_I_BONDED_DIFF] = interaction_matrices(config)
    bonded = c.pair_scale if c.pair_scale_bonded is None else c.pair_scale_bonded
    to_anchor = bonded if c.pair_scale_anchor is None else c.pair_scale_anchor
    out[P_SCALE_NONBONDED] = c.pair_scale
    for j, sj in enumerate(config.species):
        out[P_SCALE_BONDED, :, j] = to_anchor if sj.anchor else bonded
        out[P_PENALTY_CODE, :, j] = 2.0 if (sj.anchor and c.anchor_penalty is not None) else 1.0
    return out
