"""The walls: what a robot senses of them (its observation's wall features), their energy, and
whom they hide.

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
                   position p = q + u·dt (the chord's two ends included). Every robot sees
                   every other (the arena is convex). In 3-D (``world.dim`` 3) the cube
                   [−W, W]³: 12 features (offsets to x=±W, y=±W, z=±W, then the masks), and
                   each sensed wall adds the disc of its points inside the sphere of radius
                   0.8·safezone, cut into chords by the same rule (:func:`_disc_energy`).
1      polygon     walls and obstacles as closed polygons (``world.walls``; default: the square
                   of ``half_width``). Features (R = ``world.n_rays``, 32): the length of each
                   ray θ_r = r·``ray_step`` (0.2 rad, world frame) from the robot to the first
                   wall edge it hits, or ``ray_range`` (λ) without a hit — the simulated laser
                   of the authors' Gazebo node (spec §5). Energy: every ray's hit point (or end
                   point) o counts if ‖p − o‖ < ``wall_cutoff`` (2·safezone), with Φ(0.5·‖p −
                   o‖; +16). Line of sight: a neighbour whose connecting segment crosses a wall
                   edge is not sensed (it neither bonds nor interacts).
=====  ==========  =============================================================================

The arena parameters travel as one float64 array ``params`` (square: ``[W, wall_range]``;
polygon: ``[n_edges, ray_range, wall_cutoff, n_rays, line_of_sight, cos θ_r…, sin θ_r…,
edges (x1, y1, x2, y2)…]``); the wall energy's constants come from the sampler's parameter
vector.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from . import fixedmath
from .potential import phi

__all__ = ["SQUARE", "POLYGON", "WallTerm", "SquareArena", "PolygonArena", "arena_for",
           "wall_features", "wall_energy", "wall_energy3", "wall_range", "visible_neighbours",
           "cast_ray", "segments_cross"]

SQUARE = 0
POLYGON = 1
SQUARE_FEATURES = 8
_PH = 5  # polygon params header: n_edges, ray_range, wall_cutoff, n_rays, line_of_sight


def wall_range(config) -> float:
    """Walls are sensed within max(λ, wall radius + the largest one-step displacement)."""
    w, c = config.world, config.controller
    vmax_any = max(w.v_max, w.velocity_spread * w.half_width) * math.sqrt(float(w.dim))
    return max(w.sensing, c.wall_radius_factor * w.safezone + vmax_any * w.dt + 1e-6)


@dataclass(frozen=True)
class SquareArena:
    """The square [−W, W]² of the paper's numerical model; with ``dim`` 3 the cube [−W, W]³."""

    half_width: float
    sensing_range: float
    kind: int = SQUARE
    dim: int = 2

    @property
    def n_features(self) -> int:
        return 4 * self.dim  # an offset and a mask per wall, two walls per axis

    @property
    def params(self) -> np.ndarray:
        return np.array([self.half_width, self.sensing_range], np.float64)

    def feature_slices(self, base: int) -> dict[str, slice]:
        """Named slices of the wall features in an observation row starting at ``base``."""
        m = 2 * self.dim
        return {"wall_offset": slice(base, base + m), "wall_mask": slice(base + m, base + 2 * m)}

    def feature_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of the wall features."""
        r, m = self.sensing_range, 2 * self.dim
        return (np.array([-r] * m + [0.0] * m), np.array([r] * m + [1.0] * m))


@dataclass(frozen=True)
class PolygonArena:
    """Walls and obstacles as closed polygons, sensed by rays; line of sight."""

    edges: tuple[tuple[float, float, float, float], ...]
    ray_range: float
    wall_cutoff: float
    n_rays: int
    ray_step: float
    line_of_sight: bool = True
    kind: int = POLYGON

    @property
    def n_features(self) -> int:
        return self.n_rays

    @property
    def params(self) -> np.ndarray:
        sin, cos = fixedmath.sincos_array(np.arange(self.n_rays) * self.ray_step)
        head = [len(self.edges), self.ray_range, self.wall_cutoff, self.n_rays,
                1.0 if self.line_of_sight else 0.0]
        return np.concatenate([np.array(head, np.float64), cos, sin,
                               np.array(self.edges, np.float64).reshape(-1)])

    def feature_slices(self, base: int) -> dict[str, slice]:
        return {"wall_rays": slice(base, base + self.n_rays)}

    def feature_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(self.n_rays), np.full(self.n_rays, self.ray_range)


def polygon_edges(polygons) -> tuple[tuple[float, float, float, float], ...]:
    """The edges of closed polygons (each a sequence of (x, y) vertices, last joined to first)."""
    out = []
    for poly in polygons:
        pts = [(float(x), float(y)) for x, y in poly]
        for a, b in zip(pts, pts[1:] + pts[:1], strict=True):
            out.append((a[0], a[1], b[0], b[1]))
    return tuple(out)


def arena_for(config) -> SquareArena | PolygonArena:
    """The arena of a config (``world.arena``: ``"square"`` or ``"polygon"``)."""
    w = config.world
    if w.arena == "square":
        return SquareArena(float(w.half_width), float(wall_range(config)), dim=int(w.dim))
    hw = w.half_width
    polys = w.walls or (((-hw, -hw), (hw, -hw), (hw, hw), (-hw, hw)),)
    return PolygonArena(polygon_edges(polys), float(w.ray_range or w.sensing),
                        float(w.wall_cutoff or 2.0 * w.safezone), int(w.n_rays),
                        float(w.ray_step), bool(w.line_of_sight))


@numba.njit(cache=True, inline="always")
def _edge_hit(x, y, dx, dy, params, b):
    """Where the line (x, y) + t·(dx, dy) meets wall edge ``b`` (params[b:b + 4] = x1, y1, x2,
    y2) at edge parameter u: ``(t, u)``, or ``(-1, -1)`` when they are parallel."""
    x1 = params[b]
    y1 = params[b + 1]
    ex = params[b + 2] - x1
    ey = params[b + 3] - y1
    den = dx * ey - dy * ex
    if den == 0.0:
        return -1.0, -1.0
    wx = x1 - x
    wy = y1 - y
    return (wx * ey - wy * ex) / den, (wx * dy - wy * dx) / den


@numba.njit(cache=True, inline="always")
def cast_ray(x, y, c, s, rng, params, e0, n_edges):
    """Distance from (x, y) along (c, s) to the first edge hit, or ``rng`` without a hit."""
    best = rng
    for e in range(n_edges):
        t, u = _edge_hit(x, y, c, s, params, e0 + 4 * e)
        if t >= 0.0 and 0.0 <= u <= 1.0 and t < best:
            best = t
    return best


@numba.njit(cache=True, inline="always")
def segments_cross(ax, ay, bx, by, params, e0, n_edges):
    """True if the segment a–b crosses (or touches) a wall edge."""
    for e in range(n_edges):
        t, u = _edge_hit(ax, ay, bx - ax, by - ay, params, e0 + 4 * e)
        if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
            return True
    return False


@numba.njit(cache=True)
def visible_neighbours(kind, params, pos, start, index):
    """The neighbour lists (CSR) without the neighbours hidden behind a wall edge (the polygon
    arena with line of sight); the lists themselves otherwise."""
    if kind != POLYGON or params[4] < 0.5:
        return start, index
    n_edges = int(params[0])
    e0 = _PH + 2 * int(params[3])
    n = start.shape[0] - 1
    out_start = np.zeros(n + 1, np.int64)
    out = np.empty(index.shape[0], np.int64)
    m = 0
    for i in range(n):
        for s in range(start[i], start[i + 1]):
            j = index[s]
            if not segments_cross(pos[i, 0], pos[i, 1], pos[j, 0], pos[j, 1], params, e0,
                                  n_edges):
                out[m] = j
                m += 1
        out_start[i + 1] = m
    return out_start, out[:m]


@numba.njit(cache=True, inline="always")
def wall_features(kind, params, q, out, base):
    """Write the wall features of a robot at ``q`` (its D coordinates) into
    ``out[base:base + n_features]``."""
    if kind == SQUARE and q.shape[0] == 3:  # the cube: x=−W, x=+W, y=−W, y=+W, z=−W, z=+W
        hw = params[0]
        rng = params[1]
        for a in range(3):
            for side in range(2):
                off = (-hw - q[a]) if side == 0 else (hw - q[a])
                if abs(off) <= rng:
                    out[base + 2 * a + side] = off
                    out[base + 6 + 2 * a + side] = 1.0
    elif kind == SQUARE:
        hw = params[0]
        rng = params[1]
        x = q[0]
        y = q[1]
        offs = (-hw - x, hw - x, -hw - y, hw - y)
        for w in range(4):
            if abs(offs[w]) <= rng:
                out[base + w] = offs[w]
                out[base + 4 + w] = 1.0
    elif kind == POLYGON:
        x = q[0]
        y = q[1]
        n_edges = int(params[0])
        n_rays = int(params[3])
        e0 = _PH + 2 * n_rays
        for r in range(n_rays):
            out[base + r] = cast_ray(x, y, params[_PH + r], params[_PH + n_rays + r], params[1],
                                     params, e0, n_edges)


#: The wall term's constants (one record, built per robot by the sampler): the time step,
#: the radius and spacing of the wall points around p, the Coulomb–Buckingham coefficients,
#: the wall charge times K, and the distance scale.
WallTerm = namedtuple("WallTerm", "dt r step A B C qk wscale")


@numba.njit(cache=True, inline="always")
def _chord(h2, s, w):
    """Σ Φ(wscale·(‖p − o‖ + 1e-9); qk) over the points o of one chord of half-length ``s`` at
    squared distance ``h2`` from p: its two ends, then every ``step`` from −s + step while < s
    (the authors' 2-D wall sampling)."""
    _, _, step, A, B, C, qk, wscale = w
    dc = math.sqrt(h2 + s * s) + 1.0e-9  # the two chord ends
    acc = 2.0 * phi(dc * wscale, qk, A, B, C, 1.0)
    t = -s + step
    while t < s:
        dd = math.sqrt(h2 + t * t) + 1.0e-9
        acc += phi(dd * wscale, qk, A, B, C, 1.0)
        t += step
    return acc


@numba.njit(cache=True, error_model="numpy")
def _chord_energy(off, u, w, E):
    """Add the energy of one straight wall (signed offset ``off`` along its normal) to E[k];
    ``u``: the candidates' velocity component along that normal; ``w``: :data:`WallTerm`."""
    dt, r = w[0], w[1]
    r2 = r * r
    for k in range(E.shape[0]):
        h = off - u[k] * dt
        h2 = h * h
        if h2 < r2:
            E[k] += _chord(h2, math.sqrt(r2 - h2), w)


@numba.njit(cache=True, error_model="numpy")
def _disc_energy(off, u, w, E):
    """Add the energy of one plane wall of the cube (signed offset ``off`` along its normal) to
    E[k]: its points inside the sphere of radius r around p form a disc of radius
    s = √(r² − h²); the disc is cut into chords by the 2-D rule across it (the rows at
    t = ±s, each a single point at distance r, and every ``step`` from −s + step while < s),
    and every chord of half-length √(s² − t²) is sampled by the 2-D rule (:func:`_chord`)."""
    dt, r, step, A, B, C, qk, wscale = w
    r2 = r * r
    for k in range(E.shape[0]):
        h = off - u[k] * dt
        h2 = h * h
        if h2 < r2:
            s = math.sqrt(r2 - h2)
            dc = math.sqrt(h2 + s * s) + 1.0e-9  # the rows t = ±s: one point each
            acc = 2.0 * phi(dc * wscale, qk, A, B, C, 1.0)
            t = -s + step
            while t < s:
                c2 = h2 + t * t
                acc += _chord(c2, math.sqrt(s * s - t * t), w)
                t += step
            E[k] += acc


@numba.njit(cache=True, error_model="numpy")
def _ray_energy(row, base, params, ux, uy, w, E):
    """Add Φ(wscale·‖p − o_r‖; +16) of every ray point o_r within the cutoff of p to E[k]."""
    dt, _, _, A, B, C, qk, wscale = w
    n_rays = int(params[3])
    cut = params[2]
    for r in range(n_rays):
        L = np.float64(row[base + r])
        ox = L * params[_PH + r]
        oy = L * params[_PH + n_rays + r]
        for k in range(E.shape[0]):
            dx = ux[k] * dt - ox
            dy = uy[k] * dt - oy
            d = math.sqrt(dx * dx + dy * dy) + 1.0e-9
            if d < cut:
                E[k] += phi(d * wscale, qk, A, B, C, 1.0)


@numba.njit(cache=True, inline="always")
def wall_energy(kind, params, row, base, ux, uy, w, E):
    """Add the wall term (constants ``w``, :data:`WallTerm`) of every candidate velocity
    (ux[k], uy[k]) to E[k], from the wall features the robot observed (``row[base:]``)."""
    if kind == SQUARE:
        for j in range(4):
            if row[base + 4 + j] > 0.5:
                _chord_energy(np.float64(row[base + j]), ux if j < 2 else uy, w, E)
    elif kind == POLYGON:
        _ray_energy(row, base, params, ux, uy, w, E)


@numba.njit(cache=True, inline="always")
def wall_energy3(row, base, ux, uy, uz, w, E):
    """The cube's wall term (3-D, arena kind ``SQUARE``): for each of the six walls the robot
    senses (features ``row[base:base + 12]``), :func:`_disc_energy` of every candidate."""
    for j in range(6):
        if row[base + 6 + j] > 0.5:
            off = np.float64(row[base + j])
            if j < 2:
                _disc_energy(off, ux, w, E)
            elif j < 4:
                _disc_energy(off, uy, w, E)
            else:
                _disc_energy(off, uz, w, E)
