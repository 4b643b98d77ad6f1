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

__all__ = [
    "phi",
    "coulomb_buckingham",
    "buckingham_coefficients",
    "interaction_strength",
    "interaction_matrices",
]


def buckingham_coefficients(epsilon=0.04, epsilon0=0.04, r0=0.8, alpha=1.0):
    """(a, b, c, k) with Φ(r; Q) = a + b·r + c·r⁻⁶ + k·Q/r — the expanded form the kernels use."""
    a = epsilon * (6.0 / (alpha - 6.0)) * math.exp(alpha)
    b = -a / r0
    c = -epsilon * (alpha / (alpha - 6.0)) * r0**6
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
    return out[0], out[1], out[2]
