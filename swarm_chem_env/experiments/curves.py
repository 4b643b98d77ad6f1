"""Learning-curve figures: many runs' curves on one grid, their mean or IQM with a band, and
horizontal reference lines (baselines).

A run's curve is a list of ``(x, y)`` points (x: frames, simulated iterations, episodes —
increasing). :func:`on_grid` puts runs on a common grid (as a step function: the last value at
or before each grid point, ``before`` until the first; or linearly interpolated), :func:`summary`
reduces the runs per grid point and :func:`plot_runs` / :func:`curve_figure` draw them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .intervals import iqm, mean_ci, stratified_bootstrap

__all__ = ["on_grid", "summary", "plot_runs", "curve_figure", "STATS", "BANDS"]

STATS = ("mean", "iqm")
BANDS = ("minmax", "ci", "bootstrap", "none")


def on_grid(runs: Sequence[Sequence[tuple[float, float]]], grid, step: bool = True,
            before: float = 0.0) -> np.ndarray:
    """``(runs, len(grid))``: each run's curve at the grid points (``step``: its last value at
    or before the point, ``before`` ahead of its first; else linear interpolation, flat past
    its ends)."""
    g = np.asarray(grid, dtype=np.float64)
    out = np.empty((len(runs), g.size))
    for i, pts in enumerate(runs):
        if len(pts) == 0:
            raise ValueError(f"on_grid: expected points (x, y) in every run, found run {i} "
                             "empty; fix: leave it out")
        x = np.array([p[0] for p in pts], float)
        y = np.array([p[1] for p in pts], float)
        if step:
            idx = np.searchsorted(x, g, side="right") - 1
            out[i] = np.where(idx >= 0, y[np.clip(idx, 0, None)], before)
        else:
            out[i] = np.interp(g, x, y)
    return out


def summary(ys, stat: str = "mean", band: str = "minmax", confidence: float = 0.95,
            reps: int = 500, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre, low, high) per grid point of ``ys`` (``(runs, points)``): ``stat`` ``"mean"``
    or ``"iqm"``; ``band`` ``"minmax"`` (the runs' range), ``"ci"`` (the mean's t-interval),
    ``"bootstrap"`` (the ``stat``'s bootstrap interval over runs) or ``"none"``."""
    if stat not in STATS or band not in BANDS:
        raise ValueError(f"summary: expected stat in {STATS} and band in {BANDS}, found "
                         f"stat={stat!r}, band={band!r}")
    a = np.asarray(ys, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] == 0:
        raise ValueError(f"summary: expected (runs, points) values, found shape {a.shape}")
    fn = np.mean if stat == "mean" else iqm
    centre = a.mean(0) if stat == "mean" else np.array([iqm(a[:, j]) for j in range(a.shape[1])])
    if band == "minmax":
        return centre, a.min(0), a.max(0)
    if band == "none" or a.shape[0] < 2:
        return centre, centre.copy(), centre.copy()
    if band == "ci":
        m, h = mean_ci(a, confidence, axis=0)
        return centre, m - h, m + h
    iv = [stratified_bootstrap(a[:, j], fn, confidence, reps, seed) for j in range(a.shape[1])]
    return centre, np.array([v.low for v in iv]), np.array([v.high for v in iv])


def plot_runs(ax, grid, ys, label: str, color=None, stat: str = "mean", band: str = "minmax",
              confidence: float = 0.95, xscale: float = 1.0, alpha: float = 0.2) -> None:
    """One method on ``ax``: the ``stat`` line of ``ys`` (``(runs, len(grid))``) and its band."""
    centre, low, high = summary(ys, stat, band, confidence)
    x = np.asarray(grid, dtype=np.float64) / xscale
    (line,) = ax.plot(x, centre, color=color, label=label)
    if band != "none":
        ax.fill_between(x, low, high, color=line.get_color(), alpha=alpha)


def _ref_lines(ax, refs: Mapping[str, float] | None) -> None:
    for k, (name, y) in enumerate((refs or {}).items()):
        ax.axhline(y, color="0.3", lw=1.0, ls=("--", ":", "-.")[k % 3], label=name)


def curve_figure(panels: Mapping[str, Mapping[str, Sequence]], path, grid, *,
                 stat: str = "mean", band: str = "minmax", confidence: float = 0.95,
                 refs: Mapping[str, Mapping[str, float]] | Mapping[str, float] | None = None,
                 xlabel: str = "frames", ylabel: str = "return", xscale: float = 1.0,
                 ylim=None, ncols: int = 3, colors: Mapping[str, str] | None = None,
                 step: bool = True, dpi: int = 110) -> Path:
    """A figure of learning curves, one panel per key of ``panels`` (``{title: {method:
    [run curves]}}``, each run a list of ``(x, y)``), saved to ``path``. ``refs`` draws
    horizontal lines: ``{name: y}`` in every panel, or ``{title: {name: y}}`` per panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not panels:
        raise ValueError("curve_figure: expected at least one panel, found none")
    n = len(panels)
    nc = min(ncols, n)
    nr = math.ceil(n / nc)
    fig, axes = plt.subplots(nr, nc, figsize=(4.3 * nc, 3.3 * nr), squeeze=False)
    per_panel = bool(refs) and all(isinstance(v, Mapping) for v in refs.values())
    for ax, (title, methods) in zip(axes.ravel(), panels.items(), strict=False):
        for m, runs in methods.items():
            if runs:
                plot_runs(ax, grid, on_grid(runs, grid, step), m, (colors or {}).get(m),
                          stat, band, confidence, xscale)
        _ref_lines(ax, refs.get(title) if per_panel else refs)
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if ylim is not None:
            ax.set_ylim(*ylim)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
