"""Viewer for a chemistry-inspired robot swarm: RGB frames, a pygame window, videos, figures.

The swarm is drawn from the plain arrays of the internal layout (see ``SwarmState``):
``positions (n, 2)`` metres, ``species (n,)`` type indices, the directed bond lists
``bonds (n, S, M)`` with ``bond_counts (n, S)``, and optionally ``bounded (n,)`` (saturated robots)
and ``velocities (n, 2)``.  Nothing here imports gymnasium or pettingzoo, and nothing outside this
package depends on pixels: observations are never computed from frames.  The optional
dependencies are imported only when used: pygame when a window opens, imageio when a video is
written, matplotlib when a figure is drawn (``pip install 'swarm_chem_env[media]'`` for the first
two).

==============  ===============================================================================
Module          What it holds
==============  ===============================================================================
``raster``      the numpy drawing primitives of a frame (discs, line segments, walls,
                legend, input checks), the colours (:data:`SPECIES_COLORS`,
                :func:`species_colors`, ``*_COLOR``) and :func:`world_to_pixel`
``scene``       :func:`render_frame` (one snapshot to an ``(H, W, 3)`` uint8 RGB frame, pure
                numpy) and :class:`Scene`: the fixed drawing parameters of one swarm (radii,
                colours, names, symbols, walls), built once from a config
                (:meth:`Scene.from_config`) or checked arrays; draws frames
                (:meth:`Scene.frame`) and holds the one wall rule and pixel-radius rule every
                renderer uses
``font``        text: DejaVu Sans Mono (matplotlib's copy, rendered by Pillow, anti-aliased) on
                a 12-pixel character grid, or the built-in 5x7 bitmap font as the fallback
``window``      :class:`Viewer`: fixed drawing parameters of one swarm and, for
                ``render_mode="human"``, the pygame window (pygame imported lazily)
``video``       :func:`write_video`: frames to ``.gif`` / ``.mp4`` (imageio imported lazily)
``figures``     :func:`plot_snapshot` (and :func:`~.figures.plot_scene`, from a scene): the
                same picture in a matplotlib ``Axes``, true radii in metres (the paper's
                Fig. 3 panels)
``animate``     :func:`animate` (frames to a video file, streamed), :class:`Snapshot` and
                :func:`snapshot_frames` (snapshots of a running simulation to frames); used by
                ``envs.parallel.record_episode`` and ``reproduce.report.write_run_video``
==============  ===============================================================================

Legends (in frames and in :func:`plot_snapshot`) list only the species types present in the
swarm, so water's legend shows hydrogen and oxygen, not the preset's robot-less nitrogen and
carbon.

Layout of a frame: a text band on top ("step N" and optional text), the arena ``[-W, W]^2`` as a
square in the middle (world +y points up), and a band of the same height at the bottom that holds
the species legend when names are given.  Because the two bands are equal, the arena centre is the
image centre.  :func:`world_to_pixel` gives the pixel a world point falls in.
"""

from __future__ import annotations

from .animate import Snapshot, animate, snapshot_frames
from .figures import plot_snapshot
from .raster import (
    BACKGROUND_COLOR,
    BOND_COLOR,
    FLAG_COLOR,
    SPECIES_COLORS,
    TEXT_COLOR,
    VELOCITY_COLOR,
    WALL_COLOR,
    species_colors,
    world_to_pixel,
)
from .scene import Scene, render_frame
from .video import write_video
from .window import Viewer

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
    "render_frame",
    "Scene",
    "Viewer",
    "write_video",
    "plot_snapshot",
    "animate",
    "Snapshot",
    "snapshot_frames",
]
