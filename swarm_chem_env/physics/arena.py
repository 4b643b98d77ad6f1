"""The walls: what a robot senses of them (its observation's wall features) and their energy.

Both the observation builder and the sampler's energy go through this module, selected by an
integer arena ``kind``, so that adding an arena is a change here only:

=====  ==========  =============================================================================
kind   name        walls
=====  ==========  =============================================================================
0      square      x = ±W, y = ±W (W = ``world.half_width``). Features (8): signed offsets to
                   the walls x=−W, x=+W, y=−W, y=+W (0 where beyond ``wall_range``), then a mask
                   (1 where that wall is within ``wall_range``). Energy (spec §2.4): for each
                   sensed wall, Σ Φ(0.5·‖p − o‖; +16) over wall points o every 0.1 m on the
                   wall's chord inside a circle of radius 0.8·safezone around the predicted
                   position p = q + u·dt (the chord's two ends included).
=====  ==========  =============================================================================

The arena parameters travel as one float64 array ``params`` (square: ``[W, wall_range]``); the
wall energy's constants come from the sampler's parameter vector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .potential import phi

__all__ = ["SQUARE", "SquareArena", "arena_for", "wall_features", "wall_energy", "wall_range"]

SQUARE = 0
SQUARE_FEATURES = 8


def wall_range(config) -> float:
    """Walls are sensed within max(λ, wall radius + the largest one-step displacement)."""
    w, c = config.world, config.controller
    vmax_any = max(w.v_max, w.velocity_spread * w.half_width) * math.sqrt(2.0)
    return max(w.sensing, c.wall_radius_factor * w.safezone + vmax_any * w.dt + 1e-6)


@dataclass(frozen=True)
class SquareArena:
    """The square [−W, W]² of the paper's numerical model."""

    half_width: float
    sensing_range: float
    kind: int = SQUARE
    n_features: int = SQUARE_FEATURES

    @property
    def params(self) -> np.ndarray:
        return np.array([self.half_width, self.sensing_range], np.float64)

    def feature_slices(self, base: int) -> dict[str, slice]:
        """Named slices of the wall features in an observation row starting at ``base``."""
        return {"wall_offset": slice(base, base + 4), "wall_mask": slice(base + 4, base + 8)}

    def feature_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of the wall features."""
        r = self.sensing_range
        return (np.array([-r] * 4 + [0.0] * 4), np.array([r] * 4 + [1.0] * 4))


def arena_for(config) -> SquareArena:
    """The arena of a config (the square arena of ``world.half_width``)."""
    return SquareArena(float(config.world.half_width), float(wall_range(config)))


@numba.njit(cache=True, inline="always")
def wall_features(kind, params, x, y, out, base):
    """Write the wall features of a robot at (x, y) into ``out[base:base + n_features]``."""
    if kind == SQUARE:
        hw = params[0]
        rng = params[1]
        offs = (-hw - x, hw - x, -hw - y, hw - y)
        for w in range(4):
            if abs(offs[w]) <= rng:
                out[base + w] = offs[w]
                out[base + 4 + w] = 1.0


@numba.njit(cache=True, error_model="numpy")
def _chord_energy(off, ux_or_uy, dt, r, step, A, B, C, qk, wscale, E):
    """Add the energy of one straight wall (signed offset ``off`` along its normal) to E[k]."""
    r2 = r * r
    for k in range(E.shape[0]):
        h = off - ux_or_uy[k] * dt
        h2 = h * h
        if h2 < r2:
            s = math.sqrt(r2 - h2)
            dc = math.sqrt(h2 + s * s) + 1.0e-9  # the two chord ends
            acc = 2.0 * phi(dc * wscale, qk, A, B, C, 1.0)
            t = -s + step
            while t < s:
                dd = math.sqrt(h2 + t * t) + 1.0e-9
                acc += phi(dd * wscale, qk, A, B, C, 1.0)
                t += step
            E[k] += acc


@numba.njit(cache=True, inline="always")
def wall_energy(kind, row, base, ux, uy, dt, r, step, A, B, C, qk, wscale, E):
    """Add the wall term of every candidate velocity (ux[k], uy[k]) to E[k], from the wall
    features the robot observed (``row[base:]``)."""
    if kind == SQUARE:
        for w in range(4):
            if row[base + 4 + w] > 0.5:
                _chord_energy(np.float64(row[base + w]), ux if w < 2 else uy, dt, r, step, A, B,
                              C, qk, wscale, E)
