"""How a commanded velocity becomes motion.

The robots' kinematics sit behind one compiled entry point, :func:`move`; every robot has a
kinematics ``kind`` (per species, default the world's), so that the step stays one compiled
call:

==========  =====================  =====================================================
kind        name                   motion
==========  =====================  =====================================================
0           ``"holonomic"``        the velocity bound sat(v, v_max) (the identity on
                                   commands inside it), then explicit Euler
                                   q ← q + v·dt (the paper's numerical model, spec §2.2)
1           ``"unicycle-gazebo"``  differential drive with the authors' Gazebo heading
                                   controller (spec §5): linear = min(‖v‖, 0.08),
                                   angular = 4.5·wrap(atan2(v_y, v_x) − θ)
2           ``"unicycle-real"``    the real robots' controller (spec §5): linear =
                                   0.25·‖v‖ clamped to [0.045, 0.045] when the heading
                                   error exceeds 5°, else to [0.045, 0.075];
                                   angular = wrap(atan2(v_y, v_x) − θ) (gain 1)
==========  =====================  =====================================================

A unicycle robot's state is (q, θ): it moves q ← q + linear·(cos θ, sin θ)·dt, then turns
θ ← wrap(θ + angular·dt), and its velocity (what it and its neighbours sense) is
linear·(cos θ, sin θ) of that step. A command of zero length gives linear = angular = 0 (no
direction to turn to; the heading is only re-wrapped). The holonomic velocity that the sampler
proposes is the *command*; its bound sat(v, v_max) applies first, as for holonomic robots.
Direct (linear, angular) commands go through :func:`move_native`. Anchors keep their position,
velocity and heading whatever they are commanded. :func:`saturate` is the velocity bound shared
with the sampler.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import fixedmath

__all__ = ["KINEMATICS", "HOLONOMIC", "UNICYCLE_GAZEBO", "UNICYCLE_REAL", "kinematics_kind",
           "kinematics_params", "move", "move_native", "saturate", "saturate3", "saturate_rows",
           "wrap", "heading_command"]

HOLONOMIC = 0
UNICYCLE_GAZEBO = 1
UNICYCLE_REAL = 2
KINEMATICS = {"holonomic": HOLONOMIC, "unicycle-gazebo": UNICYCLE_GAZEBO,
              "unicycle-real": UNICYCLE_REAL}
# per kind: [linear gain, linear min, linear max, linear max while turning, turn threshold
# (rad), angular gain, angular limit]
(K_LIN_GAIN, K_LIN_MIN, K_LIN_MAX, K_LIN_MAX_TURN, K_TURN, K_ANG_GAIN, K_ANG_MAX,
 K_SIZE) = range(8)


def kinematics_params() -> np.ndarray:
    """The controller gains and limits of every kind, ``(len(KINEMATICS), K_SIZE)`` float64."""
    p = np.zeros((len(KINEMATICS), K_SIZE))
    inf = np.inf
    p[UNICYCLE_GAZEBO] = (1.0, 0.0, 0.08, 0.08, inf, 4.5, inf)
    p[UNICYCLE_REAL] = (0.25, 0.045, 0.075, 0.045, math.radians(5.0), 1.0, inf)
    return p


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


@numba.njit(cache=True, inline="always")
def saturate3(x, y, z, a, l2):
    """sat(v, a) of a 3-D velocity, the same rule as :func:`saturate`: the dominant axis (the
    first of x, y, z with the largest magnitude) lands exactly on ±a, the others are scaled by
    the same factor and kept within a (idempotent bit for bit); or the Euclidean clip (l2)."""
    if l2:
        nrm = math.sqrt(x * x + y * y + z * z)
        if nrm > a:
            s = a / nrm
            return x * s, y * s, z * s
        return x, y, z
    ax = abs(x)
    ay = abs(y)
    az = abs(z)
    if not (ax > a or ay > a or az > a):
        return x, y, z
    xdom = ax >= ay and ax >= az
    ydom = (not xdom) and ay >= az
    zdom = not (xdom or ydom)
    r = a / (ax if xdom else (ay if ydom else az))
    cx = math.copysign(a if xdom else min(ax * r, a), x)
    cy = math.copysign(a if ydom else min(ay * r, a), y)
    cz = math.copysign(a if zdom else min(az * r, a), z)
    return cx, cy, cz


@numba.njit(cache=True)
def saturate_rows(v, a, l2):
    """sat() applied to every row of v (n, 2) or (n, 3); returns a new array."""
    out = np.empty_like(v)
    if v.shape[1] == 3:
        for i in range(v.shape[0]):
            out[i, 0], out[i, 1], out[i, 2] = saturate3(v[i, 0], v[i, 1], v[i, 2], a, l2)
        return out
    for i in range(v.shape[0]):
        out[i, 0], out[i, 1] = saturate(v[i, 0], v[i, 1], a, l2)
    return out


@numba.njit(cache=True, inline="always")
def wrap(a):
    """An angle wrapped to [−π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True, inline="always")
def heading_command(vx, vy, theta, p):
    """(linear, angular) of the heading controller with gains ``p`` for the holonomic command
    (vx, vy) of a robot heading θ."""
    speed = math.sqrt(vx * vx + vy * vy)
    if speed == 0.0:
        return 0.0, 0.0
    err = wrap(fixedmath.atan2(vy, vx) - theta)
    hi = p[K_LIN_MAX_TURN] if abs(err) > p[K_TURN] else p[K_LIN_MAX]
    lin = min(max(p[K_LIN_GAIN] * speed, p[K_LIN_MIN]), hi)
    ang = min(max(p[K_ANG_GAIN] * err, -p[K_ANG_MAX]), p[K_ANG_MAX])
    return lin, ang


@numba.njit(cache=True, inline="always")
def _unicycle(i, lin, ang, pos, vel, heading, dt):
    th = heading[i]
    s, c = fixedmath.sincos(th)
    cx = lin * c
    cy = lin * s
    vel[i, 0] = cx
    vel[i, 1] = cy
    pos[i, 0] += cx * dt
    pos[i, 1] += cy * dt
    heading[i] = wrap(th + ang * dt)


@numba.njit(cache=True, inline="always")
def _move3(pos, vel, anchor, v, motion):
    """Holonomic Euler in 3-D: vel ← sat(v), q ← q + vel·dt (anchors keep theirs)."""
    dt = motion.dt
    for i in range(pos.shape[0]):
        if anchor[i]:
            continue
        x, y, z = saturate3(v[i, 0], v[i, 1], v[i, 2], motion.vmax, motion.l2)
        vel[i, 0] = x
        vel[i, 1] = y
        vel[i, 2] = z
        pos[i, 0] += x * dt
        pos[i, 1] += y * dt
        pos[i, 2] += z * dt


@numba.njit(cache=True)
def move(state, arena, v, motion):
    """Apply the commanded velocities ``v`` (n, 2) in place on ``state``'s pos/vel/heading
    (:data:`.records.StepState`) for one step, each robot by its kinematics
    ``arena.kinds[i]`` (gains ``arena.kparams``, :func:`kinematics_params`), with the bound
    and time step of ``motion`` (:data:`.records.Motion`)."""
    pos, vel, heading, anchor = state.pos, state.vel, state.heading, state.anchor
    kinds, kparams = arena.kinds, arena.kparams
    dt = motion.dt
    if pos.shape[1] == 3:  # 3-D robots are holonomic (the config checks it)
        _move3(pos, vel, anchor, v, motion)
        return
    for i in range(pos.shape[0]):
        if anchor[i]:
            continue
        x, y = saturate(v[i, 0], v[i, 1], motion.vmax, motion.l2)
        k = kinds[i]
        if k == HOLONOMIC:
            vel[i, 0] = x
            vel[i, 1] = y
            pos[i, 0] += x * dt
            pos[i, 1] += y * dt
        else:
            lin, ang = heading_command(x, y, heading[i], kparams[k])
            _unicycle(i, lin, ang, pos, vel, heading, dt)


@numba.njit(cache=True)
def move_native(state, arena, cmd, motion):
    """Each robot's own commands ``cmd`` (n, 2), in place (records as :func:`move`): a
    velocity (bounded by sat) for a holonomic robot, (linear, angular) for a unicycle one
    (applied as given)."""
    pos, vel, heading, anchor = state.pos, state.vel, state.heading, state.anchor
    kinds = arena.kinds
    dt = motion.dt
    if pos.shape[1] == 3:  # holonomic: the command is the velocity
        _move3(pos, vel, anchor, cmd, motion)
        return
    for i in range(pos.shape[0]):
        if anchor[i]:
            continue
        if kinds[i] == HOLONOMIC:
            x, y = saturate(cmd[i, 0], cmd[i, 1], motion.vmax, motion.l2)
            vel[i, 0] = x
            vel[i, 1] = y
            pos[i, 0] += x * dt
            pos[i, 1] += y * dt
        else:
            _unicycle(i, cmd[i, 0], cmd[i, 1], pos, vel, heading, dt)
