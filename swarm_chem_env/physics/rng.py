"""Counter-based random numbers: every draw is a pure function of (seed, stream, step, robot, draw).

The authors' code seeds its Gaussian generators from the wall clock at every call, so no run can
be replayed (spec §2.5). Here a draw is ``splitmix64`` applied to a key built from the seed, a
stream tag, the iteration, the robot id and the draw index: the same seed gives the same
trajectory bit for bit, whatever the thread count or the order in which robots are processed, and
any robot-step can be recomputed alone (which is what lets the Gibbs policy reproduce the
built-in controller exactly).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import fixedmath

__all__ = ["STREAM_INIT", "STREAM_MH", "STREAM_HEADING", "robot_key", "uniform", "uniforms",
           "normal", "normals", "fill_neg_log_uniforms"]

STREAM_INIT = 1  # initial positions and velocities
STREAM_MH = 2  # Metropolis–Hastings proposals and accept tests
STREAM_HEADING = 3  # initial headings of differential-drive robots

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53


@numba.njit(cache=True, inline="always")
def _mix(z):
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@numba.njit(cache=True, inline="always")
def robot_key(seed, stream, step, robot):
    """64-bit key of one robot's draws at one step of one stream."""
    k = _mix(np.uint64(seed) + _GAMMA)
    k = _mix(k ^ (np.uint64(stream) + _GAMMA))
    k = _mix(k ^ (np.uint64(step) + _GAMMA))
    return _mix(k ^ (np.uint64(robot) + _GAMMA))


@numba.njit(cache=True, inline="always")
def uniform(key, draw):
    """Uniform in [0, 1) with 53 random bits: draw number ``draw`` under ``key``."""
    x = _mix(key + (np.uint64(draw) + np.uint64(1)) * _GAMMA)
    return np.float64(x >> _S11) * _INV53


@numba.njit(cache=True)
def uniforms(seed, stream, step, robots, n_draws):
    """(len(robots), n_draws) uniforms — the vectorised form of :func:`uniform`."""
    out = np.empty((robots.shape[0], n_draws))
    for i in range(robots.shape[0]):
        key = robot_key(seed, stream, step, robots[i])
        for d in range(n_draws):
            out[i, d] = uniform(key, d)
    return out


# ---- standard normal variates: Marsaglia–Tsang ziggurat (Doornik's ZIGNOR layout, 128 layers).
# One hash per variate in ~97.2 % of cases (measured; no log/cos/sin): the sampler draws
# 200 normals per robot per step.
_ZIG_C = 128
_ZIG_R = 3.442619855899
_ZIG_V = 9.91256303526217e-3


def _zig_tables():
    # computed with the fixed exp/log (pure float arithmetic: the same table on every machine;
    # numpy's exp/log would pick an AVX-512 or a libm implementation by CPU)
    exp, log = fixedmath.exp.py_func, fixedmath.log_py
    x = np.empty(_ZIG_C + 1)
    f = exp(-0.5 * _ZIG_R * _ZIG_R)
    x[0] = _ZIG_V / f
    x[1] = _ZIG_R
    for i in range(2, _ZIG_C):
        x[i] = math.sqrt(-2.0 * log(_ZIG_V / x[i - 1] + exp(-0.5 * (x[i - 1] * x[i - 1]))))
    x[_ZIG_C] = 0.0
    r = x[1:] / x[:-1]
    return x, r


_ZX, _ZR = _zig_tables()
_GAMMA2 = np.uint64(0xD1B54A32D192ED03)
_M7F = np.uint64(0x7F)
_S6 = np.uint64(6)  # up to 64 attempts per variate before counters of neighbours overlap


@numba.njit(cache=True, inline="always")
def _nbits(key, idx, a):
    # attempt a of variate idx: a counter of its own, disjoint from uniform()'s (key ^ const)
    return _mix((key ^ _GAMMA2) + ((np.uint64(idx) << _S6) + np.uint64(a) + np.uint64(1))
                * _GAMMA)


@numba.njit(cache=True)
def _normal_from(key, idx, x):
    """The ziggurat for variate ``idx`` whose first attempt's bits are ``x``."""
    a = 1
    while True:
        u = 2.0 * (np.float64(x >> _S11) * _INV53) - 1.0
        i = np.int64(x & _M7F)
        if abs(u) < _ZR[i]:
            return u * _ZX[i]
        if i == 0:  # the tail beyond R
            while True:
                t = -fixedmath.log(1.0 - np.float64(_nbits(key, idx, a) >> _S11) * _INV53) / _ZIG_R
                y = -fixedmath.log(1.0 - np.float64(_nbits(key, idx, a + 1) >> _S11) * _INV53)
                a += 2
                if y + y >= t * t:
                    break
            return -(_ZIG_R + t) if u < 0.0 else _ZIG_R + t
        xx = u * _ZX[i]
        f0 = fixedmath.exp(-0.5 * (_ZX[i] * _ZX[i] - xx * xx))
        f1 = fixedmath.exp(-0.5 * (_ZX[i + 1] * _ZX[i + 1] - xx * xx))
        v = np.float64(_nbits(key, idx, a) >> _S11) * _INV53
        a += 1
        if f1 + v * (f0 - f1) < 1.0:
            return xx
        x = _nbits(key, idx, a)
        a += 1


@numba.njit(cache=True)
def normal(key, idx):
    """Standard normal variate number ``idx`` under ``key`` (a pure function of both)."""
    return _normal_from(key, idx, _nbits(key, idx, 0))


@numba.njit(cache=True)
def fill_normals(key, out, bits):
    """out[d] = normal(key, d) for every d; ``bits`` (uint64, same size) is scratch space.

    The first attempt's hashes are computed in a separate, vectorisable loop; ~97.2 % of the
    variates are then finished by one table look-up.
    """
    m = out.shape[0]
    for d in range(m):
        bits[d] = _nbits(key, d, 0)
    for d in range(m):
        x = bits[d]
        u = 2.0 * (np.float64(x >> _S11) * _INV53) - 1.0
        i = np.int64(x & _M7F)
        if abs(u) < _ZR[i]:
            out[d] = u * _ZX[i]
        else:
            out[d] = _normal_from(key, d, x)


@numba.njit(cache=True)
def normals(seed, stream, step, robots, n_draws):
    """(len(robots), n_draws) standard normals — the vectorised form of :func:`normal`."""
    out = np.empty((robots.shape[0], n_draws))
    bits = np.empty(n_draws, np.uint64)
    for i in range(robots.shape[0]):
        fill_normals(robot_key(seed, stream, step, robots[i]), out[i], bits)
    return out


# ---- -ln(U) for the Metropolis–Hastings test, in loops that vectorise ------------------------
_SQRT2 = 1.4142135623730951
_MANT = np.int64(0x000FFFFFFFFFFFFF)
_ONE_EXP = np.int64(0x3FF0000000000000)
_S52 = np.int64(52)


@numba.njit(cache=True)
def fill_neg_log_uniforms(key, out, fbits, expo):
    """out[d] = −ln(uniform(key, d)) for d ≥ 1 (+inf where the uniform is 0); out[0] unused.

    The test ``U < exp(−ΔE/T)`` of the sampler is ``ΔE < T·(−ln U)``: with −ln U precomputed
    here for all draws at once, the chain itself needs no exp. The log is computed without
    libm, so the loops vectorise and the bits are the same on every machine: U = 2^e·m with m in
    [√½, √2) by bit manipulation, then :func:`.fixedmath.log_reduced`.
    ``fbits`` (float64) and ``expo`` (int64) are scratch arrays of out's size.
    """
    for d in range(1, out.shape[0]):
        fbits[d] = uniform(key, d)
    neg_log_inplace(fbits, out, expo, 1)


@numba.njit(cache=True, inline="always")
def neg_log_inplace(fbits, out, expo, first):
    """out[d] = −ln(fbits[d]) for d ≥ first, for fbits 0 (+inf) or normal in (0, 1); fbits is
    overwritten. The libm-free log of :func:`fill_neg_log_uniforms`."""
    n = out.shape[0]
    ib = fbits.view(np.int64)
    for d in range(first, n):  # exponent and mantissa in [1, 2) by bit manipulation
        b = ib[d]
        expo[d] = (b >> _S52) - 1023
        ib[d] = (b & _MANT) | _ONE_EXP
    for d in range(first, n):
        m = fbits[d]
        big = m > _SQRT2
        m = m * 0.5 if big else m
        e = np.float64(expo[d] + (1 if big else 0))
        v = -fixedmath.log_reduced(m, e)  # −ln U
        out[d] = v if expo[d] > -1023 else np.inf  # U == 0
