"""Viewer for a chemistry-inspired robot swarm: RGB frames, a pygame window, videos, figures.

The swarm is drawn from the plain arrays of the internal layout (see ``SwarmState``):
``positions (n, 2)`` metres, ``species (n,)`` type indices, the directed bond lists
``bonds (n, S, M)`` with ``bond_counts (n, S)``, and optionally ``bounded (n,)`` (saturated robots)
and ``velocities (n, 2)``.  Nothing here imports gymnasium or pettingzoo, and nothing outside this
module depends on pixels: observations are never computed from frames.

Four entry points:

- :func:`render_frame` rasterises one frame into an ``(H, W, 3)`` uint8 RGB array in pure numpy
  (disc stamping, sampled line segments, a built-in 5x7 bitmap font), so ``render_mode="rgb_array"``
  works headless and costs a few milliseconds for the paper's 180 robots.
- :class:`Viewer` keeps the drawing parameters of one swarm and, for ``render_mode="human"``, opens
  a pygame window lazily (pygame is an optional extra: ``pip install 'swarm_chem_env[media]'``).
- :func:`write_video` writes frames to ``.gif`` or ``.mp4`` through imageio (optional extra).
- :func:`plot_snapshot` draws the same picture into a matplotlib ``Axes`` with the robots' true
  radii in data units, for publication figures (the paper's Fig. 3 panels).

Layout of a frame: a text band on top ("step N" and optional text), the arena ``[-W, W]^2`` as a
square in the middle (world +y points up), and a band of the same height at the bottom that holds
the species legend when names are given.  Because the two bands are equal, the arena centre is the
image centre.  :func:`world_to_pixel` gives the pixel a world point falls in.
"""

from __future__ import annotations

import colorsys
import contextlib
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "SPECIES_COLORS",
    "BACKGROUND_COLOR",
    "WALL_COLOR",
    "BOND_COLOR",
    "TEXT_COLOR",
    "VELOCITY_COLOR",
    "species_colors",
    "world_to_pixel",
    "render_frame",
    "Viewer",
    "write_video",
    "plot_snapshot",
]

_MEDIA_HINT = "pip install 'swarm_chem_env[media]'"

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

_MIN_RADIUS_PX = 1.5  # smaller robots would vanish at 600 px for a 10 m arena
_FONT_SCALE = 2
_GLYPH_W, _GLYPH_H = 5, 7
_BAND_PAD = 5
_BAND = _GLYPH_H * _FONT_SCALE + 2 * _BAND_PAD  # height of the top (text) and bottom (legend) bands
_SIDE_MARGIN = 6
_WALL_WIDTH = 2
_BOND_WIDTH = 2
_VELOCITY_SECONDS = 0.5  # a velocity arrow shows the displacement over this many seconds
_MIN_SIZE = 2 * _BAND + 16


def species_colors(n_species: int) -> list[tuple[int, int, int]]:
    """Default colours for ``n_species`` types: :data:`SPECIES_COLORS`, then golden-angle hues.

    >>> species_colors(2)
    [(200, 200, 200), (220, 40, 40)]
    """
    if isinstance(n_species, bool) or not isinstance(n_species, (int, np.integer)):
        raise ValueError(f"n_species must be an int >= 0, found {n_species!r}")
    if n_species < 0:
        raise ValueError(f"n_species must be >= 0, found {n_species}")
    out = list(SPECIES_COLORS[:n_species])
    golden = 0.618033988749895
    for k in range(len(out), n_species):
        h = (0.11 + golden * (k - len(SPECIES_COLORS))) % 1.0
        r, g, b = colorsys.hsv_to_rgb(h, 0.75, 0.85)
        out.append((round(255 * r), round(255 * g), round(255 * b)))
    return out


# ---------------------------------------------------------------------------------------------
# 5x7 bitmap font.  Letters use capital shapes for both cases (5x7 has no room for descenders).
# ---------------------------------------------------------------------------------------------

_GLYPH_ROWS: dict[str, str] = {
    "0": ".###. #...# #..## #.#.# ##..# #...# .###.",
    "1": "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###.",
    "2": ".###. #...# ....# ...#. ..#.. .#... #####",
    "3": "##### ...#. ..#.. ...#. ....# #...# .###.",
    "4": "...#. ..##. .#.#. #..#. ##### ...#. ...#.",
    "5": "##### #.... ####. ....# ....# #...# .###.",
    "6": "..##. .#... #.... ####. #...# #...# .###.",
    "7": "##### ....# ...#. ..#.. .#... .#... .#...",
    "8": ".###. #...# #...# .###. #...# #...# .###.",
    "9": ".###. #...# #...# .#### ....# ...#. .##..",
    "a": ".###. #...# #...# ##### #...# #...# #...#",
    "b": "####. #...# #...# ####. #...# #...# ####.",
    "c": ".###. #...# #.... #.... #.... #...# .###.",
    "d": "###.. #..#. #...# #...# #...# #..#. ###..",
    "e": "##### #.... #.... ####. #.... #.... #####",
    "f": "##### #.... #.... ####. #.... #.... #....",
    "g": ".###. #...# #.... #.### #...# #...# .####",
    "h": "#...# #...# #...# ##### #...# #...# #...#",
    "i": ".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###.",
    "j": "..### ...#. ...#. ...#. ...#. #..#. .##..",
    "k": "#...# #..#. #.#.. ##... #.#.. #..#. #...#",
    "l": "#.... #.... #.... #.... #.... #.... #####",
    "m": "#...# ##.## #.#.# #.#.# #...# #...# #...#",
    "n": "#...# #...# ##..# #.#.# #..## #...# #...#",
    "o": ".###. #...# #...# #...# #...# #...# .###.",
    "p": "####. #...# #...# ####. #.... #.... #....",
    "q": ".###. #...# #...# #...# #.#.# #..#. .##.#",
    "r": "####. #...# #...# ####. #.#.. #..#. #...#",
    "s": ".#### #.... #.... .###. ....# ....# ####.",
    "t": "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#..",
    "u": "#...# #...# #...# #...# #...# #...# .###.",
    "v": "#...# #...# #...# #...# #...# .#.#. ..#..",
    "w": "#...# #...# #...# #.#.# #.#.# #.#.# .#.#.",
    "x": "#...# #...# .#.#. ..#.. .#.#. #...# #...#",
    "y": "#...# #...# .#.#. ..#.. ..#.. ..#.. ..#..",
    "z": "##### ....# ...#. ..#.. .#... #.... #####",
    " ": "..... ..... ..... ..... ..... ..... .....",
    ".": "..... ..... ..... ..... ..... .##.. .##..",
    ",": "..... ..... ..... ..... .##.. ..#.. .#...",
    ":": "..... .##.. .##.. ..... .##.. .##.. .....",
    ";": "..... .##.. .##.. ..... .##.. ..#.. .#...",
    "-": "..... ..... ..... ##### ..... ..... .....",
    "+": "..... ..#.. ..#.. ##### ..#.. ..#.. .....",
    "=": "..... ..... ##### ..... ##### ..... .....",
    "/": "..... ....# ...#. ..#.. .#... #.... .....",
    "%": "##... ##..# ...#. ..#.. .#... #..## ...##",
    "(": "...#. ..#.. .#... .#... .#... ..#.. ...#.",
    ")": ".#... ..#.. ...#. ...#. ...#. ..#.. .#...",
    "[": ".###. .#... .#... .#... .#... .#... .###.",
    "]": ".###. ...#. ...#. ...#. ...#. ...#. .###.",
    "<": "...#. ..#.. .#... #.... .#... ..#.. ...#.",
    ">": ".#... ..#.. ...#. ....# ...#. ..#.. .#...",
    "_": "..... ..... ..... ..... ..... ..... #####",
    "#": ".#.#. .#.#. ##### .#.#. ##### .#.#. .#.#.",
    "!": "..#.. ..#.. ..#.. ..#.. ..#.. ..... ..#..",
    "?": ".###. #...# ....# ...#. ..#.. ..... ..#..",
    "'": "..#.. ..#.. .#... ..... ..... ..... .....",
    "*": "..... ..#.. #.#.# .###. #.#.# ..#.. .....",
    "|": "..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..#..",
    "±": "..#.. ..#.. ##### ..#.. ..#.. ..... #####",
}


def _build_font() -> tuple[dict[str, int], np.ndarray]:
    chars = list(_GLYPH_ROWS)
    table = np.zeros((len(chars), _GLYPH_H, _GLYPH_W), dtype=bool)
    for g, ch in enumerate(chars):
        rows = _GLYPH_ROWS[ch].split()
        if len(rows) != _GLYPH_H or any(len(r) != _GLYPH_W for r in rows):
            raise AssertionError(f"glyph {ch!r} is not {_GLYPH_W}x{_GLYPH_H}")
        table[g] = np.array([[c == "#" for c in r] for r in rows], dtype=bool)
    return {ch: g for g, ch in enumerate(chars)}, table


_GLYPH_INDEX, _GLYPHS = _build_font()
_ADVANCE = (_GLYPH_W + 1) * _FONT_SCALE  # pixels per character, one blank column between glyphs


def _text_bitmap(text: str, max_width: int) -> np.ndarray:
    """Boolean (7*scale, k*advance) bitmap of ``text``, cut to ``max_width`` pixels."""
    n_chars = max(0, min(len(text), max_width // _ADVANCE))
    if n_chars == 0:
        return np.zeros((_GLYPH_H * _FONT_SCALE, 0), dtype=bool)
    unknown = _GLYPH_INDEX["?"]
    idx = np.array([_GLYPH_INDEX.get(c.lower(), unknown) for c in text[:n_chars]], dtype=np.intp)
    glyphs = np.zeros((n_chars, _GLYPH_H, _GLYPH_W + 1), dtype=bool)
    glyphs[:, :, :_GLYPH_W] = _GLYPHS[idx]
    line = glyphs.transpose(1, 0, 2).reshape(_GLYPH_H, n_chars * (_GLYPH_W + 1))
    return np.repeat(np.repeat(line, _FONT_SCALE, axis=0), _FONT_SCALE, axis=1)


def _blit_text(img: np.ndarray, text: str, row: int, col: int, color) -> int:
    """Draw ``text`` with its top-left corner at (row, col); return the column after it."""
    h, w = img.shape[:2]
    if col >= w or row >= h:
        return col
    bitmap = _text_bitmap(text, w - col)
    bh = min(bitmap.shape[0], h - row)
    bw = bitmap.shape[1]
    region = img[row : row + bh, col : col + bw]
    region[bitmap[:bh]] = color
    return col + bw


# ---------------------------------------------------------------------------------------------
# Geometry
# ---------------------------------------------------------------------------------------------


def _check_size(size) -> tuple[int, int]:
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


def _check_half_width(half_width) -> float:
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


class _Layout:
    """World metres to continuous pixel coordinates; pixel (r, c) spans [r, r+1) x [c, c+1)."""

    def __init__(self, half_width: float, size: tuple[int, int]):
        self.half_width = half_width
        self.width, self.height = size
        side = min(self.width - 2 * _SIDE_MARGIN, self.height - 2 * _BAND)
        self.scale = side / (2.0 * half_width)  # pixels per metre
        self.cx = self.width / 2.0
        self.cy = self.height / 2.0

    def rows_cols(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.cy - xy[..., 1] * self.scale, self.cx + xy[..., 0] * self.scale


def world_to_pixel(points, *, half_width: float, size: tuple[int, int] = (600, 600)) -> np.ndarray:
    """Integer ``(row, col)`` of the pixel each world point ``(x, y)`` (metres) falls in.

    ``points`` has shape (..., 2); the result has the same shape, dtype int64.  Uses the same
    layout as :func:`render_frame` with the same ``half_width`` and ``size`` (width, height).
    """
    layout = _Layout(_check_half_width(half_width), _check_size(size))
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim < 1 or pts.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), found {pts.shape}")
    rows, cols = layout.rows_cols(pts)
    return np.stack([np.floor(rows), np.floor(cols)], axis=-1).astype(np.int64)


# ---------------------------------------------------------------------------------------------
# Input validation
# ---------------------------------------------------------------------------------------------


def _check_radii(radii) -> np.ndarray:
    r = np.asarray(radii, dtype=np.float64)
    if r.ndim != 1 or r.size == 0:
        raise ValueError(
            f"radii must be a 1-D array with one radius (metres) per species TYPE, found shape "
            f"{r.shape}. Pass e.g. [s.radius for s in config.species]."
        )
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError(f"radii must be finite and >= 0 metres, found {r.tolist()}")
    return r


def _check_colors(colors, n_types: int) -> np.ndarray:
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


def _validate_swarm(positions, species, bonds, bond_counts, radii, colors, bounded, velocities):
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"positions must have shape (n, 2) metres, found {pos.shape}")
    n = pos.shape[0]
    r = _check_radii(radii)
    n_types = r.shape[0]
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
    col = _check_colors(colors, n_types)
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
        if vel.shape != (n, 2):
            raise ValueError(f"velocities must have shape (n, 2) = ({n}, 2), found {vel.shape}")
    return pos, spc, bnd, cnt, r, col, sat, vel


def _bond_pairs(bonds: np.ndarray, bond_counts: np.ndarray) -> np.ndarray:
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


def _draw_segments(img, r0, c0, r1, c1, color, width: int) -> None:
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


def _disc_pixels(rows, cols, radius: float):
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


def _stamp(img, rr, cc, color) -> None:
    h, w = img.shape[:2]
    ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    img[rr[ok], cc[ok]] = color


def _luminance(rgb) -> float:
    r, g, b = (float(v) for v in rgb)
    return 0.299 * r + 0.587 * g + 0.114 * b


def _draw_robots(img, rows, cols, species, radius_px, colors, bounded) -> None:
    finite = np.isfinite(rows) & np.isfinite(cols)
    for t in range(radius_px.shape[0]):
        sel = finite & (species == t)
        if not np.any(sel):
            continue
        rad = float(radius_px[t])
        fill = colors[t]
        rr, cc, d2 = _disc_pixels(rows[sel], cols[sel], rad)
        _stamp(img, rr, cc, fill)
        if rad >= 2.5:
            # a darker rim keeps light colours (hydrogen grey) visible on the white background
            rim = np.rint(fill.astype(np.float64) * 0.6).astype(np.uint8)
            ring = d2 > (rad - 1.0) ** 2
            _stamp(img, rr[ring], cc[ring], rim)
        if bounded is not None:
            sat = bounded[sel]
            if np.any(sat):
                dot = (40, 40, 40) if _luminance(fill) > 140 else (255, 255, 255)
                dr, dc, _ = _disc_pixels(rows[sel][sat], cols[sel][sat], max(0.75, 0.35 * rad))
                _stamp(img, dr, dc, dot)


def _draw_walls(img, layout: _Layout) -> None:
    h, w = img.shape[:2]
    hw = layout.half_width
    top, left = layout.rows_cols(np.array([-hw, hw]))
    bottom, right = layout.rows_cols(np.array([hw, -hw]))
    half = _WALL_WIDTH / 2.0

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


def _draw_legend(img, names: Sequence[str], colors: np.ndarray) -> None:
    h, w = img.shape[:2]
    row = h - _BAND + _BAND_PAD
    col = _SIDE_MARGIN
    box = _GLYPH_H * _FONT_SCALE
    for name, color in zip(names, colors, strict=False):
        need = box + _FONT_SCALE * 2 + len(name) * _ADVANCE
        if col + need > w:
            break
        img[row : row + box, col : col + box] = np.rint(color * 0.6).astype(np.uint8)
        img[row + 1 : row + box - 1, col + 1 : col + box - 1] = color
        col = _blit_text(img, name, row, col + box + 2 * _FONT_SCALE, TEXT_COLOR)
        col += 2 * _ADVANCE


def render_frame(
    positions,
    species,
    bonds,
    bond_counts,
    *,
    half_width: float,
    radii,
    colors=None,
    bounded=None,
    step: int | None = None,
    text: str | None = None,
    size: tuple[int, int] = (600, 600),
    velocities=None,
    species_names: Sequence[str] | None = None,
) -> np.ndarray:
    """Rasterise one swarm snapshot into an RGB image.

    Args:
        positions: (n, 2) float metres.
        species: (n,) int type index per robot (0..S-1).
        bonds: (n, S, M) int directed bond lists, padded with -1.
        bond_counts: (n, S) int number of valid entries of ``bonds[i, k]``.
        half_width: W, the arena is [-W, W]^2 metres (``config.world.half_width``).
        radii: (S,) float robot radius per species TYPE in metres; drawn at
            ``max(radius * pixels_per_metre, 1.5)`` pixels.
        colors: (S, 3) RGB 0-255 per type; default :func:`species_colors`.
        bounded: (n,) bool saturated robots, marked with a small inner dot.
        step: iteration shown as "step N" in the top band.
        text: extra text after the step (e.g. "molecules 58  remaining 2").
        size: (width, height) of the image in pixels.
        velocities: (n, 2) m/s; if given, each robot gets a line showing its displacement
            over 0.5 s.
        species_names: if given, a legend of coloured squares and names in the bottom band.

    Returns:
        (height, width, 3) uint8 RGB array.  White background; arena walls, bonds (grey, each
        unordered pair once), robots as filled discs, then the text band.
    """
    width, height = _check_size(size)
    hw = _check_half_width(half_width)
    pos, spc, bnd, cnt, r, col, sat, vel = _validate_swarm(
        positions, species, bonds, bond_counts, radii, colors, bounded, velocities
    )
    if species_names is not None and len(species_names) != r.shape[0]:
        raise ValueError(
            f"species_names must have one name per species type ({r.shape[0]}), "
            f"found {len(species_names)}"
        )
    layout = _Layout(hw, (width, height))
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[...] = BACKGROUND_COLOR
    _draw_walls(img, layout)

    rows, cols = layout.rows_cols(pos)
    pairs = _bond_pairs(bnd, cnt)
    if pairs.size:
        i, j = pairs[:, 0], pairs[:, 1]
        _draw_segments(img, rows[i], cols[i], rows[j], cols[j], BOND_COLOR, _BOND_WIDTH)
    if vel is not None:
        tip_r, tip_c = layout.rows_cols(pos + _VELOCITY_SECONDS * vel)
        _draw_segments(img, rows, cols, tip_r, tip_c, VELOCITY_COLOR, 1)

    radius_px = np.maximum(r * layout.scale, _MIN_RADIUS_PX)
    _draw_robots(img, rows, cols, spc, radius_px, col, sat)

    # the bands are cleared so robots pushed past the walls never hide the text
    img[:_BAND] = BACKGROUND_COLOR
    line = "" if step is None else f"step {int(step)}"
    if text:
        line = f"{line}  {text}" if line else str(text)
    if line:
        _blit_text(img, line, _BAND_PAD, _SIDE_MARGIN, TEXT_COLOR)
    if species_names is not None:
        img[height - _BAND :] = BACKGROUND_COLOR
        _draw_legend(img, [str(s) for s in species_names], col)
    return img


# ---------------------------------------------------------------------------------------------
# Viewer (rgb frames + lazily opened pygame window)
# ---------------------------------------------------------------------------------------------


class Viewer:
    """Draws one swarm's frames with fixed arena, radii, colours and size; shows them in a window.

    ``Viewer(config.world.half_width, [s.radius for s in config.species], config.species_names)``.
    :meth:`frame` returns an RGB array (``render_mode="rgb_array"``); :meth:`show` displays one in
    a pygame window opened on first use (``render_mode="human"``).  The SDL video driver comes
    from the environment (``SDL_VIDEODRIVER=dummy`` runs headless).  :meth:`show` returns False
    once the user has closed the window; later calls are then no-ops.
    """

    def __init__(
        self,
        half_width: float,
        radii,
        species_names: Sequence[str],
        size: tuple[int, int] = (600, 600),
        *,
        colors=None,
        fps: float | None = None,
        title: str = "swarm_chem_env",
    ):
        self.half_width = _check_half_width(half_width)
        self.radii = _check_radii(radii)
        names = [species_names] if isinstance(species_names, str) else list(species_names)
        if len(names) != self.radii.shape[0]:
            raise ValueError(
                f"species_names must have one name per species type ({self.radii.shape[0]} "
                f"radii), found {len(names)}: {names!r}"
            )
        self.species_names = tuple(str(s) for s in names)
        self.size = _check_size(size)
        self.colors = _check_colors(colors, self.radii.shape[0])
        if fps is not None and not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be None or a number > 0, found {fps!r}")
        self.fps = fps
        self.title = title
        self._pygame: Any = None
        self._screen: Any = None
        self._clock: Any = None
        self.user_closed = False

    def __repr__(self) -> str:
        return (
            f"Viewer(half_width={self.half_width}, species={self.species_names}, size={self.size})"
        )

    def frame(
        self,
        positions,
        species,
        bonds,
        bond_counts,
        bounded=None,
        *,
        step: int | None = None,
        text: str | None = None,
        velocities=None,
        legend: bool = True,
    ) -> np.ndarray:
        """RGB frame (H, W, 3) uint8 of the given arrays (see :func:`render_frame`)."""
        return render_frame(
            positions,
            species,
            bonds,
            bond_counts,
            half_width=self.half_width,
            radii=self.radii,
            colors=self.colors,
            bounded=bounded,
            step=step,
            text=text,
            size=self.size,
            velocities=velocities,
            species_names=self.species_names if legend else None,
        )

    def frame_from_state(
        self, state, *, text: str | None = None, show_velocities: bool = False
    ) -> np.ndarray:
        """Frame of any object with ``positions, species, bonds, bond_counts, bounded, step``."""
        return self.frame(
            state.positions,
            state.species,
            state.bonds,
            state.bond_counts,
            getattr(state, "bounded", None),
            step=getattr(state, "step", None),
            text=text,
            velocities=state.velocities if show_velocities else None,
        )

    def _open(self) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        try:
            import pygame
        except ImportError as exc:
            raise ImportError(f"render_mode='human' needs pygame: {_MEDIA_HINT}") from exc
        pygame.display.init()
        self._screen = pygame.display.set_mode(self.size)
        pygame.display.set_caption(self.title)
        self._clock = pygame.time.Clock()
        self._pygame = pygame

    def show(self, frame: np.ndarray) -> bool:
        """Display ``frame`` (H, W, 3) uint8 in the window; False if the user closed it."""
        if self.user_closed:
            return False
        img = _check_frame(frame, expected=(self.size[1], self.size[0]), index=None)
        if self._screen is None:
            self._open()
        pg = self._pygame
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self.close()
                self.user_closed = True
                return False
        surface = pg.surfarray.make_surface(np.ascontiguousarray(img.swapaxes(0, 1)))
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        if self.fps is not None:
            self._clock.tick(self.fps)
        return True

    @property
    def is_open(self) -> bool:
        return self._screen is not None

    def close(self) -> None:
        """Close the window (if any).  Safe to call more than once."""
        if self._pygame is not None:
            self._pygame.display.quit()
        self._pygame = None
        self._screen = None
        self._clock = None

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ---------------------------------------------------------------------------------------------
# Video
# ---------------------------------------------------------------------------------------------


def _check_frame(frame, expected: tuple[int, int] | None, index: int | None) -> np.ndarray:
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


def write_video(frames: Iterable[np.ndarray], path, fps: float = 30) -> Path:
    """Write RGB frames to ``path`` (``.gif`` or ``.mp4``, chosen by suffix); returns the path.

    Frames are streamed, so a generator of frames works.  Every frame must be an (H, W, 3) uint8
    array of the same size (ValueError otherwise; a partly written file is removed).  GIF needs
    imageio (``pip install 'swarm_chem_env[media]'``), MP4 also imageio-ffmpeg.  GIF stores frame
    durations in 10 ms units, so the fps of a GIF is approximate.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"write_video writes .gif or .mp4 files, found suffix {path.suffix!r}")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (0 < fps < 1000):
        raise ValueError(f"fps must be a number in (0, 1000), found {fps!r}")
    try:
        import imageio.v2 as iio2
        import imageio.v3 as iio3
    except ImportError as exc:
        raise ImportError(f"write_video needs imageio: {_MEDIA_HINT}") from exc
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as exc:
            raise ImportError(
                "writing .mp4 needs imageio-ffmpeg: pip install imageio-ffmpeg "
                "(or write a .gif instead, which needs only imageio)"
            ) from exc

    iterator = iter(frames)
    try:
        first = next(iterator)
    except StopIteration:
        raise ValueError("write_video got no frames; pass at least one (H, W, 3) frame") from None
    first = _check_frame(first, expected=None, index=0)
    shape = first.shape[:2]

    def checked():
        yield first
        for k, f in enumerate(iterator, start=1):
            yield _check_frame(f, expected=shape, index=k)

    try:
        if suffix == ".gif":
            duration_ms = 1000.0 / fps
            with iio3.imopen(path, "w", plugin="pillow") as out:
                for f in checked():
                    out.write(f, is_batch=False, duration=duration_ms, loop=0)
        else:
            # macro_block_size=2: libx264 needs even sizes; avoids rescaling 600 px to 608 px
            out = iio2.get_writer(path, format="FFMPEG", fps=fps, macro_block_size=2)
            try:
                for f in checked():
                    out.append_data(f)
            except BaseException:
                # the legacy writer's __exit__ skips close() on error; close it before unlinking
                with contextlib.suppress(Exception):
                    out.close()
                raise
            out.close()
    except BaseException:
        path.unlink(missing_ok=True)
        raise
    return path


# ---------------------------------------------------------------------------------------------
# Matplotlib snapshot
# ---------------------------------------------------------------------------------------------


def plot_snapshot(
    ax,
    positions,
    species,
    bonds,
    bond_counts,
    *,
    half_width: float,
    radii,
    colors=None,
    bounded=None,
    title: str | None = None,
    species_names: Sequence[str] | None = None,
    margin: float = 0.1,
):
    """Draw a swarm snapshot into a matplotlib ``Axes`` (for publication figures).

    Walls as a square, bonds as grey lines (each unordered pair once), robots as circles with
    their true radii in data units (metres), saturated robots with a small inner dot; equal
    aspect, no ticks.  ``species_names`` adds a legend.  Returns ``ax``.
    """
    hw = _check_half_width(half_width)
    pos, spc, bnd, cnt, r, col, sat, _ = _validate_swarm(
        positions, species, bonds, bond_counts, radii, colors, bounded, None
    )
    if species_names is not None and len(species_names) != r.shape[0]:
        raise ValueError(
            f"species_names must have one name per species type ({r.shape[0]}), "
            f"found {len(species_names)}"
        )
    try:
        from matplotlib.collections import LineCollection, PatchCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle, Rectangle
    except ImportError as exc:
        raise ImportError("plot_snapshot needs matplotlib: pip install matplotlib") from exc

    rgb = col.astype(np.float64) / 255.0
    wall = np.array(WALL_COLOR) / 255.0
    ax.add_patch(
        Rectangle((-hw, -hw), 2 * hw, 2 * hw, fill=False, edgecolor=wall, linewidth=1.5, zorder=0)
    )
    pairs = _bond_pairs(bnd, cnt)
    if pairs.size:
        segs = np.stack([pos[pairs[:, 0]], pos[pairs[:, 1]]], axis=1)
        ax.add_collection(
            LineCollection(segs, colors=[np.array(BOND_COLOR) / 255.0], linewidths=1.0, zorder=1)
        )
    finite = np.all(np.isfinite(pos), axis=1)
    idx = np.nonzero(finite)[0]
    if idx.size:
        circles = [Circle((pos[i, 0], pos[i, 1]), r[spc[i]]) for i in idx]
        face = rgb[spc[idx]]
        ax.add_collection(
            PatchCollection(
                circles, facecolors=face, edgecolors=face * 0.6, linewidths=0.5, zorder=2
            )
        )
        if sat is not None and np.any(sat[idx]):
            sidx = idx[sat[idx]]
            dots = [Circle((pos[i, 0], pos[i, 1]), 0.35 * r[spc[i]]) for i in sidx]
            dot_col = [
                (0.16, 0.16, 0.16) if _luminance(col[spc[i]]) > 140 else (1.0, 1.0, 1.0)
                for i in sidx
            ]
            ax.add_collection(
                PatchCollection(dots, facecolors=dot_col, edgecolors="none", zorder=3)
            )
    if species_names is not None:
        handles = [
            Line2D(
                [],
                [],
                marker="o",
                linestyle="",
                markerfacecolor=rgb[k],
                markeredgecolor=rgb[k] * 0.6,
                label=str(name),
            )
            for k, name in enumerate(species_names)
        ]
        ax.legend(handles=handles, loc="upper right", fontsize="small", frameon=False)
    lim = hw + margin
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title is not None:
        ax.set_title(title)
    return ax
