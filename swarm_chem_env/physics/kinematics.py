"""How a commanded velocity becomes motion.

The robots' kinematics sit behind one compiled entry point, :func:`move`, selected by an integer
``kind`` so that the step kernel stays one compiled call:

==========  ===================  =========================================================
kind        name                 motion
==========  ===================  =========================================================
0           ``"holonomic"``      the velocity bound sat(v, v_max) (the identity on commands
                                 inside it), then explicit Euler q ← q + v·dt (the paper's
                                 numerical model, spec §2.2)
==========  ===================  =========================================================

Anchors keep their position and velocity whatever they are commanded. :func:`saturate` is the
velocity bound shared with the sampler (whose proposals are bounded the same way).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["KINEMATICS", "HOLONOMIC", "kinematics_kind", "move", "saturate", "saturate_rows"]

HOLONOMIC = 0
KINEMATICS = {"holonomic": HOLONOMIC}


def kinematics_kind(name: str) -> int:
    """The integer kind of a kinematics model name (see the module docstring)."""
    try:
        return KINEMATICS[name]
    except KeyError:
        raise ValueError(f"kinematics: expected one of {sorted(KINEMATICS)}, found {name!r}"
                         ) from None


@numba.njit(cache=True, inline="always")
def saturate(x, y, a, l2):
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
        out[i, 0], out[i, 1] = saturate(v[i, 0], v[i, 1], a, l2)
    return out


@numba.njit(cache=True, inline="always")
def _holonomic(pos, vel, v, anchor, dt, vmax, l2):
    for i in range(pos.shape[0]):
        if not anchor[i]:
            x, y = saturate(v[i, 0], v[i, 1], vmax, l2)
            vel[i, 0] = x
            vel[i, 1] = y
            pos[i, 0] += x * dt
            pos[i, 1] += y * dt


@numba.njit(cache=True)
def move(kind, pos, vel, v, anchor, dt, vmax, l2):
    """Apply the commanded velocities ``v`` (n, 2) to ``pos``/``vel`` in place for one step."""
    if kind == HOLONOMIC:
        _holonomic(pos, vel, v, anchor, dt, vmax, l2)
    else:
        raise ValueError("move: unknown kinematics kind")
