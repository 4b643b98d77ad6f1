"""Drawing helpers of ``swarm-chem play``: the arena (:class:`ArenaRenderer`, the renderer's
:class:`~swarm_chem_env.render.scene.Scene` with its background cached), the side panel
(redrawn line by line, only where a line changed), the help overlay, anchor flags, polygon
walls, and the PNG writer (Pillow).

Text is the renderer's (:mod:`swarm_chem_env.render.font`): DejaVu Sans Mono, anti-aliased, on a
fixed grid of ``CHAR_W`` = 12 pixels per character and 14-pixel text rows (descenders take up to
2 more rows, inside a panel line's ``LINE_H`` = 18), or the 5x7 bitmap font at scale 2 on the
same grid when Pillow or the font file is missing.  A recorded GIF halves the frames by taking
every other pixel, so its text is a subsample of the anti-aliased glyphs, not an exact copy
(the bitmap font's 2x2 pixel blocks were kept exactly).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .._io import atomic_write
from ..render.font import FONT_SCALE, GLYPH_ADVANCE, GLYPH_H, TEXT_DESCENT, blit_text
from ..render.raster import FrameLayout, disc_pixels, stamp
from ..render.scene import Scene, SwarmArrays

__all__ = ["LINE_H", "ArenaRenderer", "Line", "Panel", "draw_help", "draw_rings",
           "write_png", "CHAR_W"]

CHAR_W = GLYPH_ADVANCE  # pixels per character
TEXT_H = GLYPH_H * FONT_SCALE  # 14
LINE_H = TEXT_H + 4  # 18: one panel line
PAD = 8

PANEL_BG = (244, 244, 240)
PANEL_EDGE = (190, 190, 185)
FG = (20, 20, 20)
DIM = (140, 140, 140)
HEAD = (30, 70, 150)
WARN = (180, 40, 20)
GOOD = (20, 120, 40)
ROW_MARK = (255, 236, 170)
CELL_MARK = (255, 190, 70)
BOUND_MARK = (175, 210, 255)


class Line(tuple):
    """One panel line: ``Line(text, fg, bg, marks)``; ``marks`` are ``(first char, end char,
    colour)`` spans drawn behind the text. Lines compare equal iff they draw the same."""

    __slots__ = ()

    def __new__(cls, text: str = "", fg=FG, bg=None, marks=()):
        return super().__new__(cls, (str(text), tuple(fg), None if bg is None else tuple(bg),
                                     tuple(marks)))

    @property
    def text(self) -> str:
        return self[0]


class ArenaRenderer:
    """:func:`~swarm_chem_env.render.render_frame`'s picture of a swarm, drawn into a given
    buffer with the static parts (background, walls, legend) kept from frame to frame.

    ``ArenaRenderer(half_width, radii, species_names, walls)`` (``walls``: a polygon arena's
    polygons, drawn instead of the square; empty or None for the square) or
    ``ArenaRenderer.from_scene(scene)``. ``draw(out, ...)`` draws into ``out`` (an (H, W, 3)
    uint8 array or a view of the frame buffer) exactly what ``render_frame(..., size=(W, H),
    species_names=names, walls=walls or None)`` returns (the tests compare them pixel for
    pixel): both draw with the same :class:`~swarm_chem_env.render.scene.Scene`, but here the
    scene's background is cached instead of redrawn, and the per-frame input checks are
    skipped (the simulator's state is valid by construction). The cache is rebuilt when the
    size or the set of species present changes.
    """

    def __init__(self, half_width: float, radii, species_names, walls=()):
        self.walls = walls  # as given: the live window compares it with its config's
        self._init(Scene.from_arrays(half_width, radii, species_names, walls=walls or None))

    @classmethod
    def from_scene(cls, scene: Scene) -> ArenaRenderer:
        """The renderer of a built scene (it must have species names: the legend)."""
        if scene.names is None:
            raise ValueError("ArenaRenderer needs a scene with species names (the legend), "
                             "found names=None; fix: Scene.from_config(config)")
        self = cls.__new__(cls)
        self.walls = () if scene.walls is None else scene.walls
        self._init(scene)
        return self

    def _init(self, scene: Scene) -> None:
        self.scene = scene
        self.half_width = scene.half_width
        self.radii = scene.radii
        self.names = list(scene.names)
        self.colors = scene.colors
        self._key = None
        self._bg: np.ndarray | None = None

    def layout(self, size: tuple[int, int]) -> FrameLayout:
        return self.scene.layout(size)

    def _background(self, size: tuple[int, int], present: tuple[int, ...]) -> np.ndarray:
        key = (size, present)
        if key != self._key:
            self._bg, self._key = self.scene.background(size, present), key
        return self._bg

    def draw(self, out: np.ndarray, positions, species, bonds, bond_counts, bounded=None, *,
             line: str = "", velocities=None) -> FrameLayout:
        """Draw the swarm into ``out``; ``line`` is the top band's text. Returns the layout."""
        h, w = out.shape[:2]
        present = tuple(int(k) for k in np.unique(species))
        bg = self._background((w, h), present)
        s = SwarmArrays(positions, species, bonds, bond_counts,
                        None if bounded is None else np.asarray(bounded, bool), velocities, None)
        return self.scene.draw(out, bg, s, line=line)


class Panel:
    """The side panel: ``draw(view, lines)`` writes ``lines`` into ``view`` (an (H, P, 3) slice
    of the frame buffer that nothing else draws on), touching only lines that changed since the
    last call on the same view."""

    def __init__(self):
        self._drawn: list[Line] = []
        self._shape: tuple[int, int] | None = None

    def invalidate(self) -> None:
        self._shape = None

    @property
    def capacity(self) -> int:
        h = 0 if self._shape is None else self._shape[0]
        return max(0, (h - 2 * PAD) // LINE_H)

    def draw(self, view: np.ndarray, lines: list[Line]) -> int:
        """Draw; returns the number of lines redrawn."""
        h, w = view.shape[:2]
        if self._shape != (h, w):
            view[...] = PANEL_BG
            view[:, :2] = PANEL_EDGE
            self._drawn = []
            self._shape = (h, w)
        cap = max(0, (h - 2 * PAD) // LINE_H)
        lines = list(lines[:cap])
        redrawn = 0
        for k in range(max(len(lines), len(self._drawn))):
            new = lines[k] if k < len(lines) else Line()
            old = self._drawn[k] if k < len(self._drawn) else None
            if new == old:
                continue
            self._draw_line(view, k, new)
            redrawn += 1
        self._drawn = lines
        return redrawn

    @staticmethod
    def _draw_line(view: np.ndarray, k: int, line: Line) -> None:
        text, fg, bg, marks = line
        top = PAD + k * LINE_H
        band = view[top:top + LINE_H, 4:]
        band[...] = PANEL_BG if bg is None else bg
        col0 = PAD
        for c0, c1, colour in marks:
            a = max(0, col0 - 4 + c0 * CHAR_W - 2)
            b = max(a, col0 - 4 + c1 * CHAR_W)
            band[:, a:b] = colour
        if text:
            blit_text(view, text, top + 2, col0, fg)


def draw_help(img: np.ndarray, rows: list[tuple[str, str]], title: str = "KEYS") -> None:
    """The help overlay: a pale box over ``img`` (the arena) with the bindings table."""
    h, w = img.shape[:2]
    key_w = max(len(k) for k, _ in rows) + 2
    need_w = (key_w + max(len(d) for _, d in rows)) * CHAR_W + 4 * PAD
    bw = min(w - 2 * PAD, need_w)
    bh = min(h - 2 * PAD, (len(rows) + 2) * LINE_H + 2 * PAD)
    r0 = (h - bh) // 2 // 2 * 2
    c0 = (w - bw) // 2 // 2 * 2
    box = img[r0:r0 + bh, c0:c0 + bw]
    box[...] = (box.astype(np.uint16) * 3 // 20 + 217).astype(np.uint8)  # 15% of the image
    box[:2] = HEAD
    box[-2:] = HEAD
    box[:, :2] = HEAD
    box[:, -2:] = HEAD
    row = PAD
    blit_text(box, title + "  (? to close)", row, 2 * PAD, HEAD)
    row += LINE_H + 10
    for keys, what in rows:
        if row + TEXT_H + TEXT_DESCENT > bh - PAD:
            break
        blit_text(box, keys, row, 2 * PAD, WARN)
        blit_text(box, what, row, 2 * PAD + key_w * CHAR_W, FG)
        row += LINE_H


def draw_rings(img: np.ndarray, rows: np.ndarray, cols: np.ndarray, inner: np.ndarray,
               width: float, colour) -> None:
    """Rings of ``width`` pixels just outside discs of radius ``inner`` (pixels) at (rows,
    cols): the anchor flags and the dragged robot's highlight."""
    for r, c, rad in zip(rows, cols, inner, strict=True):
        rr, cc, d2 = disc_pixels(np.array([r]), np.array([c]), float(rad) + width)
        ring = d2 > (float(rad) + 0.5) ** 2
        stamp(img, rr[ring], cc[ring], colour)


def write_png(img: np.ndarray, path: str | Path) -> Path:
    """Write an (H, W, 3) uint8 RGB image as a PNG (Pillow, matplotlib's image library; written
    to ``.tmp``, renamed)."""
    from PIL import Image

    path = Path(path)
    a = np.ascontiguousarray(img, np.uint8)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"write_png: expected an (H, W, 3) uint8 image, found {a.shape}")
    buf = io.BytesIO()
    Image.fromarray(a, "RGB").save(buf, format="PNG")
    return atomic_write(path, buf.getvalue())
