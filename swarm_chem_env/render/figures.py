"""Matplotlib figures of a swarm: :func:`plot_snapshot`, and :func:`new_figure`, the blank
figure every report figure starts from.

The same picture as :func:`~swarm_chem_env.render.scene.render_frame`, drawn into a matplotlib
``Axes`` with the robots' true radii in data units, for publication figures (the paper's Fig. 3
panels).  matplotlib is imported when a figure is drawn, and only through its object API.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .raster import BOND_COLOR, FLAG_COLOR, WALL_COLOR, bond_pairs, luminance, present_species
from .scene import Scene

__all__ = ["plot_snapshot", "plot_scene", "plot_scene_3d", "new_figure"]


def new_figure(figsize):
    """A matplotlib ``Figure`` (constrained layout) on its own Agg canvas: no pyplot, no global
    state, safe in worker processes and without a display."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError("the figures need matplotlib: pip install matplotlib") from exc
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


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
    walls=None,
    flags=None,
):
    """Draw a swarm snapshot into a matplotlib ``Axes`` (for publication figures).

    Walls as a square, bonds as grey lines (each unordered pair once), robots as circles with
    their true radii in data units (metres), saturated robots with a small inner dot; equal
    aspect, no ticks.  ``species_names`` (one name per species TYPE) adds a legend of the types
    present in ``species`` (a type no robot has is left out).  ``walls`` (closed polygons of
    (x, y) vertices, e.g. a polygon arena's ``config.world.walls``) are drawn instead of the
    square of ``half_width``; ``flags`` ((n,) bool) marks robots with a red flag (the paper's
    flagged anchors).  Returns ``ax``.  :func:`plot_scene` draws the same from a
    :class:`~swarm_chem_env.render.scene.Scene`.
    """
    dim = 3 if np.ndim(positions) == 2 and np.shape(positions)[1] == 3 else 2
    scene = Scene.from_arrays(half_width, radii, species_names, colors=colors, walls=walls,
                              dim=dim)
    return plot_scene(ax, scene, positions, species, bonds, bond_counts, bounded=bounded,
                      flags=flags, title=title, margin=margin)


def plot_scene(ax, scene: Scene, positions, species, bonds, bond_counts, *, bounded=None,
               flags=None, title: str | None = None, margin: float = 0.1):
    """:func:`plot_snapshot` with the fixed parts (arena, radii, colours, names, walls) taken
    from ``scene``; the legend is drawn when the scene has names. Returns ``ax``. A 3-D scene
    is drawn by :func:`plot_scene_3d` (``ax`` then a 3-D Axes)."""
    if scene.dim == 3:
        return plot_scene_3d(ax, scene, positions, species, bonds, bond_counts, bounded=bounded,
                             flags=flags, title=title)
    s = scene.check(positions, species, bonds, bond_counts, bounded, None, flags)
    try:
        from matplotlib.patches import Polygon, Rectangle
    except ImportError as exc:
        raise ImportError("plot_snapshot needs matplotlib: pip install matplotlib") from exc
    hw = scene.half_width
    wall = np.array(WALL_COLOR) / 255.0
    if scene.walls is None:
        ax.add_patch(Rectangle((-hw, -hw), 2 * hw, 2 * hw, fill=False, edgecolor=wall,
                               linewidth=1.5, zorder=0))
    else:
        for poly in scene.walls:
            ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor=wall, linewidth=1.5,
                                 zorder=0))
    _plot_bonds(ax, s)
    finite = np.all(np.isfinite(s.positions), axis=1)
    _plot_robots(ax, scene, s, finite)
    if s.flags is not None:
        _plot_flags(ax, scene, s, finite)
    if scene.names is not None:
        _plot_legend(ax, scene, s.species)
    lim = hw + margin
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title is not None:
        ax.set_title(title)
    return ax


def plot_scene_3d(ax, scene: Scene, positions, species, bonds, bond_counts, *, bounded=None,
                  flags=None, title: str | None = None, azimuth: float = 30.0,
                  elevation: float = 20.0):
    """A 3-D snapshot (positions (n, 3)) into a matplotlib 3-D ``Axes``
    (``fig.add_subplot(projection="3d")``): the cube's edges, bonds as grey lines, robots as
    spheres' markers of their species colour, saturated robots with a dark edge; matplotlib's
    depth shading fades the far ones. Seen from ``azimuth``/``elevation`` degrees. Returns
    ``ax``."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    if getattr(ax, "name", "") != "3d":
        raise ValueError("plot_scene_3d: expected a 3-D Axes, found a 2-D one; fix: "
                         "fig.add_subplot(projection='3d')")
    s = scene.check(positions, species, bonds, bond_counts, bounded, None, flags)
    from .projection import cube_edges

    W = scene.half_width
    wall = np.array(WALL_COLOR) / 255.0
    ax.add_collection3d(Line3DCollection(cube_edges(W), colors=[wall], linewidths=0.8))
    pairs = bond_pairs(s.bonds, s.bond_counts)
    if pairs.size:
        segs = np.stack([s.positions[pairs[:, 0]], s.positions[pairs[:, 1]]], axis=1)
        ax.add_collection3d(Line3DCollection(segs, colors=[np.array(BOND_COLOR) / 255.0],
                                             linewidths=0.8))
    rgb = scene.colors.astype(np.float64) / 255.0
    pos = s.positions
    finite = np.all(np.isfinite(pos), axis=1)
    # marker area in points² from the true radius: the axes span ~2W over ~3 inches
    size = (scene.radii[s.species] / (2.0 * W) * 3.0 * 72.0 * 2.0) ** 2
    edge = np.where((s.bounded if s.bounded is not None else np.zeros(len(pos), bool))[:, None],
                    np.array([[0.15, 0.15, 0.15]]), rgb[s.species] * 0.6)
    ax.scatter(pos[finite, 0], pos[finite, 1], pos[finite, 2], s=size[finite],
               c=rgb[s.species[finite]], edgecolors=edge[finite], linewidths=0.6,
               depthshade=True)
    if scene.names is not None:
        _plot_legend(ax, scene, s.species)
    for set_lim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        set_lim(-W, W)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.view_init(elev=elevation, azim=azimuth)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])
    if title is not None:
        ax.set_title(title)
    return ax


def _plot_bonds(ax, s) -> None:
    """Grey lines, each unordered bonded pair once."""
    from matplotlib.collections import LineCollection

    pairs = bond_pairs(s.bonds, s.bond_counts)
    if pairs.size:
        segs = np.stack([s.positions[pairs[:, 0]], s.positions[pairs[:, 1]]], axis=1)
        ax.add_collection(
            LineCollection(segs, colors=[np.array(BOND_COLOR) / 255.0], linewidths=1.0, zorder=1)
        )


def _plot_robots(ax, scene: Scene, s, finite: np.ndarray) -> None:
    """Circles of the true radii (a darker rim), and a small inner dot on saturated robots."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    pos, spc, sat, r, col = s.positions, s.species, s.bounded, scene.radii, scene.colors
    idx = np.nonzero(finite)[0]
    if not idx.size:
        return
    circles = [Circle((pos[i, 0], pos[i, 1]), r[spc[i]]) for i in idx]
    face = (col.astype(np.float64) / 255.0)[spc[idx]]
    ax.add_collection(
        PatchCollection(circles, facecolors=face, edgecolors=face * 0.6, linewidths=0.5, zorder=2)
    )
    if sat is not None and np.any(sat[idx]):
        sidx = idx[sat[idx]]
        dots = [Circle((pos[i, 0], pos[i, 1]), 0.35 * r[spc[i]]) for i in sidx]
        dot_col = [
            (0.16, 0.16, 0.16) if luminance(col[spc[i]]) > 140 else (1.0, 1.0, 1.0)
            for i in sidx
        ]
        ax.add_collection(PatchCollection(dots, facecolors=dot_col, edgecolors="none", zorder=3))


def _plot_flags(ax, scene: Scene, s, finite: np.ndarray) -> None:
    """A red flag on a pole above each flagged robot."""
    from matplotlib.patches import Polygon

    red = np.array(FLAG_COLOR) / 255.0
    for i in np.nonzero(s.flags & finite)[0]:
        x, y, rad = s.positions[i, 0], s.positions[i, 1], scene.radii[s.species[i]]
        h = max(3.0 * rad, 0.12)
        ax.plot([x, x], [y, y + h], color="0.2", linewidth=0.8, zorder=4)
        ax.add_patch(Polygon([(x, y + h), (x + 0.7 * h, y + 0.75 * h), (x, y + 0.5 * h)],
                             closed=True, facecolor=red, edgecolor=red * 0.6, linewidth=0.5,
                             zorder=4))


def _plot_legend(ax, scene: Scene, species: np.ndarray) -> None:
    """A legend of the species types present."""
    from matplotlib.lines import Line2D

    rgb = scene.colors.astype(np.float64) / 255.0
    handles = [
        Line2D([], [], marker="o", linestyle="", markerfacecolor=rgb[k],
               markeredgecolor=rgb[k] * 0.6, label=scene.names[k])
        for k in present_species(species)
    ]
    ax.legend(handles=handles, loc="upper right", fontsize="small", frameon=False)
