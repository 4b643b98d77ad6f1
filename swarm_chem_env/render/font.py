"""The viewer's built-in 5x7 bitmap font and text drawing (pure numpy, no font files).

Letters use capital shapes for both cases (5x7 has no room for descenders); a character without a
glyph is drawn as "?".  Glyphs are scaled by ``FONT_SCALE`` (2: 10x14 pixels) and advance by one
blank column, so one character takes ``GLYPH_ADVANCE`` = 12 pixels.  :func:`blit_text` is what
:func:`swarm_chem_env.render.raster.render_frame` uses for the step line and the legend.
"""

from __future__ import annotations

import numpy as np

# the bitmap font of the frames (raster.py) and of the live window's panel (play/)
__all__ = ["FONT_SCALE", "GLYPH_H", "GLYPH_ADVANCE", "blit_text"]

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


def _text_bitmap(text: str, max_width: int) -> np.ndarray:
    """Boolean (7*scale, k*advance) bitmap of ``text``, cut to ``max_width`` pixels."""
    n_chars = max(0, min(len(text), max_width // GLYPH_ADVANCE))
    if n_chars == 0:
        return np.zeros((GLYPH_H * FONT_SCALE, 0), dtype=bool)
    unknown = _GLYPH_INDEX["?"]
    idx = np.array([_GLYPH_INDEX.get(c.lower(), unknown) for c in text[:n_chars]], dtype=np.intp)
    glyphs = np.zeros((n_chars, GLYPH_H, _GLYPH_W + 1), dtype=bool)
    glyphs[:, :, :_GLYPH_W] = _GLYPHS[idx]
    line = glyphs.transpose(1, 0, 2).reshape(GLYPH_H, n_chars * (_GLYPH_W + 1))
    return np.repeat(np.repeat(line, FONT_SCALE, axis=0), FONT_SCALE, axis=1)


def blit_text(img: np.ndarray, text: str, row: int, col: int, color) -> int:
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
