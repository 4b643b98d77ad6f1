"""A 3-D swarm on a flat frame: a turning view of the cube with depth cues.

A 3-D swarm (``world.dim`` 3) is drawn through a :class:`View3D`: the world is turned by the
view's azimuth about z, then tilted by its elevation towards the viewer, and projected
orthographically (world +z points up on the frame). Two depth cues tell near from far: robots,
bonds and cube edges are drawn far to near (the near ones cover the far ones), and the far ones
are smaller (down to :data:`FAR_SCALE` of the radius) and faded towards the background (by up to
:data:`FAR_FADE`). The cube's twelve edges are the walls.

:meth:`View3D.at` turns the view with the step (a full turn every :data:`TURN_STEPS`
iterations), which is what ``render_mode="rgb_array"`` frames, videos and the live window show;
the live window (:class:`~swarm_chem_env.render.window.Viewer`) also turns it by mouse drag.
The frame's scale fits the cube's circumscribed sphere (radius √3·W), so every view of the cube
fits the frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .raster import (
    BACKGROUND_COLOR,
    BOND_COLOR,
    MIN_RADIUS_PX,
    WALL_COLOR,
    FrameLayout,
    bond_pairs,
    draw_robots,
    draw_segments,
)

__all__ = ["View3D", "TURN_STEPS", "FAR_SCALE", "FAR_FADE", "LAYERS", "cube_edges",
           "draw_swarm_3d"]

TURN_STEPS = 3600  # iterations per full turn of View3D.at (72 s of simulated time at dt 0.02)
FAR_SCALE = 0.7  # the farthest robot's radius, as a fraction of the nearest one's
FAR_FADE = 0.55  # how far the farthest colours are blended towards the background
LAYERS = 8  # depth layers, drawn far to near
_BOND_WIDTH = 2


@dataclass(frozen=True)
class View3D:
    """Where a 3-D swarm is seen from: ``azimuth`` (rad, about z) and ``elevation`` (rad, the
    viewer's height above the x–y plane)."""

    azimuth: float = math.radians(30.0)
    elevation: float = math.radians(20.0)

    @classmethod
    def at(cls, step: int | None, turn_steps: int = TURN_STEPS) -> View3D:
        """The turning view at iteration ``step`` (None: step 0)."""
        s = 0 if step is None else int(step)
        return cls(math.radians(30.0) + 2.0 * math.pi * (s % turn_steps) / turn_steps)

    def turned(self, d_azimuth: float, d_elevation: float) -> View3D:
        """This view turned by the given angles (elevation kept within ±89°)."""
        lim = math.radians(89.0)
        return View3D(self.azimuth + d_azimuth,
                      min(max(self.elevation + d_elevation, -lim), lim))

    def project(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(xy (…, 2), depth (…))`` of world points ``xyz`` (…, 3): frame coordinates in metres
        (x right, y up) and the depth towards the viewer (larger: nearer)."""
        p = np.asarray(xyz, np.float64)
        ca, sa = math.cos(self.azimuth), math.sin(self.azimuth)
        ce, se = math.cos(self.elevation), math.sin(self.elevation)
        x = ca * p[..., 0] - sa * p[..., 1]
        y = sa * p[..., 0] + ca * p[..., 1]  # away from the viewer
        z = p[..., 2]
        # the viewer looks along (0, cos e, −sin e): from the front (−y), above (+z)
        up = se * y + ce * z
        depth = se * z - ce * y
        return np.stack([x, up], axis=-1), depth


def cube_edges(half_width: float) -> np.ndarray:
    """The twelve edges of the cube [−W, W]³ as (12, 2, 3) end points."""
    W = float(half_width)
    corners = np.array([[x, y, z] for x in (-W, W) for y in (-W, W) for z in (-W, W)])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8)
             if np.count_nonzero(corners[a] != corners[b]) == 1]
    return np.array([[corners[a], corners[b]] for a, b in edges])


def _fade(color, f: float) -> np.ndarray:
    """``color`` blended towards the background by ``f`` in [0, 1]."""
    c = np.asarray(color, np.float64)
    return np.rint(c + f * (np.asarray(BACKGROUND_COLOR, np.float64) - c)).astype(np.uint8)


def draw_swarm_3d(img, layout: FrameLayout, half_width: float, view: View3D, pos, spc, bnd,
                  cnt, radii, colors, sat) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cube's edges, the bonds and the robots of a 3-D snapshot into ``img`` through
    ``view``, far to near in :data:`LAYERS` depth layers (``layout``: the frame of the cube's
    circumscribed sphere). Returns ``(rows, cols, radius_px)`` of every robot (its projected
    centre, its drawn radius)."""
    W = float(half_width)
    span = math.sqrt(3.0) * W  # depths lie within ±√3·W

    def layer_of(depth):  # 0 the farthest … LAYERS − 1 the nearest
        near = np.clip((depth + span) / (2.0 * span), 0.0, 1.0)
        return np.minimum((near * LAYERS).astype(np.int64), LAYERS - 1)

    mid_k = (np.arange(LAYERS) + 0.5) / LAYERS
    layer_scale = FAR_SCALE + (1.0 - FAR_SCALE) * mid_k
    layer_fade = FAR_FADE * (1.0 - mid_k)
    exy, edepth = view.project(cube_edges(W))
    er, ec = layout.rows_cols(exy)
    edge_layer = layer_of(edepth.mean(axis=1))
    xy, depth = view.project(pos)
    rows, cols = layout.rows_cols(xy)
    layer = layer_of(depth)
    base_px = np.maximum(radii * layout.scale, MIN_RADIUS_PX)
    radius_px = np.maximum(base_px[spc] * layer_scale[layer], MIN_RADIUS_PX)
    pairs = bond_pairs(bnd, cnt)
    bond_layer = (np.minimum(layer[pairs[:, 0]], layer[pairs[:, 1]]) if pairs.size
                  else np.zeros(0, np.int64))
    for k in range(LAYERS):
        fade = layer_fade[k]
        e = edge_layer == k
        if np.any(e):
            draw_segments(img, er[e, 0], ec[e, 0], er[e, 1], ec[e, 1], _fade(WALL_COLOR, fade), 1)
        b = pairs[bond_layer == k]
        if b.size:
            draw_segments(img, rows[b[:, 0]], cols[b[:, 0]], rows[b[:, 1]], cols[b[:, 1]],
                          _fade(BOND_COLOR, fade), _BOND_WIDTH)
        sel = np.nonzero(layer == k)[0]
        if sel.size:
            faded = np.stack([_fade(c, fade) for c in colors])
            draw_robots(img, rows[sel], cols[sel], spc[sel],
                        np.maximum(base_px * layer_scale[k], MIN_RADIUS_PX), faded,
                        None if sat is None else sat[sel])
    return rows, cols, radius_px
