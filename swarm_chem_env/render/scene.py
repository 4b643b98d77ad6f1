"""What every picture of one swarm shares, built once: :class:`Scene`.

A :class:`Scene` holds the drawing parameters that stay fixed while a swarm moves: the arena's
half width, one radius, colour, name and symbol per species TYPE, and the walls (a polygon
arena's polygons, or None for the square of ``half_width``).  It is built once per figure,
window or video, from a config (:meth:`Scene.from_config`, also given a ``Simulator``) or from
plain arrays (:meth:`Scene.from_arrays`, which runs the input checks), and then draws any number
of frames: :meth:`Scene.frame` is :func:`render_frame` (also here: one frame from plain
arrays, checked, through a scene built for it) without re-checking or rebuilding the fixed
parts.  The one wall rule lives here (:meth:`Scene.draw_walls`: the polygons when given, else
the square), and so does the one pixel radius rule (:meth:`Scene.radius_px`).

A frame is drawn in two layers: :meth:`Scene.background` (the background colour, the walls,
the cleared text band and, with a legend, the legend band), which a live window can keep from
frame to frame, and :meth:`Scene.draw` (the swarm over a copy of the background, then the bands
restored from it and the top line of text).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .font import blit_text
from .projection import View3D, draw_swarm_3d
from .raster import (
    BACKGROUND_COLOR,
    MIN_RADIUS_PX,
    SIDE_MARGIN,
    TEXT_BAND,
    TEXT_BAND_PAD,
    TEXT_COLOR,
    WALL_COLOR,
    WALL_WIDTH,
    FrameLayout,
    check_colors,
    check_half_width,
    check_radii,
    check_size,
    check_walls,
    draw_flags,
    draw_legend,
    draw_polygons,
    draw_swarm,
    draw_walls,
    present_species,
    validate_swarm,
)

__all__ = ["Scene", "SwarmArrays", "render_frame"]


class SwarmArrays(NamedTuple):
    """One snapshot's arrays after :meth:`Scene.check` (``bounded``, ``velocities``, ``flags``
    may be None)."""

    positions: np.ndarray
    species: np.ndarray
    bonds: np.ndarray
    bond_counts: np.ndarray
    bounded: np.ndarray | None
    velocities: np.ndarray | None
    flags: np.ndarray | None


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


def _names(species_names, n_types: int, what: str = "species_names") -> tuple[str, ...] | None:
    if species_names is None:
        return None
    names = [species_names] if isinstance(species_names, str) else list(species_names)
    if len(names) != n_types:
        raise ValueError(
            f"{what} must have one name per species type ({n_types} radii), found "
            f"{len(names)}: {names!r}; fix: pass config.{what}"
        )
    return tuple(str(s) for s in names)


@dataclass(frozen=True, eq=False)
class Scene:
    """The fixed drawing parameters of one swarm (see the module docstring).

    Attributes:
        half_width: W, the arena is [-W, W]^2 metres; sets the frame's scale.
        radii: (S,) float64 robot radius per species type, metres (read-only).
        colors: (S, 3) uint8 RGB per species type (read-only).
        names: one name per species type (the legend), or None: no legend.
        symbols: one chemical symbol per species type, or None.
        walls: closed polygons ((k, 2) float64 arrays, metres) drawn instead of the square of
            ``half_width``, or None for the square.
        dim: 2, or 3: the swarm lives in the cube [-W, W]^3 and is drawn through a turning
            view (:mod:`.projection`): frames take (n, 3) positions.
    """

    half_width: float
    radii: np.ndarray
    colors: np.ndarray
    names: tuple[str, ...] | None = None
    symbols: tuple[str, ...] | None = None
    walls: tuple[np.ndarray, ...] | None = None
    dim: int = 2

    @classmethod
    def from_arrays(cls, half_width, radii, species_names: Sequence[str] | None = None, *,
                    colors=None, walls=None, symbols: Sequence[str] | None = None,
                    dim: int = 2) -> Scene:
        """Checked scene from plain values (what :func:`render_frame` takes): ``radii`` one per
        species type (metres), ``colors`` (S, 3) RGB 0-255 or None for the default palette,
        ``walls`` closed polygons or None for the square, ``dim`` 2 or 3 (the cube). ValueError
        on bad input."""
        hw = check_half_width(half_width)
        r = check_radii(radii)
        col = check_colors(colors, r.shape[0])
        if dim not in (2, 3) or (dim == 3 and walls is not None):
            raise ValueError(f"dim: expected 2, or 3 without walls (the cube), found {dim!r}"
                             f"{' with walls' if walls is not None else ''}")
        polys = None if walls is None else tuple(_frozen(p) for p in check_walls(walls))
        return cls(hw, _frozen(r), _frozen(col), _names(species_names, r.shape[0]),
                   _names(symbols, r.shape[0], "symbols"), polys, int(dim))

    @classmethod
    def from_config(cls, config: Any, *, colors=None, legend: bool = True) -> Scene:
        """The scene of a ``SwarmConfig`` (or of anything with a ``.config``, e.g. a
        ``Simulator``): its radii, names, symbols, ``world.half_width`` and, for a polygon
        arena, ``world.walls``; ``colors`` default to :func:`species_colors`; ``legend=False``
        leaves the names out (frames without a legend)."""
        config = getattr(config, "config", config)
        world = config.world
        walls = world.walls if world.arena == "polygon" and world.walls else None
        return cls.from_arrays(world.half_width, config.radii,
                               config.species_names if legend else None, colors=colors,
                               walls=walls, symbols=config.symbols, dim=world.dim)

    @property
    def n_types(self) -> int:
        return int(self.radii.shape[0])

    def layout(self, size: tuple[int, int]) -> FrameLayout:
        """The pixel layout of a (width, height) frame of this arena (3-D: of the cube's
        circumscribed sphere, radius √3·W, which holds every view of the cube)."""
        return FrameLayout(self.half_width * (3.0 ** 0.5 if self.dim == 3 else 1.0), size)

    def radius_px(self, layout: FrameLayout) -> np.ndarray:
        """(S,) drawn radius in pixels per species type: ``max(radius * scale, 1.5)``."""
        return np.maximum(self.radii * layout.scale, MIN_RADIUS_PX)

    def wall_polygons(self) -> list[np.ndarray]:
        """The drawn walls as closed polygons: ``walls``, or the square of ``half_width``."""
        if self.walls is not None:
            return list(self.walls)
        hw = self.half_width
        return [np.array([(-hw, -hw), (hw, -hw), (hw, hw), (-hw, hw)])]

    def draw_walls(self, img: np.ndarray, layout: FrameLayout) -> None:
        """The walls into ``img``: every polygon edge when ``walls`` is given, else the square
        (3-D: nothing; the cube's edges depend on the view and are drawn with the swarm)."""
        if self.dim == 3:
            return
        if self.walls is None:
            draw_walls(img, layout)
        else:
            draw_polygons(img, layout, self.walls, WALL_COLOR, WALL_WIDTH)

    def check(self, positions, species, bonds, bond_counts, bounded=None, velocities=None,
              flags=None) -> SwarmArrays:
        """Checked arrays of one snapshot (shapes as :func:`render_frame` documents them)."""
        pos, spc, bnd, cnt, sat, vel = validate_swarm(
            positions, species, bonds, bond_counts, self.n_types, bounded, velocities)
        if pos.shape[1] != self.dim:
            raise ValueError(f"positions: expected shape (n, {self.dim}) for this {self.dim}-D "
                             f"scene, found {pos.shape}; fix: Scene.from_config(config)")
        if flags is not None:
            flags = np.asarray(flags)
            if flags.shape != (pos.shape[0],):
                raise ValueError(f"flags must have shape (n,) = ({pos.shape[0]},), found "
                                 f"{flags.shape}; fix: one bool per robot")
            flags = flags.astype(bool)
        return SwarmArrays(pos, spc, bnd, cnt, sat, vel, flags)

    def background(self, size: tuple[int, int], present: Sequence[int] | None) -> np.ndarray:
        """A new (H, W, 3) frame holding only the static parts: background, walls, the cleared
        top band and, when ``present`` (the species types to list) is given, the legend band."""
        w, h = size
        bg = np.empty((h, w, 3), np.uint8)
        bg[...] = BACKGROUND_COLOR
        self.draw_walls(bg, self.layout(size))
        bg[:TEXT_BAND] = BACKGROUND_COLOR
        if present is not None:
            bg[h - TEXT_BAND:] = BACKGROUND_COLOR
            if self.names is not None:
                keep = [int(k) for k in present]
                draw_legend(bg, [self.names[k] for k in keep], self.colors[keep])
        return bg

    def draw(self, out: np.ndarray, bg: np.ndarray, s: SwarmArrays, *, line: str = "",
             legend: bool = True, view: View3D | None = None) -> FrameLayout:
        """Draw snapshot ``s`` into ``out`` over ``bg`` (:meth:`background` of out's size): the
        swarm, flags, then the top band (and the legend band when ``legend``) restored from
        ``bg`` so robots pushed past the walls never hide the text, then ``line`` in the top
        band; a 3-D swarm through ``view`` (default :class:`~.projection.View3D`). No input
        checks (see :meth:`check`). Returns the layout."""
        h, w = out.shape[:2]
        np.copyto(out, bg)
        layout = self.layout((w, h))
        if self.dim == 3:
            rows, cols, robot_px = draw_swarm_3d(
                out, layout, self.half_width, view or View3D(), s.positions, s.species,
                s.bonds, s.bond_counts, self.radii, self.colors, s.bounded)
        else:
            rows, cols, radius_px = draw_swarm(out, layout, s.positions, s.species, s.bonds,
                                               s.bond_counts, s.velocities, self.radii,
                                               self.colors, s.bounded)
            robot_px = radius_px[s.species]
        if s.flags is not None and np.any(s.flags):
            ok = s.flags & np.isfinite(rows) & np.isfinite(cols)
            draw_flags(out, rows[ok], cols[ok], robot_px[ok])
        out[:TEXT_BAND] = bg[:TEXT_BAND]
        if line:
            blit_text(out, line, TEXT_BAND_PAD, SIDE_MARGIN, TEXT_COLOR)
        if legend:
            out[h - TEXT_BAND:] = bg[h - TEXT_BAND:]
        return layout

    def frame(self, positions, species, bonds, bond_counts, bounded=None, *,
              step: int | None = None, text: str | None = None,
              size: tuple[int, int] = (600, 600), velocities=None, legend: bool = True,
              flags=None, view: View3D | None = None) -> np.ndarray:
        """:func:`render_frame` of this scene: a new (H, W, 3) uint8 frame; the legend (when
        the scene has names and ``legend``) lists the species types present. A 3-D scene draws
        through ``view``, by default the view turning with ``step``
        (:meth:`~.projection.View3D.at`)."""
        wh = check_size(size)
        s = self.check(positions, species, bonds, bond_counts, bounded, velocities, flags)
        legend = legend and self.names is not None
        present = present_species(s.species) if legend else None
        out = np.empty((wh[1], wh[0], 3), np.uint8)
        if self.dim == 3 and view is None:
            view = View3D.at(step)
        self.draw(out, self.background(wh, present), s, line=_top_line(step, text),
                  legend=legend, view=view)
        return out


def _top_line(step: int | None, text: str | None) -> str:
    """The top band's text: "step N", then ``text`` after two spaces."""
    line = "" if step is None else f"step {int(step)}"
    if text:
        line = f"{line}  {text}" if line else str(text)
    return line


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
    walls=None,
    flags=None,
    view: View3D | None = None,
) -> np.ndarray:
    """Rasterise one swarm snapshot into an RGB image.

    Args:
        positions: (n, 2) float metres; (n, 3) for a 3-D swarm in the cube [-W, W]^3, drawn
            through ``view`` (default: the view turning with ``step``, :mod:`.projection`).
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
        species_names: one name per species TYPE; if given, the bottom band holds a legend of
            coloured squares and names for the types present in ``species`` (a type no robot
            has, such as carbon in the water preset, is left out).
        walls: closed polygons (each a sequence of (x, y) vertices, metres; e.g.
            ``config.world.walls`` of a polygon arena) drawn instead of the square of
            ``half_width`` (which still sets the scale: keep the polygons within it).
        flags: (n,) bool robots marked with a red pennant (the paper's flagged anchors).

    Returns:
        (height, width, 3) uint8 RGB array.  White background; arena walls, bonds (grey, each
        unordered pair once), robots as filled discs, then the text band.
    """
    dim = int(np.shape(positions)[1]) if np.ndim(positions) == 2 else 2
    scene = Scene.from_arrays(half_width, radii, species_names, colors=colors, walls=walls,
                              dim=3 if dim == 3 else 2)
    return scene.frame(positions, species, bonds, bond_counts, bounded, step=step, text=text,
                       size=size, velocities=velocities, flags=flags, view=view)
