"""Matplotlib figures of a swarm: :func:`plot_snapshot`, and :func:`new_figure`, the blank
figure every report figure starts from.

The same picture as :func:`~swarm_chem_env.render.raster.render_frame`, drawn into a matplotlib
``Axes`` with the robots' true radii in data units, for publication figures (the paper's Fig. 3
panels).  matplotlib is imported when a figure is drawn, and only through its object API.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .raster import (
    BOND_COLOR,
    FLAG_COLOR,
    WALL_COLOR,
    _bond_pairs,
    _check_half_width,
    _check_walls,
    _luminance,
    _present_species,
    _validate_swarm,
)

__all__ = ["plot_snapshot", "new_figure"]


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
    flagged anchors).  Returns ``ax``.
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
        from matplotlib.patches import Circle, Polygon, Rectangle
    except ImportError as exc:
        raise ImportError("plot_snapshot needs matplotlib: pip install matplotlib") from exc

    rgb = col.astype(np.float64) / 255.0
    wall = np.array(WALL_COLOR) / 255.0
    if walls is None:
        ax.add_patch(Rectangle((-hw, -hw), 2 * hw, 2 * hw, fill=False, edgecolor=wall,
                               linewidth=1.5, zorder=0))
    else:
        for poly in _check_walls(walls):
            ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor=wall, linewidth=1.5,
                                 zorder=0))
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
    if flags is not None:
        fl = np.asarray(flags)
        if fl.shape != (pos.shape[0],):
            raise ValueError(f"flags must have shape (n,) = ({pos.shape[0]},), found {fl.shape}")
        fidx = np.nonzero(fl.astype(bool) & finite)[0]
        red = np.array(FLAG_COLOR) / 255.0
        for i in fidx:
            x, y, rad = pos[i, 0], pos[i, 1], r[spc[i]]
            h = max(3.0 * rad, 0.12)
            ax.plot([x, x], [y, y + h], color="0.2", linewidth=0.8, zorder=4)
            ax.add_patch(Polygon([(x, y + h), (x + 0.7 * h, y + 0.75 * h), (x, y + 0.5 * h)],
                                 closed=True, facecolor=red, edgecolor=red * 0.6,
                                 linewidth=0.5, zorder=4))
    if species_names is not None:
        names = [str(s) for s in species_names]
        handles = [
            Line2D(
                [],
                [],
                marker="o",
                linestyle="",
                markerfacecolor=rgb[k],
                markeredgecolor=rgb[k] * 0.6,
                label=names[k],
            )
            for k in _present_species(spc)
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
