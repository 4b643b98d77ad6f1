"""Counter-based random numbers: every draw is a pure function of (seed, stream, step, robot, draw).

The authors' code seeds its Gaussian generators from the wall clock at every call, so no run can
be replayed (spec §2.5). Here a draw is ``splitmix64`` applied to a key built from the seed, a
stream tag, the iteration, the robot id and the draw index: the same seed gives the same
trajectory bit for bit, whatever the thread count or the order in which robots are processed, and
any robot-step can be recomputed alone (which is what lets the Gibbs policy reproduce the
built-in controller exactly).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["STREAM_INIT", "STREAM_MH", "robot_key", "uniform", "uniforms"]

STREAM_INIT = 1  # initial positions and velocities
STREAM_MH = 2  # Metropolis–Hastings proposals and accept tests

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
