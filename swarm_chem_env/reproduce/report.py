"""Tables and figures of a reproduction sweep, side by side with the paper's numbers.

The paper (Sec. IV-A, "Diversity of patterns", and its analysis figure, Fig. 4) reports, for each
experiment, the mean over 100 runs with a 99 % confidence band per iteration, plotted from
iteration 5, and quotes the last-iteration mean ± the half-width of that interval in the text.
:func:`summarize` rebuilds exactly those quantities from the stored runs:

- ``summary.csv`` / ``summary.md`` and a printed table: per experiment and metric, the
  last-iteration mean ± 99 % t half-width (:func:`~swarm_chem_env.reproduce.stats.mean_ci`)
  next to :data:`PAPER_VALUES`;
- ``fig_metrics.png`` (like Fig. 4): experiments × metrics, mean line and shaded 99 % band;

The metrics are the paper's three (``METRICS.paper`` of :mod:`swarm_chem_env.metrics`), then any
other column the runs stored (one added with ``register_metric``), each with the label and
format of its declaration; the paper reports values for its three only.
- ``fig_snapshots.png`` (like Fig. 3): the final state of the lowest-numbered run of each
  experiment, bonds drawn, via :func:`swarm_chem_env.render.figures.plot_scene`.

Bridge experiments (two-anchor swarms, whose runs store ``connected``) are left out of that table
and those figures: they get the bridge report of :mod:`.bridge` instead (connection and
reconnection times, ``bridge_summary.md``/``.csv``, ``fig_bridge.png``, the gif of run 0).

matplotlib is imported lazily and only through its object API (``Figure`` + Agg canvas), so
nothing here touches pyplot's global state or the user's backend.
"""

from __future__ import annotations

import csv
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import check_writable_dir, check_writable_file
from ..metrics import METRICS, MetricColumn
from ..protocol import PAPER_ITERATIONS, PAPER_RUNS
from ..render.figures import new_figure
from . import store
from .stats import mean_ci
from .store import ExperimentRuns, ReproduceError

__all__ = [
    "PAPER_VALUES",
    "PAPER_RUNS",
    "PAPER_ITERATIONS",
    "PLOT_START",
    "SUMMARY_FILES",
    "FIGURE_FILES",
    "check_outputs",
    "SummaryRow",
    "Report",
    "report_columns",
    "summary_rows",
    "format_table",
    "to_markdown",
    "write_summary_csv",
    "plot_metrics",
    "plot_snapshots",
    "write_run_video",
    "discover_experiments",
    "summarize",
]

# The paper's reported values: Rezeck & Chaimowicz, Sec. IV ("Experiments and Results"),
# subsection "Diversity of patterns", text accompanying the analysis figure (Fig. 4 a-d).
# Each is the last-iteration mean over PAPER_RUNS runs of PAPER_ITERATIONS iterations (100 x 20000,
# :mod:`swarm_chem_env.protocol`) ± the half-width of the 99 %
# confidence interval (spec reference-model.md §4, "Paper reporting"): (mean, half_width).
PAPER_VALUES: dict[str, dict[str, tuple[float, float]]] = {
    "water": {
        "velocity_error": (0.18, 0.02),
        "remaining_bonds": (0.07, 0.05),
        "molecules": (59.96, 0.09),
    },
    "methane": {
        "velocity_error": (0.21, 0.01),
        "remaining_bonds": (0.27, 0.36),
        "molecules": (35.86, 0.18),
    },
    "polyamines": {
        "velocity_error": (0.19, 0.01),
        "remaining_bonds": (2.20, 0.80),
        "molecules": (13.96, 0.38),
    },
    "oxocarbon": {
        "velocity_error": (0.33, 0.01),
        "remaining_bonds": (1.37, 0.74),
        "molecules": (16.75, 1.15),
    },
}
PLOT_START = 5  # the paper's plots start at iteration 5 (iteration 0 over-counts molecules)
SUMMARY_FILES = ("summary.csv", "summary.md")  # what summarize writes into DIR
FIGURE_FILES = ("fig_metrics.png", "fig_snapshots.png")  # ... and with figures=True


def check_outputs(out: str | Path, *, figures: bool = True, what: str = "--out") -> Path:
    """Fail at once (:class:`~swarm_chem_env._io.OutputPathError`) unless ``out`` is, or can be
    created as, a writable directory where :func:`summarize` can write all its files."""
    from .bridge import BRIDGE_FIGURES, BRIDGE_FILES

    out = check_writable_dir(out, what)
    for name in SUMMARY_FILES + (FIGURE_FILES if figures else ()) + BRIDGE_FILES + (
            BRIDGE_FIGURES if figures else ()):
        check_writable_file(out / name, what)
    return out


# ---- which columns -----------------------------------------------------------------------
def _declared(name: str) -> MetricColumn:
    """The declaration of a stored column; one stored by a process that had registered it, and
    not registered here, gets a plain float description."""
    if name in METRICS:
        return METRICS[name]
    return MetricColumn(name, "float", ".3f", name.replace("_", " "),
                        "stored by the sweep; not registered in this process")


def report_columns(exps: Sequence[ExperimentRuns]) -> tuple[MetricColumn, ...]:
    """The metrics a report shows: the paper's three (which every experiment must have stored),
    then every other stored column, in the order the runs stored them."""
    paper = METRICS.paper
    for e in exps:
        missing = [c.name for c in paper if c.name not in e.columns]
        if missing:
            raise ReproduceError(
                f"{e.experiment}: its runs store the columns {', '.join(e.columns)}, without the "
                f"paper's {', '.join(missing)}; run the sweep again with --overwrite"
            )
    names = {c.name for c in paper} | {"iteration"}
    extra: list[str] = []
    for e in exps:
        extra += [n for n in e.columns if n not in names and n not in extra]
    return paper + tuple(_declared(n) for n in extra)


def _mean_fmt(col: MetricColumn) -> str:
    """The format of a mean ± half-width of ``col``: its own, unless it only formats ints."""
    try:
        format(1.5, col.fmt)
    except ValueError:
        return ".2f"
    return col.fmt


# ---- table -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SummaryRow:
    """Last-iteration statistics of one experiment."""

    experiment: str
    n_runs: int
    steps: int
    seeds: tuple[int, ...]
    confidence: float
    values: dict[str, tuple[float, float]]  # metric -> (mean, half_width), the stored ones
    paper: dict[str, tuple[float, float]] | None  # PAPER_VALUES entry, if any
    # the report's metrics (:func:`report_columns` over every experiment of the report)
    columns: tuple[MetricColumn, ...] = field(default_factory=lambda: METRICS.paper)


def summary_rows(exps: Sequence[ExperimentRuns], confidence: float = 0.99) -> list[SummaryRow]:
    cols = report_columns(exps)
    rows = []
    for e in exps:
        values = {c.name: mean_ci(e.metric(c.name)[:, -1], confidence) for c in cols
                  if c.name in e.columns}
        rows.append(SummaryRow(
            experiment=e.experiment, n_runs=e.n_runs, steps=e.steps, seeds=e.seeds,
            confidence=confidence, values=values, paper=PAPER_VALUES.get(e.experiment),
            columns=cols,
        ))
    return rows


def _pm(v: tuple[float, float] | None, fmt: str = ".2f") -> str:
    if v is None:
        return "—"
    mean, hw = v
    if math.isnan(hw):
        return f"{mean:{fmt}} ± n/a"
    return f"{mean:{fmt}} ± {hw:{fmt}}"


def _columns(rows: Sequence[SummaryRow]) -> tuple[MetricColumn, ...]:
    return rows[0].columns if rows else METRICS.paper


def _seed_range(seeds: Sequence[int]) -> str:
    s = sorted(seeds)
    if not s:
        return ""
    if s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}–{s[-1]}" if len(s) > 1 else str(s[0])
    return ",".join(map(str, s))


def _table_cells(rows: Sequence[SummaryRow]) -> tuple[list[str], list[list[str]]]:
    """The paper's metrics each with a "paper" column beside; the others without one."""
    cols = _columns(rows)
    header = ["experiment", "runs", "steps", "seeds"]
    for c in cols:
        header += [c.label.split(" (")[0]] + (["paper"] if c.paper else [])
    body = []
    for r in rows:
        cells = [r.experiment, str(r.n_runs), str(r.steps), _seed_range(r.seeds)]
        for c in cols:
            cells.append(_pm(r.values.get(c.name), _mean_fmt(c)))
            if c.paper:
                cells.append(_pm(r.paper.get(c.name) if r.paper else None))
        body.append(cells)
    return header, body


def _notes(rows: Sequence[SummaryRow]) -> list[str]:
    conf = rows[0].confidence if rows else 0.99
    notes = [
        f"Values: mean over runs at the last iteration ± half-width of the {conf:.0%} "
        "Student-t interval, t.ppf((1+c)/2, n-1)·s/√n.",
        f"Paper: Rezeck & Chaimowicz, Sec. IV-A, {PAPER_RUNS} runs at iteration "
        f"{PAPER_ITERATIONS - 1}.",
    ]
    short = sorted({r.steps for r in rows if r.paper and r.steps != PAPER_ITERATIONS})
    if short:
        notes.append(
            f"This sweep ran {', '.join(map(str, short))} steps, not the paper's "
            f"{PAPER_ITERATIONS}: its values are not comparable with the paper's."
        )
    extra = [c for c in _columns(rows) if not c.paper]
    if extra:
        notes.append(
            f"Added metrics (register_metric; not in the paper): "
            f"{'; '.join(f'{c.label}: {c.doc}' if c.doc else c.label for c in extra)}."
        )
    return notes


def format_table(rows: Sequence[SummaryRow]) -> str:
    """Plain-text table for the terminal."""
    header, body = _table_cells(rows)
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h)
              for i, h in enumerate(header)]
    def line(cells):
        return "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in
                         enumerate(zip(cells, widths, strict=True)))
    out = [line(header), line(["-" * w for w in widths])]
    out += [line(b) for b in body]
    out += [""] + _notes(rows)
    return "\n".join(out)


def to_markdown(rows: Sequence[SummaryRow]) -> str:
    header, body = _table_cells(rows)
    out = ["# Reproduction of the paper's Sec. IV-A results", ""]
    out.append("| " + " | ".join(header) + " |")
    out.append("|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|")
    out += ["| " + " | ".join(b) + " |" for b in body]
    out += [""] + [f"- {n}" for n in _notes(rows)]
    return "\n".join(out) + "\n"


def write_summary_csv(rows: Sequence[SummaryRow], path: str | Path) -> Path:
    path = Path(path)
    cols = _columns(rows)
    header = ["experiment", "n_runs", "steps", "seed_first", "seed_last", "confidence"]
    for c in cols:
        m = c.name
        header += [f"{m}_mean", f"{m}_ci"] + ([f"paper_{m}_mean", f"paper_{m}_ci"] if c.paper
                                              else [])
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            cells: list[Any] = [r.experiment, r.n_runs, r.steps, min(r.seeds), max(r.seeds),
                                r.confidence]
            for c in cols:
                v = r.values.get(c.name)
                cells += ["", ""] if v is None else [repr(float(v[0])), repr(float(v[1]))]
                if c.paper:
                    cells += r.paper[c.name] if r.paper else ("", "")
            w.writerow(cells)
    return path


# ---- figures -------------------------------------------------------------------------------
def plot_metrics(
    exps: Sequence[ExperimentRuns],
    path: str | Path,
    *,
    start: int = PLOT_START,
    confidence: float = 0.99,
    dpi: int = 110,
) -> Path:
    """Fig. 4 analogue: one row per experiment, one column per metric (:func:`report_columns`),
    mean ± CI band."""
    if not exps:
        raise ReproduceError("plot_metrics: no experiments to plot")
    cols = report_columns(exps)
    fig = new_figure((4.0 * len(cols), 2.5 * len(exps) + 0.6))
    axes = fig.subplots(len(exps), len(cols), squeeze=False)
    for i, e in enumerate(exps):
        s0 = start if e.steps > start else 0
        it = e.metric("iteration")[0, s0:]
        for j, col in enumerate(cols):
            m = col.name
            ax = axes[i, j]
            if i == 0:
                ax.set_title(col.label)
            if m not in e.columns:  # an added metric that this experiment's runs lack
                ax.text(0.5, 0.5, "not stored", ha="center", va="center",
                        transform=ax.transAxes, color="0.5")
                ax.set_xticks([])
                ax.set_yticks([])
                continue
            mean, hw = mean_ci(e.metric(m)[:, s0:], confidence, axis=0)
            color = f"C{j}"
            ax.plot(it, mean, color=color, linewidth=0.9, label=f"mean of {e.n_runs} runs")
            if e.n_runs > 1:
                ax.fill_between(it, mean - hw, mean + hw, color=color, alpha=0.3, linewidth=0,
                                label=f"{confidence:.0%} CI")
            paper = PAPER_VALUES.get(e.experiment, {}).get(m)
            if paper is not None:
                ax.axhline(paper[0], color="k", linestyle=":", linewidth=1.0,
                           label=f"paper, iteration {PAPER_ITERATIONS - 1}")
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel(f"{e.experiment}\n(n = {e.n_runs})")
            if i == len(exps) - 1:
                ax.set_xlabel("iteration")
            if i == 0 and j == len(METRICS.paper) - 1:  # the last panel with a paper line
                ax.legend(fontsize="x-small", loc="best")
    fig.suptitle(f"Swarm metrics: mean and {confidence:.0%} confidence band "
                 f"(from iteration {start})")
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    return path


def _present_types(state: Mapping[str, np.ndarray]):
    """Restrict the drawing to the species types present (presets keep absent types)."""
    from ..render import species_colors

    species = state["species"].astype(np.int64)
    n_types = state["radii"].shape[0]
    present = np.unique(species)
    remap = np.full(n_types, -1, dtype=np.int64)
    remap[present] = np.arange(present.size)
    colors = np.array(species_colors(n_types), dtype=np.uint8)[present]
    names = [str(n) for n in state["species_names"][present]]
    return dict(
        species=remap[species],
        bonds=state["bonds"][:, present, :],
        bond_counts=state["bond_counts"][:, present],
        radii=state["radii"][present],
        colors=colors,
        species_names=names,
    )


def plot_snapshots(exps: Sequence[ExperimentRuns], path: str | Path, *, dpi: int = 110) -> Path:
    """Fig. 3 analogue: final state of the lowest-numbered stored run of each experiment."""
    from matplotlib.lines import Line2D

    from ..render import Scene
    from ..render.figures import plot_scene

    if not exps:
        raise ReproduceError("plot_snapshots: no experiments to plot")
    k = len(exps)
    ncols = math.ceil(math.sqrt(k))
    nrows = math.ceil(k / ncols)
    fig = new_figure((4.6 * ncols, 4.9 * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[k:]:
        ax.set_axis_off()
    for i, (ax, e) in enumerate(zip(axes.flat, exps, strict=False)):
        st = store.read_state(e.paths[0])
        f = e.finals[0]["final"]
        view = _present_types(st)
        dim = int(np.shape(st["positions"])[1])
        if dim == 3:  # a 3-D swarm: a 3-D Axes in this panel's place
            ax.remove()
            ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        # no names: the legend goes under the arena, below
        scene = Scene.from_arrays(float(st["half_width"]), view["radii"], colors=view["colors"],
                                  dim=dim)
        plot_scene(
            ax, scene, st["positions"], view["species"], view["bonds"], view["bond_counts"],
            bounded=st["bounded"],
            title=f"{e.experiment}: run {e.runs[0]} (seed {e.seeds[0]}), iteration "
                  f"{f['iteration']}\n{f['molecules']} molecules, {f['remaining_bonds']} "
                  f"remaining bonds, velocity error {f['velocity_error']:.3f}",
        )
        ax.title.set_fontsize("medium")
        # the legend goes under the arena, where it hides no robot
        rgb = view["colors"].astype(float) / 255.0
        handles = [Line2D([], [], marker="o", linestyle="", markerfacecolor=rgb[k],
                          markeredgecolor=rgb[k] * 0.6, label=name)
                   for k, name in enumerate(view["species_names"])]
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                  ncol=len(handles), frameon=False, fontsize="small")
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    return path


def write_run_video(
    config: Any,
    seed: int,
    steps: int,
    path: str | Path,
    *,
    frames: int = 200,
    fps: float = 20.0,
    size: tuple[int, int] = (480, 480),
) -> Path:
    """Re-simulate one run (config, seed, steps) and write ~``frames`` frames as a video.

    Uses :class:`swarm_chem_env.simulator.Simulator` step by step and
    :func:`swarm_chem_env.render.animate` (frames drawn by ``render_frame``, streamed; the legend
    lists the species present); ``.gif`` needs imageio, ``.mp4`` also imageio-ffmpeg
    (``pip install 'swarm_chem_env[media]'``).
    """
    from ..configs import load_config
    from ..render import Scene, Snapshot, animate, snapshot_frames
    from ..simulator import Simulator

    cfg = load_config(config)
    sim = Simulator(cfg, seed=int(seed))
    every = max(1, int(steps) // max(1, int(frames)))

    def snapshots():
        yield Snapshot.from_state(sim.state, text=f"{cfg.name} seed {seed}")
        for t in range(int(steps)):
            m = sim.step()
            if (t + 1) % every == 0 or t == int(steps) - 1:
                yield Snapshot.from_state(
                    sim.state,
                    text=f"molecules {int(m.molecules)}  remaining {int(m.remaining_bonds)}")

    video_frames = snapshot_frames(snapshots(), scene=Scene.from_config(cfg), size=size)
    return animate(video_frames, path, fps=fps)


# ---- summarize -------------------------------------------------------------------------------
@dataclass
class Report:
    """What :func:`summarize` produced."""

    rows: list[SummaryRow]
    table: str
    paths: dict[str, Path] = field(default_factory=dict)
    bridge: Any = None  # the bridge experiments' BridgeReport (.bridge), if any


def discover_experiments(out: str | Path) -> list[str]:
    """Experiments stored in ``out``: the manifest's order first, then any other with runs."""
    out = Path(out)
    manifest = store.read_manifest(out) or {}
    order = manifest.get("experiment_order") or list(manifest.get("experiments", {}))
    names = [n for n in order if store.list_runs(out, n)]
    if out.is_dir():
        others = sorted(p.name for p in out.iterdir()
                        if p.is_dir() and p.name not in names and store.list_runs(out, p.name))
        names += others
    return names


def summarize(
    out: str | Path,
    experiments: Sequence[str] | None = None,
    runs: Sequence[int] | None = None,
    *,
    figures: bool = True,
    confidence: float = 0.99,
    log: Callable[[str], None] | None = None,
) -> Report:
    """Rebuild the table, ``summary.csv``, ``summary.md`` and the figures from stored runs.

    ``experiments`` defaults to every experiment stored in ``out``; ``runs`` (run indices)
    defaults to every complete run of each.
    """
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    out = Path(out)
    if not out.is_dir():
        found = "a file" if out.exists() else "nothing there"
        raise ReproduceError(f"{out}: expected a sweep directory, found {found}")
    check_outputs(out, figures=figures, what="")  # before loading anything
    names = list(experiments) if experiments is not None else discover_experiments(out)
    if not names:
        raise ReproduceError(
            f"{out}: expected stored runs (<experiment>/run_000/ ...), found none; run "
            "`swarm-chem reproduce --out DIR` first"
        )
    from .bridge import is_bridge_experiment, write_bridge_report

    loaded = [store.load_experiment(out, n, runs) for n in names]
    exps = [e for e in loaded if not is_bridge_experiment(e)]
    bridges = [e for e in loaded if is_bridge_experiment(e)]
    report = Report(rows=[], table="")
    if exps:
        rows = summary_rows(exps, confidence)
        report = Report(rows=rows, table=format_table(rows))
        report.paths["summary.csv"] = write_summary_csv(rows, out / "summary.csv")
        md = out / "summary.md"
        md.write_text(to_markdown(rows), encoding="utf-8")
        report.paths["summary.md"] = md
        if figures:
            report.paths["fig_metrics.png"] = plot_metrics(exps, out / "fig_metrics.png",
                                                           confidence=confidence)
            try:
                report.paths["fig_snapshots.png"] = plot_snapshots(exps,
                                                                   out / "fig_snapshots.png")
            except ImportError as exc:
                log(f"[summarize] skipped fig_snapshots.png: {exc}")
    if bridges:
        br = write_bridge_report(out, bridges, figures=figures, confidence=confidence, log=log)
        report.bridge = br
        report.table = f"{report.table}\n\n{br.table}" if report.table else br.table
        report.paths.update(br.paths)
    return report
