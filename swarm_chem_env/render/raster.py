"""The numpy drawing primitives of a frame: one swarm snapshot to an ``(H, W, 3)`` uint8 RGB frame.

:func:`~swarm_chem_env.render.scene.render_frame` (which checks its inputs, builds a
:class:`~swarm_chem_env.render.scene.Scene` and draws with it) draws with what is here, in numpy
(disc stamping, sampled line segments, the text of :mod:`.font`), so ``render_mode="rgb_array"``
works headless and costs a few milliseconds for the paper's 180 robots.  Here: the colours
(:data:`SPECIES_COLORS`, :func:`species_colors`), :func:`world_to_pixel`, the drawing primitives
the scene and the live window draw with, and the input checks shared by the scene, the window,
the video writer and the matplotlib figures.  Nothing here imports the scene: it sits below it.

Layout of a frame: a text band on top ("step N" and optional text), the arena ``[-W, W]^2`` as a
square in the middle (world +y points up), and a band of the same height at the bottom that holds
the species legend when names are given (only the species present in the swarm).  Because the two
bands are equal, the arena centre is the image centre.  :func:`world_to_pixel` gives the pixel a
world point falls in.
"""

from __future__ import annotations

import colorsys
from collections.abc import Sequence

import numpy as np

from .._checks import check_int
from .font import FONT_SCALE, GLYPH_ADVANCE, GLYPH_H, blit_text

__all__ = [
    "SPECIES_COLORS",
    "BACKGROUND_COLOR",
    "WALL_COLOR",
    "BOND_COLOR",
    "TEXT_COLOR",
    "VELOCITY_COLOR",
    "FLAG_COLOR",
    "species_colors",
    "world_to_pixel",
    # the drawing primitives the live window (swarm_chem_env.play) draws with
    "FrameLayout", "TEXT_BAND", "TEXT_BAND_PAD", "SIDE_MARGIN", "MIN_RADIUS_PX", "WALL_WIDTH",
    "check_colors", "disc_pixels", "draw_legend", "draw_polygons", "draw_segments",
    "draw_robots", "draw_swarm", "draw_walls", "stamp",
    # the input checks and helpers the scene, the window, the video writer and the figures share
    "check_size", "check_half_width", "check_radii", "check_walls", "check_frame",
    "validate_swarm", "present_species", "bond_pairs", "luminance", "draw_flags",
]

# Default palette, indexed by species TYPE (RGB, 0-255).  The first four follow the chemistry
# convention of the paper's figures (CPK-like): hydrogen light grey, oxygen red, nitrogen blue,
# carbon dark grey.  Further types get a qualitative palette, then golden-angle hues.
SPECIES_COLORS: tuple[tuple[int, int, int], ...] = (
    (200, 200, 200),  # 0 hydrogen: light grey (drawn with a darker rim so it shows on white)
    (220, 40, 40),  # 1 oxygen: red
    (48, 96, 240),  # 2 nitrogen: blue
    (60, 60, 60),  # 3 carbon: dark grey
    (255, 127, 14),  # qualitative palette for further types
    (44, 160, 44),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
    (31, 119, 180),
)

BACKGROUND_COLOR: tuple[int, int, int] = (255, 255, 255)
WALL_COLOR: tuple[int, int, int] = (40, 40, 40)
BOND_COLOR: tuple[int, int, int] = (140, 140, 140)
TEXT_COLOR: tuple[int, int, int] = (20, 20, 20)
VELOCITY_COLOR: tuple[int, int, int] = (150, 60, 170)
FLAG_COLOR: tuple[int, int, int] = (230, 20, 20)  # the paper's red flags on the anchor robots

MIN_RADIUS_PX = 1.5  # smaller robots would vanish at 600 px for a 10 m arena
TEXT_BAND_PAD = 5
# height of the top (text) and bottom (legend) bands
TEXT_BAND = GLYPH_H * FONT_SCALE + 2 * TEXT_BAND_PAD
SIDE_MARGIN = 6
WALL_WIDTH = 2
_BOND_WIDTH = 2
_VELOCITY_SECONDS = 0.5  # a velocity arrow shows the displacement over this many seconds
_MIN_SIZE = 2 * TEXT_BAND + 16


def species_colors(n_species: int) -> list[tuple[int, int, int]]:
    """Default colours for ``n_species`` types: :data:`SPECIES_COLORS`, then golden-angle hues.

    >>> species_colors(2)
    [(200, 200, 200), (220, 40, 40)]
    """
    n_species = check_int("n_species", n_species, min=0)
    out = list(SPECIES_COLORS[:n_species])
    golden = 0.618033988749895
    for k in range(len(out), n_species):
        h = (0.11 + golden * (k - len(SPECIES_COLORS))) % 1.0
        r, g, b = colorsys.hsv_to_rgb(h, 0.75, 0.85)
        out.append((round(255 * r), round(255 * g), round(255 * b)))
    return out


# ---------------------------------------------------------------------------------------------
# Geometry
# ---------------------------------------------------------------------------------------------


def check_size(size) -> tuple[int, int]:
    try:
        width, height = (int(s) for s in size)
        ok = all(float(s) == int(s) for s in size)
    except (TypeError, ValueError):
        ok = False
    if not ok or width < _MIN_SIZE or height < _MIN_SIZE:
        raise ValueError(
            f"size must be (width, height) in whole pixels, each >= {_MIN_SIZE}; found {size!r}. "
            "Pass e.g. size=(600, 600)."
        )
    return width, height


def check_half_width(half_width) -> float:
    try:
        hw = float(half_width)
    except (TypeError, ValueError):
        hw = float("nan")
    if not np.isfinite(hw) or hw <= 0:
        raise ValueError(
            f"half_width must be a finite number > 0 (the arena is [-W, W]^2 metres); "
            f"found {half_width!r}. Use config.world.half_width."
        )
    return hw


class FrameLayout:
    """World metres to continuous pixel coordinates; pixel (r, c) spans [r, r+1) x [c, c+1)."""

    def __init__(self, half_width: float, size: tuple[int, int]):
        self.half_width = half_width
        self.width, self.height = size
        side = min(self.width - 2 * SIDE_MARGIN, self.height - 2 * TEXT_BAND)
        self.scale = side / (2.0 * half_width)  # pixels per metre
        self.cx = self.width / 2.0
        self.cy = self.height / 2.0

    def rows_cols(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.cy - xy[..., 1] * self.scale, self.cx + xy[..., 0] * self.scale


def world_to_pixel(points, *, half_width: float, size: tuple[int, int] = (600, 600)) -> np.ndarray:
    """Integer ``(row, col)`` of the pixel each world point ``(x, y)`` (metres) falls in.

    ``points`` has shape (..., 2); the result has the same shape, dtype int64.  Uses the same
    layout as :func:`~swarm_chem_env.render.scene.render_frame` with the same ``half_width``
    and ``size`` (width, height).
    """
    layout = FrameLayout(check_half_width(half_width), check_size(size))
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim < 1 or pts.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), found {pts.shape}")
    rows, cols = layout.rows_cols(pts)
    return np.stack([np.floor(rows), np.floor(cols)], axis=-1).astype(np.int64)


# ---------------------------------------------------------------------------------------------
# Input validation
# ---------------------------------------------------------------------------------------------


def check_radii(radii) -> np.ndarray:
    r = np.asarray(radii, dtype=np.float64)
    if r.ndim != 1 or r.size == 0:
        raise ValueError(
            f"radii must be a 1-D array with one radius (metres) per species TYPE, found shape "
            f"{r.shape}. Pass e.g. config.radii."
        )
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError(f"radii must be finite and >= 0 metres, found {r.tolist()}")
    return r


def check_colors(colors, n_types: int) -> np.ndarray:
    if colors is None:
        return np.array(species_colors(n_types), dtype=np.uint8).reshape(n_types, 3)
    c = np.asarray(colors)
    if c.ndim != 2 or c.shape[1] != 3 or c.shape[0] < n_types:
        raise ValueError(
            f"colors must be one RGB triple (0-255) per species type, shape ({n_types}, 3); "
            f"found shape {c.shape}. Omit colors to use SPECIES_COLORS."
        )
    if not np.issubdtype(c.dtype, np.number) or not np.all(np.isfinite(c)):
        raise ValueError(f"colors must be numeric RGB triples in 0-255, found {colors!r}")
    if np.any(c < 0) or np.any(c > 255):
        raise ValueError(f"colors must be RGB triples in 0-255, found values {c.min()}..{c.max()}")
    return np.rint(c[:n_types]).astype(np.uint8)


def _as_int_array(a, name: str, ndim: int) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D integer array, found shape {arr.shape}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        if np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise ValueError(f"{name} must hold integers, found dtype {arr.dtype}")
    return arr.astype(np.int64, copy=False)


def validate_swarm(positions, species, bonds, bond_counts, n_types: int, bounded, velocities):
    """Checked arrays of one snapshot of a swarm with ``n_types`` species types:
    ``(positions, species, bonds, bond_counts, bounded or None, velocities or None)``."""
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3):
        raise ValueError(f"positions must have shape (n, 2) (or (n, 3), a 3-D swarm) metres, "
                         f"found {pos.shape}")
    n = pos.shape[0]
    spc = _as_int_array(species, "species", 1)
    if spc.shape != (n,):
        raise ValueError(
            f"species must have shape (n,) = ({n},) to match positions, found {spc.shape}"
        )
    if n and (spc.min() < 0 or spc.max() >= n_types):
        raise ValueError(
            f"species holds type indices {spc.min()}..{spc.max()} but radii has {n_types} "
            f"entries (types 0..{n_types - 1}); give one radius per species type."
        )
    bnd = _as_int_array(bonds, "bonds", 3)
    cnt = _as_int_array(bond_counts, "bond_counts", 2)
    if bnd.shape[0] != n:
        raise ValueError(f"bonds must have shape (n, S, M) with n = {n}, found {bnd.shape}")
    if cnt.shape != bnd.shape[:2]:
        raise ValueError(
            f"bond_counts must have shape (n, S) = {bnd.shape[:2]} to match bonds {bnd.shape}, "
            f"found {cnt.shape}"
        )
    if cnt.size and (cnt.min() < 0 or cnt.max() > bnd.shape[2]):
        raise ValueError(
            f"bond_counts must lie in 0..M = 0..{bnd.shape[2]}, found {cnt.min()}..{cnt.max()}"
        )
    if bounded is None:
        sat = None
    else:
        sat = np.asarray(bounded)
        if sat.shape != (n,):
            raise ValueError(f"bounded must have shape (n,) = ({n},), found {sat.shape}")
        sat = sat.astype(bool)
    if velocities is None:
        vel = None
    else:
        vel = np.asarray(velocities, dtype=np.float64)
        if vel.shape != pos.shape:
            raise ValueError(f"velocities must have the positions' shape {pos.shape}, found "
                             f"{vel.shape}")
    return pos, spc, bnd, cnt, sat, vel


def present_species(species: np.ndarray) -> np.ndarray:
    """Sorted type indices that at least one robot has (the legend lists only these)."""
    return np.unique(species)


def bond_pairs(bonds: np.ndarray, bond_counts: np.ndarray) -> np.ndarray:
    """Unique unordered pairs (i, j), i < j, from the directed bond lists; shape (p, 2)."""
    n, _, m = bonds.shape
    if n == 0 or m == 0:
        return np.zeros((0, 2), dtype=np.int64)
    valid = np.arange(m)[None, None, :] < bond_counts[:, :, None]
    partner = np.where(valid, bonds, -1)
    src, kind, slot = np.nonzero(partner >= 0)
    dst = partner[src, kind, slot]
    if dst.size and dst.max() >= n:
        raise ValueError(
            f"bonds lists robot id {dst.max()} but there are only {n} robots (ids 0..{n - 1})"
        )
    keep = src != dst
    a = np.minimum(src[keep], dst[keep])
    b = np.maximum(src[keep], dst[keep])
    key = np.unique(a * n + b)
    return np.stack([key // n, key % n], axis=1)


# ---------------------------------------------------------------------------------------------
# Rasterisation
# ---------------------------------------------------------------------------------------------


def draw_segments(img, r0, c0, r1, c1, color, width: int) -> None:
    """Draw straight segments by sampling each at <= 1 px steps (all segments at once)."""
    if r0.size == 0:
        return
    h, w = img.shape[:2]
    ok = np.isfinite(r0) & np.isfinite(c0) & np.isfinite(r1) & np.isfinite(c1)
    r0, c0, r1, c1 = r0[ok], c0[ok], r1[ok], c1[ok]
    if r0.size == 0:
        return
    # a segment far outside the image would need many samples for nothing: clamp its length
    span = np.ceil(np.maximum(np.abs(r1 - r0), np.abs(c1 - c0)))
    counts = (np.minimum(span, 4 * (h + w)) + 1).astype(np.int64)
    seg = np.repeat(np.arange(r0.size), counts)
    starts = np.cumsum(counts) - counts
    t = (np.arange(seg.size) - starts[seg]) / np.maximum(counts[seg] - 1, 1)
    rr = np.floor(r0[seg] + t * (r1[seg] - r0[seg])).astype(np.int64)
    cc = np.floor(c0[seg] + t * (c1[seg] - c0[seg])).astype(np.int64)
    offs = np.arange(-(width // 2), width - width // 2)
    rr = (rr[:, None, None] + offs[None, :, None]).repeat(offs.size, axis=2).ravel()
    cc = (cc[:, None, None] + offs[None, None, :]).repeat(offs.size, axis=1).ravel()
    inside = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    img[rr[inside], cc[inside]] = color


def disc_pixels(rows, cols, radius: float):
    """Pixels whose centres lie within ``radius`` of each (row, col) centre.

    Returns (rr, cc, d2) flattened over robots, with d2 the squared distance to the robot centre.
    """
    k = int(np.ceil(radius)) + 1
    off = np.arange(-k, k + 1)
    base_r = np.floor(rows).astype(np.int64)
    base_c = np.floor(cols).astype(np.int64)
    pr = base_r[:, None, None] + off[None, :, None]  # (n, 2k+1, 1)
    pc = base_c[:, None, None] + off[None, None, :]  # (n, 1, 2k+1)
    d2 = (pr + 0.5 - rows[:, None, None]) ** 2 + (pc + 0.5 - cols[:, None, None]) ** 2
    inside = d2 <= radius * radius
    pr = np.broadcast_to(pr, d2.shape)[inside]
    pc = np.broadcast_to(pc, d2.shape)[inside]
    return pr, pc, d2[inside]


def stamp(img, rr, cc, color) -> None:
    h, w = img.shape[:2]
    ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    img[rr[ok], cc[ok]] = color


def luminance(rgb) -> float:
    r, g, b = (float(v) for v in rgb)
    return 0.299 * r + 0.587 * g + 0.114 * b


def draw_robots(img, rows, cols, species, radius_px, colors, bounded) -> None:
    """Robots as discs of their type's radius (pixels) and colour, a darker rim on discs of
    2.5 px and more, a dot on saturated ones (``bounded``, or None)."""
    finite = np.isfinite(rows) & np.isfinite(cols)
    for t in range(radius_px.shape[0]):
        sel = finite & (species == t)
        if not np.any(sel):
            continue
        rad = float(radius_px[t])
        fill = colors[t]
        rr, cc, d2 = disc_pixels(rows[sel], cols[sel], rad)
        stamp(img, rr, cc, fill)
        if rad >= 2.5:
            # a darker rim keeps light colours (hydrogen grey) visible on the white background
            rim = np.rint(fill.astype(np.float64) * 0.6).astype(np.uint8)
            ring = d2 > (rad - 1.0) ** 2
            stamp(img, rr[ring], cc[ring], rim)
        if bounded is not None:
            sat = bounded[sel]
            if np.any(sat):
                dot = (40, 40, 40) if luminance(fill) > 140 else (255, 255, 255)
                dr, dc, _ = disc_pixels(rows[sel][sat], cols[sel][sat], max(0.75, 0.35 * rad))
                stamp(img, dr, dc, dot)


def draw_walls(img, layout: FrameLayout) -> None:
    h, w = img.shape[:2]
    hw = layout.half_width
    top, left = layout.rows_cols(np.array([-hw, hw]))
    bottom, right = layout.rows_cols(np.array([hw, -hw]))
    half = WALL_WIDTH / 2.0

    def band(lo_edge: float, hi_edge: float, limit: int) -> tuple[int, int]:
        # pixels whose centre lies within the line's half width of [lo_edge, hi_edge]
        lo = int(np.ceil(lo_edge - half - 0.5))
        hi = int(np.floor(hi_edge + half - 0.5))
        return max(lo, 0), min(hi, limit - 1)

    r_lo, r_hi = band(top, bottom, h)
    c_lo, c_hi = band(left, right, w)
    for edge_r in (top, bottom):
        a, b = band(edge_r, edge_r, h)
        img[a : b + 1, c_lo : c_hi + 1] = WALL_COLOR
    for edge_c in (left, right):
        a, b = band(edge_c, edge_c, w)
        img[r_lo : r_hi + 1, a : b + 1] = WALL_COLOR


def check_walls(walls) -> list[np.ndarray]:
    """Closed polygons (each a sequence of >= 2 (x, y) vertices, metres), as float arrays."""
    try:
        polys = [np.asarray(p, dtype=np.float64) for p in walls]
    except (TypeError, ValueError):
        polys = None
    if polys is None or not all(p.ndim == 2 and p.shape[0] >= 2 and p.shape[1] == 2
                                and np.all(np.isfinite(p)) for p in polys):
        raise ValueError(
            "walls must be a sequence of closed polygons, each a sequence of >= 2 finite (x, y) "
            f"vertices in metres (e.g. config.world.walls), found {walls!r}"
        )
    return polys


def draw_polygons(img, layout: FrameLayout, polygons, color, width: int = WALL_WIDTH) -> None:
    """Every edge of the closed polygons (world metres; the last vertex joined to the first) as
    ``width``-pixel segments; a polygon of fewer than 2 vertices is skipped."""
    for poly in polygons:
        p = np.asarray(poly, np.float64)
        if p.shape[0] < 2:
            continue
        q = np.roll(p, -1, axis=0)
        r0, c0 = layout.rows_cols(p)
        r1, c1 = layout.rows_cols(q)
        draw_segments(img, r0, c0, r1, c1, color, width)


def draw_flags(img, rows, cols, radius_px) -> None:
    """A red pennant on a pole above each given robot (rows, cols: its centre in pixels)."""
    pole = np.maximum(3.0 * radius_px, 9.0)
    top = rows - pole
    dark = (60, 60, 60)
    draw_segments(img, rows - radius_px, cols, top, cols, dark, 1)
    h = np.maximum(np.rint(0.5 * pole), 4.0)  # pennant height (rows) and length (cols)
    for k in range(int(h.max()) + 1):
        on = k <= h
        if not np.any(on):
            continue
        frac = 1.0 - np.abs(2.0 * k / h[on] - 1.0)  # 0 at the pennant's top and bottom, 1 mid
        r = top[on] + k
        draw_segments(img, r, cols[on] + 1.0, r, cols[on] + 1.0 + frac * 1.4 * h[on],
                       FLAG_COLOR, 1)


def draw_legend(img, names: Sequence[str], colors: np.ndarray) -> None:
    h, w = img.shape[:2]
    row = h - TEXT_BAND + TEXT_BAND_PAD
    col = SIDE_MARGIN
    box = GLYPH_H * FONT_SCALE
    for name, color in zip(names, colors, strict=False):
        need = box + FONT_SCALE * 2 + len(name) * GLYPH_ADVANCE
        if col + need > w:
            break
        img[row : row + box, col : col + box] = np.rint(color * 0.6).astype(np.uint8)
        img[row + 1 : row + box - 1, col + 1 : col + box - 1] = color
        col = blit_text(img, name, row, col + box + 2 * FONT_SCALE, TEXT_COLOR)
        col += 2 * GLYPH_ADVANCE


def draw_swarm(img, layout, pos, spc, bnd, cnt, vel, radii, colors, sat):
    """Bonds, velocity ticks (``vel`` or None) and robots into ``img``; the frame, the window
    and the play view all draw the swarm with this. Returns (rows, cols, radius_px)."""
    rows, cols = layout.rows_cols(pos)
    pairs = bond_pairs(bnd, cnt)
    if pairs.size:
        i, j = pairs[:, 0], pairs[:, 1]
        draw_segments(img, rows[i], cols[i], rows[j], cols[j], BOND_COLOR, _BOND_WIDTH)
    if vel is not None:
        tip_r, tip_c = layout.rows_cols(pos + _VELOCITY_SECONDS * vel)
        draw_segments(img, rows, cols, tip_r, tip_c, VELOCITY_COLOR, 1)
    radius_px = np.maximum(radii * layout.scale, MIN_RADIUS_PX)
    draw_robots(img, rows, cols, spc, radius_px, colors, sat)
    return rows, cols, radius_px


# ---------------------------------------------------------------------------------------------
# Frame checks (shared by the window and the video writer)
# ---------------------------------------------------------------------------------------------


def check_frame(frame, expected: tuple[int, int] | None, index: int | None) -> np.ndarray:
    where = "frame" if index is None else f"frame {index}"
    arr = np.asarray(frame)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise ValueError(
            f"{where} must be an (H, W, 3) uint8 RGB array, found shape {arr.shape} dtype "
            f"{arr.dtype}. Use render_frame / Viewer.frame, or env.render() with "
            "render_mode='rgb_array'."
        )
    if expected is not None and arr.shape[:2] != tuple(expected):
        raise ValueError(
            f"{where} has size (H, W) = {arr.shape[:2]} but expected {tuple(expected)}; "
            "all frames of a video must have the same size."
        )
    return arr
