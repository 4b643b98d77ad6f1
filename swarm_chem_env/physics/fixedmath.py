"""Transcendental functions whose results are fixed: the same bits on every x86-64 machine.

``math.exp``, ``np.log``, ``math.atan2`` and friends are not one function: glibc picks an FMA or
an SSE2 variant of its ``exp``/``log``/``sin`` at load time by CPU features, numpy has its own
AVX-512 ``exp``/``log``/``sin``/``cos`` for float64 that it uses only where the CPU has AVX-512,
and none of these is correctly rounded, so the variants disagree in the last bit now and then.
One such bit in a ziggurat table or a heading is enough to send a chaotic swarm elsewhere
(issue 13: four presets' pinned trajectories differed between an AVX-512 and an AVX2 machine).

Every function here is built from IEEE-754 basic arithmetic (+ − × ÷, which are correctly
rounded, hence identical everywhere), ``math.floor``, and the exact bit operations
``math.frexp`` / ``math.ldexp`` / ``math.copysign`` — nothing whose result may depend on who
computes it. numba compiles them without FMA contraction (no ``fastmath`` anywhere in this
package), and the pure-Python ``.py_func`` of each gives the same bits as the compiled one.

======================  ========================================================  ==========
function                method                                                    accuracy
======================  ========================================================  ==========
:func:`exp`             x = k·ln2 + r (Cody–Waite, ln2 in two parts), |r| ≤ ln2/2,  ≤ 2 ulp
                        Taylor polynomial of eʳ − 1 to r¹³, then ldexp(·, k)
:func:`log`             x = 2ᵉ·m, m ∈ [√½, √2), ln m = 2·atanh(s), s = (m−1)/(m+1),  ≤ 2 ulp
                        odd series to s²¹ (:func:`log_reduced`, shared with the
                        vectorised −ln U of :mod:`.rng`)
:func:`sin`/:func:`cos`  x = k·π/2 + r (π/2 in three parts of 33 bits: exact for    ≤ 2 ulp
                        \\|x\\| < 2²⁰), Taylor polynomials on \\|r\\| ≤ π/4
:func:`atan2`           t = min/max of \\|y\\|, \\|x\\| in [0, 1], t = c + δ with c =  ≤ 2 ulp
                        j/8, atan t = atan c + atan((t − c)/(1 + t·c)), series
                        to the 15th power; then the octant
======================  ========================================================  ==========

The accuracies are tested against ``math`` (``tests/test_fixedmath.py``) over the ranges the
simulator uses. The Taylor coefficients are 1/n! and 1/(2n+1) written as divisions, which Python
evaluates exactly rounded once at import; the split constants (π/2, ln 2, atan(j/8)) are hex
literals. Not covered: sin/cos beyond \\|x\\| ≥ 2²⁰ (the simulator's angles are wrapped to
[−π, π)); ``atan2`` of infinities.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["exp", "log", "log_py", "log_reduced", "sin", "cos", "sincos", "sincos_array", "atan2",
           "PI"]

# ---- constants: hex literals (exact) and exactly rounded quotients -----------------------------
PI = float.fromhex("0x1.921fb54442d18p+1")
_PI_LO = float.fromhex("0x1.1a62633145c07p-53")
_PIO2_HI = float.fromhex("0x1.921fb54442d18p+0")
_PIO2_LO = float.fromhex("0x1.1a62633145c07p-54")
# π/2 = _P1 + _P2 + _P3 to ~130 bits; _P1 and _P2 have 33 significant bits, so k·_P1 and k·_P2
# are exact for |k| < 2^20
_P1 = float.fromhex("0x1.921fb54400000p+0")
_P2 = float.fromhex("0x1.0b4611a600000p-34")
_P3 = float.fromhex("0x1.3198a2e037073p-69")
_TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
# ln 2 = _LN2_HI + _LN2_LO, _LN2_HI with 32 bits (k·_LN2_HI exact for |k| < 2^21)
_LN2_HI = float.fromhex("0x1.62e42fee00000p-1")
_LN2_LO = float.fromhex("0x1.a39ef35793c76p-33")
_INV_LN2 = float.fromhex("0x1.71547652b82fep+0")
_SQRT_HALF = float.fromhex("0x1.6a09e667f3bcdp-1")  # nearest double to √½
_EXP_MAX = 709.782712893384  # above: overflow to inf
_EXP_MIN = -745.1332191019412  # below: underflow to 0
# atan(j/8) for j = 0..8, each as hi + lo
_ATAN_HI = np.array([float.fromhex(h) for h in (
    "0x0.0p+0", "0x1.fd5ba9aac2f6ep-4", "0x1.f5b75f92c80ddp-3", "0x1.6f61941e4def1p-2",
    "0x1.dac670561bb4fp-2", "0x1.1e00babdefeb4p-1", "0x1.4978fa3269ee1p-1",
    "0x1.700a7c5784634p-1", "0x1.921fb54442d18p-1")])
_ATAN_LO = np.array([float.fromhex(h) for h in (
    "0x0.0p+0", "-0x1.cd37686760c17p-59", "0x1.8ab6e3cf7afbdp-57", "-0x1.c63aae6f6e918p-56",
    "0x1.a2b7f222f65e2p-56", "-0x1.928df287a668fp-58", "0x1.2419a87f2a458p-56",
    "-0x1.8c34d25aadef6p-56", "0x1.1a62633145c07p-55")])

# Taylor coefficients 1/n!
_F2, _F3, _F4, _F5, _F6, _F7 = 1 / 2, 1 / 6, 1 / 24, 1 / 120, 1 / 720, 1 / 5040
_F8, _F9, _F10, _F11 = 1 / 40320, 1 / 362880, 1 / 3628800, 1 / 39916800
_F12, _F13, _F14 = 1 / 479001600, 1 / 6227020800, 1 / 87178291200
_F15, _F16, _F17, _F18 = 1 / 1307674368000, 1 / 20922789888000, 1 / 355687428096000, \
    1 / 6402373705728000


@numba.njit(cache=True, inline="always")
def exp(x):
    """eˣ for float64 x, with the same bits everywhere (≤ 2 ulp from the exact value)."""
    if x != x:
        return x
    if x > _EXP_MAX:
        return math.inf
    if x < _EXP_MIN:
        return 0.0
    k = math.floor(x * _INV_LN2 + 0.5)
    r = (x - k * _LN2_HI) - k * _LN2_LO
    p = _F13
    p = p * r + _F12
    p = p * r + _F11
    p = p * r + _F10
    p = p * r + _F9
    p = p * r + _F8
    p = p * r + _F7
    p = p * r + _F6
    p = p * r + _F5
    p = p * r + _F4
    p = p * r + _F3
    p = p * r + _F2
    em1 = r + r * r * p  # eʳ − 1
    return math.ldexp(1.0 + em1, int(k))


@numba.njit(cache=True, inline="always")
def log_reduced(m, e):
    """ln(2ᵉ·m) for m in [√½, √2) (float64 m, e): the reduced logarithm every log here uses."""
    t = (m - 1.0) / (m + 1.0)
    t2 = t * t
    p = 1.0 / 21.0
    p = p * t2 + 1.0 / 19.0
    p = p * t2 + 1.0 / 17.0
    p = p * t2 + 1.0 / 15.0
    p = p * t2 + 1.0 / 13.0
    p = p * t2 + 1.0 / 11.0
    p = p * t2 + 1.0 / 9.0
    p = p * t2 + 1.0 / 7.0
    p = p * t2 + 1.0 / 5.0
    p = p * t2 + 1.0 / 3.0
    p = p * t2 + 1.0
    return e * _LN2_HI + (e * _LN2_LO + 2.0 * t * p)


@numba.njit(cache=True, inline="always")
def log(x):
    """ln x for float64 x (−inf at 0, nan below 0, inf at inf), the same bits everywhere."""
    if x != x or x < 0.0:
        return math.nan
    if x == 0.0:
        return -math.inf
    if x == math.inf:
        return x
    m, e = math.frexp(x)  # exact: x = m·2^e, m in [0.5, 1)
    if m < _SQRT_HALF:
        m = m * 2.0
        e -= 1
    return log_reduced(m, np.float64(e))


def log_py(x: float) -> float:
    """:func:`log` in pure Python (the same bits, no compiled call): for tables built at import,
    which would otherwise load the compiled kernels just to start."""
    if x != x or x < 0.0:
        return math.nan
    if x == 0.0 or x == math.inf:
        return -math.inf if x == 0.0 else x
    m, e = math.frexp(x)
    if m < _SQRT_HALF:
        m, e = m * 2.0, e - 1
    return log_reduced.py_func(m, float(e))


@numba.njit(cache=True, inline="always")
def _sin_poly(r):
    r2 = r * r
    p = -_F17
    p = p * r2 + _F15
    p = p * r2 - _F13
    p = p * r2 + _F11
    p = p * r2 - _F9
    p = p * r2 + _F7
    p = p * r2 - _F5
    p = p * r2 + _F3
    return r - r * r2 * p


@numba.njit(cache=True, inline="always")
def _cos_poly(r):
    r2 = r * r
    p = _F18
    p = p * r2 - _F16
    p = p * r2 + _F14
    p = p * r2 - _F12
    p = p * r2 + _F10
    p = p * r2 - _F8
    p = p * r2 + _F6
    p = p * r2 - _F4
    p = p * r2 + _F2
    return 1.0 - r2 * p


@numba.njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) for float64 |x| < 2²⁰, the same bits everywhere."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _P1) - k * _P2) - k * _P3
    s = _sin_poly(r)
    c = _cos_poly(r)
    q = int(k) & 3
    if q == 0:
        return s, c
    if q == 1:
        return c, -s
    if q == 2:
        return -s, -c
    return -c, s


@numba.njit(cache=True, inline="always")
def sin(x):
    """sin x (see :func:`sincos`)."""
    return sincos(x)[0]


@numba.njit(cache=True, inline="always")
def cos(x):
    """cos x (see :func:`sincos`)."""
    return sincos(x)[1]


@numba.njit(cache=True, inline="always")
def atan2(y, x):
    """The angle of (x, y) in [−π, π], as ``math.atan2`` (signed zeros included), the same bits
    everywhere; finite arguments."""
    ax = abs(x)
    ay = abs(y)
    if ax == 0.0 and ay == 0.0:
        a = PI if math.copysign(1.0, x) < 0.0 else 0.0
        return math.copysign(a, y)
    swap = ay > ax
    t = ax / ay if swap else ay / ax  # in [0, 1]
    j = int(math.floor(t * 8.0 + 0.5))
    c = j * 0.125
    u = (t - c) / (1.0 + t * c)  # |u| ≤ 1/16
    u2 = u * u
    p = -1.0 / 15.0
    p = p * u2 + 1.0 / 13.0
    p = p * u2 - 1.0 / 11.0
    p = p * u2 + 1.0 / 9.0
    p = p * u2 - 1.0 / 7.0
    p = p * u2 + 1.0 / 5.0
    p = p * u2 - 1.0 / 3.0
    a = _ATAN_HI[j] + (_ATAN_LO[j] + (u + u * u2 * p))  # atan t, in [0, π/4]
    if math.copysign(1.0, x) < 0.0:  # π/2 + a, or π − a
        a = _PIO2_HI + (_PIO2_LO + a) if swap else PI + (_PI_LO - a)
    elif swap:  # π/2 − a
        a = _PIO2_HI + (_PIO2_LO - a)
    return math.copysign(a, y)


@numba.njit(cache=True)
def sincos_array(x):
    """(sin x, cos x) elementwise for a 1-D float64 array, as :func:`sincos`."""
    s = np.empty(x.shape[0])
    c = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])
    return s, c
