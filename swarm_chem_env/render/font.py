"""Text in the frames and the live window: DejaVu Sans Mono (anti-aliased), or a 5x7 bitmap font.

:func:`blit_text` draws a line of text on a fixed character grid: every character takes
``GLYPH_ADVANCE`` = 12 pixels and the text box is ``GLYPH_H * FONT_SCALE`` = 14 pixels high (the
layout of the frames' bands and of the live window's panel is built on this grid).  The glyphs
come from matplotlib's bundled DejaVu Sans Mono (``mpl-data/fonts/ttf/DejaVuSansMono.ttf``),
rendered by Pillow's FreeType at :data:`FONT_PX` pixels, each centred in its 12-pixel cell, lower
and upper case as given, and alpha-blended onto the uint8 image (descenders hang up to
``TEXT_DESCENT`` = 2 pixels below the 14-pixel box).  Alpha masks are cached per character and
per string (:func:`functools.lru_cache`), so redrawing the same or similar text costs a copy and
a blend.

Fallback: when Pillow cannot be imported or the font file is not found (matplotlib missing), the
text is drawn with the built-in 5x7 bitmap font kept here (pure numpy, no font files): capital
shapes for both cases (5x7 has no room for descenders), a character without a glyph drawn as
"?", glyphs scaled by ``FONT_SCALE`` (2: 10x14 pixels) plus one blank column, on the same
12-pixel grid.  :func:`font_name` says which one is in use.
"""

from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path

import numpy as np

# the font of the frames (raster.py) and of the live window's panel (play/)
__all__ = ["FONT_SCALE", "GLYPH_H", "GLYPH_ADVANCE", "FONT_PX", "TEXT_DESCENT", "blit_text",
           "font_name"]

FONT_SCALE = 2
_GLYPH_W, GLYPH_H = 5, 7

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
    table = np.zeros((len(chars), GLYPH_H, _GLYPH_W), dtype=bool)
    for g, ch in enumerate(chars):
        rows = _GLYPH_ROWS[ch].split()
        if len(rows) != GLYPH_H or any(len(r) != _GLYPH_W for r in rows):
            raise AssertionError(f"glyph {ch!r} is not {_GLYPH_W}x{GLYPH_H}")
        table[g] = np.array([[c == "#" for c in r] for r in rows], dtype=bool)
    return {ch: g for g, ch in enumerate(chars)}, table


_GLYPH_INDEX, _GLYPHS = _build_font()
GLYPH_ADVANCE = (_GLYPH_W + 1) * FONT_SCALE  # pixels per character, one blank column between glyphs


FONT_PX = 15  # DejaVu Sans Mono's em in pixels: capitals 11 px high, advance 9 px (cell: 12)
TEXT_DESCENT = 2  # rows below the 14-pixel text box that descenders may take
_CELL_H = GLYPH_H * FONT_SCALE + TEXT_DESCENT  # 16: rows of a TrueType text mask
_BASELINE = 12  # the baseline's row in a mask: capitals take rows 1..11, descenders 12..15
_FONT_FILE = "mpl-data/fonts/ttf/DejaVuSansMono.ttf"


def _bitmap_mask(text: str, n_chars: int) -> np.ndarray:
    """uint8 alpha (0 or 255) of the first ``n_chars`` of ``text`` in the 5x7 bitmap font,
    shape (7*scale, n_chars*advance)."""
    unknown = _GLYPH_INDEX["?"]
    idx = np.array([_GLYPH_INDEX.get(c.lower(), unknown) for c in text[:n_chars]], dtype=np.intp)
    glyphs = np.zeros((n_chars, GLYPH_H, _GLYPH_W + 1), dtype=bool)
    glyphs[:, :, :_GLYPH_W] = _GLYPHS[idx]
    line = glyphs.transpose(1, 0, 2).reshape(GLYPH_H, n_chars * (_GLYPH_W + 1))
    big = np.repeat(np.repeat(line, FONT_SCALE, axis=0), FONT_SCALE, axis=1)
    return big.astype(np.uint8) * np.uint8(255)


def _font_path() -> Path | None:
    """matplotlib's DejaVu Sans Mono, found without importing matplotlib; None if absent."""
    try:
        spec = importlib.util.find_spec("matplotlib")
    except (ImportError, ValueError):
        return None
    for root in (spec.submodule_search_locations or []) if spec is not None else []:
        path = Path(root) / _FONT_FILE
        if path.is_file():
            return path
    return None


@lru_cache(maxsize=1)
def _truetype():
    """Pillow's FreeType font of DejaVu Sans Mono at ``FONT_PX``, or None (Pillow or the font
    file missing, or the file unreadable): then the bitmap font is used."""
    path = _font_path()
    if path is None:
        return None
    try:
        from PIL import ImageFont

        return ImageFont.truetype(str(path), FONT_PX)
    except (ImportError, OSError):
        return None


def font_name() -> str:
    """``"DejaVu Sans Mono"`` when text is drawn with the TrueType font, else ``"bitmap 5x7"``."""
    return "bitmap 5x7" if _truetype() is None else "DejaVu Sans Mono"


@lru_cache(maxsize=512)
def _glyph_mask(ch: str, size: int) -> np.ndarray:
    """uint8 alpha (``_CELL_H``, ``GLYPH_ADVANCE``) of one character of the TrueType font at
    ``size`` pixels, centred in its cell, baseline at row ``_BASELINE``."""
    from PIL import Image, ImageDraw

    font = _truetype()
    cell = Image.new("L", (GLYPH_ADVANCE, _CELL_H), 0)
    x = (GLYPH_ADVANCE - font.getlength(ch)) / 2.0
    ImageDraw.Draw(cell).text((x, _BASELINE), ch, fill=255, font=font, anchor="ls")
    mask = np.asarray(cell, dtype=np.uint8).copy()
    mask.flags.writeable = False
    return mask


@lru_cache(maxsize=512)
def _text_mask(text: str, size: int) -> np.ndarray:
    """uint8 alpha mask of ``text``: one cell per character (TrueType at ``size`` pixels, or
    the bitmap font when it is not available); read-only, cached."""
    if not text:
        mask = np.zeros((_CELL_H if _truetype() is not None else GLYPH_H * FONT_SCALE, 0),
                        np.uint8)
    elif _truetype() is None:
        mask = _bitmap_mask(text, len(text))
    else:
        mask = np.concatenate([_glyph_mask(c, size) for c in text], axis=1)
    mask.flags.writeable = False
    return mask


def blit_text(img: np.ndarray, text: str, row: int, col: int, color) -> int:
    """Draw ``text`` with its top-left corner at (row, col); return the column after it.

    Each character takes ``GLYPH_ADVANCE`` pixels; characters that do not fit whole in the
    image's width are left out, so the return value is ``col + GLYPH_ADVANCE * (characters
    drawn)`` (``col`` when nothing fits).  The glyphs are blended onto ``img`` ((H, W, 3) uint8)
    with their anti-aliased coverage: fully covered pixels get exactly ``color``.
    """
    h, w = img.shape[:2]
    if col >= w or row >= h:
        return col
    n_chars = max(0, min(len(text), (w - col) // GLYPH_ADVANCE))
    if n_chars == 0:
        return col
    mask = _text_mask(text[:n_chars], FONT_PX)
    bh = min(mask.shape[0], h - row)
    bw = mask.shape[1]
    region = img[row : row + bh, col : col + bw]
    # blend on (rows, columns * 3) arrays: numpy's fast loops need no size-3 inner axis
    alpha = np.repeat(mask[:bh], 3, axis=1).astype(np.uint16)
    mixed = region.reshape(bh, bw * 3).astype(np.uint16)
    mixed *= 255 - alpha
    alpha *= np.tile(np.asarray(color, dtype=np.uint16), bw)
    mixed += alpha
    mixed += 127
    mixed //= 255
    region[...] = mixed.reshape(bh, bw, 3)
    return col + bw
