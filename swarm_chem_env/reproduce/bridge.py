"""The bridge experiment's report (paper Sec. IV-C, Fig. 5): connection and reconnection times.

A *bridge experiment* is a swarm with two anchors, whose runs store the per-iteration columns
``connected`` (1 while a path of mutual bonds links anchor 0 and anchor 1) and ``chain_length``
(robots on that path) of :mod:`swarm_chem_env.metrics`; its config's ``anchor_schedule`` says
when the anchors are moved (:class:`~swarm_chem_env.configs.AnchorMove`). From the stored
``connected`` column and the schedule this module derives, per run:

- **time to connect**: the first iteration i (before the first move) whose row shows the anchors
  connected, as i·dt seconds;
- for each move k, starting at iteration s_k (a position move: ``ceil(t/dt)``, the first
  iteration run with the anchor at its new place; a velocity move: ``ceil(until/dt)``, when it
  stops), until the next move or the end of the run: whether the bridge stood just before it
  (row s_k − 1), whether the move broke it (it stood, and row s_k is not connected), whether it
  was connected again, and the **time to reconnect** (i − s_k)·dt from the move to the first
  connected row i >= s_k — 0 when the move did not break the connection.

Times are iteration counts × dt: iteration i runs from simulated time i·dt. Across runs, the
report gives for each event the fraction of runs that reached it, the fraction within its goal
(:data:`GOAL_CONNECT_S`, :data:`GOAL_RECONNECT_S`), and the mean ± 99 % t-interval half-width
and the median of the times over the runs that reached it.

:func:`write_bridge_report` writes ``bridge_summary.md`` / ``bridge_summary.csv`` (one row per
experiment and event), ``bridge_runs.csv`` (one row per run and event) and, with figures,
``fig_bridge.png`` (like Fig. 5: snapshots of run 0 at the start, once connected, and after each
move once reconnected or just before the next move; bonds drawn, anchors flagged, walls drawn),
``fig_bridge_connected.png`` (the fraction of runs connected and the mean chain length over
time) and the gif of run 0 (``bridge_run0.gif``; ``bridge_<experiment>_run0.gif`` each when the
report holds several bridge experiments). Snapshots and gif come from one re-simulation of run 0
(deterministic by seed), checked against its stored ``connected`` column.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..protocol import PAPER_ITERATIONS
from .stats import mean_ci
from .store import ExperimentRuns, ReproduceError

__all__ = [
    "GOAL_CONNECT_S",
    "GOAL_RECONNECT_S",
    "GOAL_FRACTION",
    "SETTLE_S",
    "BRIDGE_FILES",
    "BRIDGE_FIGURES",
    "BridgeEvent",
    "RunEvent",
    "EventRow",
    "BridgeReport",
    "default_steps",
    "is_bridge_experiment",
    "bridge_events",
    "analyse_run",
    "analyse_experiment",
    "event_rows",
    "format_bridge_table",
    "bridge_markdown",
    "write_bridge_csv",
    "resimulate",
    "plot_bridge",
    "plot_bridge_timecourse",
    "write_bridge_gif",
    "write_bridge_report",
]

#: goals of the bridge: connected within this many simulated seconds ...
GOAL_CONNECT_S = 200.0
#: ... and, after each anchor move, reconnected within this many seconds ...
GOAL_RECONNECT_S = 60.0
#: ... in at least this fraction of the runs
GOAL_FRACTION = 0.8
#: a default bridge run lasts until this long after its last scheduled move
SETTLE_S = 100.0

BRIDGE_FILES = ("bridge_summary.csv", "bridge_summary.md", "bridge_runs.csv")
BRIDGE_FIGURES = ("fig_bridge.png", "fig_bridge_connected.png")

# the paper's colours (Fig. 5): carbon-like red, oxygen-like blue; anchors black
_SYMBOL_COLORS = {"C": (220, 40, 40), "O": (48, 96, 240), "X": (30, 30, 30)}


def _iteration(t: float, dt: float) -> int:
    return int(math.ceil(t / dt - 1e-9))


def default_steps(config) -> int:
    """Iterations of a default run: a swarm with an anchor schedule runs until :data:`SETTLE_S`
    after its last move (``bridge``: 400 + 100 s = 50000 iterations of 0.01 s); any other the
    paper's horizon (:data:`~swarm_chem_env.protocol.PAPER_ITERATIONS`)."""
    from ..configs import load_config

    cfg = load_config(config)
    sched = cfg.anchor_schedule
    if not sched:
        return PAPER_ITERATIONS
    last = max(m.until if m.until is not None else m.t for m in sched)
    return _iteration(last + SETTLE_S, cfg.world.dt)


def is_bridge_experiment(exp: ExperimentRuns) -> bool:
    """Whether stored runs are a bridge experiment's (they store ``connected``)."""
    return "connected" in exp.columns


# ---- events --------------------------------------------------------------------------------
@dataclass(frozen=True)
class BridgeEvent:
    """One window of a run: the first connection, or the reconnection after one anchor move."""

    key: str  # "connect", "move1", "move2", ...
    label: str  # "connect", "move 1: anchor 1 to (0.35, 0.25)"
    start: int  # first iteration of the window
    end: int  # one past its last iteration (the next event's start, or the run's steps)
    at_s: float  # start·dt
    goal_s: float  # within this many seconds counts as reaching the goal

    @property
    def is_move(self) -> bool:
        return self.key != "connect"


def _move_label(k: int, m) -> str:
    if m.position is not None:
        x, y = m.position
        return f"move {k}: anchor {m.anchor} to ({x:g}, {y:g})"
    vx, vy = m.velocity
    return f"move {k}: anchor {m.anchor} at ({vx:g}, {vy:g}) m/s until {m.until:g} s"


def bridge_events(config, steps: int) -> list[BridgeEvent]:
    """The connect window and one window per scheduled move that starts within ``steps``."""
    from ..configs import load_config

    cfg = load_config(config)
    dt = cfg.world.dt
    starts = []
    for m in cfg.anchor_schedule:
        s = _iteration(m.until if m.velocity is not None else m.t, dt)
        if s < steps:
            starts.append((s, m))
    starts.sort(key=lambda p: p[0])
    bounds = [s for s, _ in starts] + [int(steps)]
    ev = [BridgeEvent("connect", "connect", 0, bounds[0], 0.0, GOAL_CONNECT_S)]
    for k, (s, m) in enumerate(starts, start=1):
        ev.append(BridgeEvent(f"move{k}", _move_label(k, m), s, bounds[k], s * dt,
                              GOAL_RECONNECT_S))
    return ev


@dataclass(frozen=True)
class RunEvent:
    """What one run did in one event's window."""

    run: int
    seed: int
    event: str
    before: bool | None  # bridge standing just before a move (None for the connect event)
    broken: bool | None  # it stood before and the move broke it (None for the connect event)
    reached: bool  # connected (again) within the window
    iteration: int  # the first connected iteration of the window (-1 if none)
    time_s: float  # from the window's start (nan if not reached)
    chain_end: int  # chain length at the window's last iteration (0 if not connected)
    connected_fraction: float  # fraction of the window's iterations connected


def analyse_run(connected: np.ndarray, chain: np.ndarray, events: Sequence[BridgeEvent],
                dt: float, *, run: int = 0, seed: int = 0) -> list[RunEvent]:
    """Per-event outcomes of one run from its stored ``connected`` and ``chain_length``."""
    c = np.asarray(connected) > 0.5
    out = []
    for e in events:
        w = c[e.start:e.end]
        hit = np.flatnonzero(w)
        reached = bool(hit.size)
        i = e.start + int(hit[0]) if reached else -1
        before = broken = None
        if e.is_move:
            before = bool(c[e.start - 1]) if e.start > 0 else False
            broken = before and not (e.start < c.size and bool(c[e.start]))
        out.append(RunEvent(
            run=run, seed=seed, event=e.key, before=before, broken=broken, reached=reached,
            iteration=i, time_s=round((i - e.start) * dt, 9) if reached else math.nan,
            chain_end=int(chain[e.end - 1]) if e.end > e.start else 0,
            connected_fraction=float(w.mean()) if w.size else 0.0))
    return out


@dataclass(frozen=True)
class EventRow:
    """One experiment's statistics over its runs for one event."""

    experiment: str
    event: BridgeEvent
    n_runs: int
    n_before: int | None
    n_broken: int | None
    n_reached: int
    n_goal: int
    time: tuple[float, float] | None  # mean, 99 % half-width over the runs that reached it
    median: float | None
    chain_end: float  # mean chain length at the window's end, over all runs
    confidence: float = 0.99

    @property
    def goal_met(self) -> bool:
        return self.n_goal >= GOAL_FRACTION * self.n_runs


@dataclass
class BridgeExperiment:
    """The analysis of one bridge experiment's stored runs."""

    runs: ExperimentRuns
    config: Any  # SwarmConfig of the runs
    events: list[BridgeEvent]
    per_run: list[list[RunEvent]]  # [run][event]

    @property
    def name(self) -> str:
        return self.runs.experiment


def analyse_experiment(exp: ExperimentRuns) -> BridgeExperiment:
    """Per-run events of a stored bridge experiment (its config from the runs' ``final.json``)."""
    from ..configs import SwarmConfig

    if not is_bridge_experiment(exp):
        raise ReproduceError(f"{exp.experiment}: its runs store no 'connected' column (not a "
                             "two-anchor swarm)")
    cfg = SwarmConfig.from_dict(exp.finals[0]["config"])
    events = bridge_events(cfg, exp.steps)
    dt = cfg.world.dt
    con, chain = exp.metric("connected"), exp.metric("chain_length")
    per_run = [analyse_run(con[k], chain[k], events, dt, run=r, seed=s)
               for k, (r, s) in enumerate(zip(exp.runs, exp.seeds, strict=True))]
    return BridgeExperiment(exp, cfg, events, per_run)


def event_rows(b: BridgeExperiment, confidence: float = 0.99) -> list[EventRow]:
    rows = []
    n = b.runs.n_runs
    for j, e in enumerate(b.events):
        rs = [pr[j] for pr in b.per_run]
        times = np.array([r.time_s for r in rs if r.reached])
        rows.append(EventRow(
            experiment=b.name, event=e, n_runs=n,
            n_before=sum(bool(r.before) for r in rs) if e.is_move else None,
            n_broken=sum(bool(r.broken) for r in rs) if e.is_move else None,
            n_reached=int(times.size),
            n_goal=int(np.sum(times <= e.goal_s + 1e-9)),
            time=mean_ci(times, confidence) if times.size else None,
            median=float(np.median(times)) if times.size else None,
            chain_end=float(np.mean([r.chain_end for r in rs])), confidence=confidence))
    return rows


# ---- tables --------------------------------------------------------------------------------
def _frac(k: int | None, n: int) -> str:
    return "—" if k is None else f"{k}/{n} ({k / n:.0%})"


def _time(row: EventRow) -> str:
    if row.time is None:
        return "—"
    m, hw = row.time
    return f"{m:.1f} ± n/a" if math.isnan(hw) else f"{m:.1f} ± {hw:.1f}"


_HEADER = ["experiment", "event", "at (s)", "window (s)", "connected before", "broken",
           "(re)connected", "within goal", "time (s)", "median (s)", "chain at end"]


def _cells(rows: Sequence[EventRow], dt_of: Mapping[str, float]) -> list[list[str]]:
    body = []
    for r in rows:
        e = r.event
        dt = dt_of[r.experiment]
        body.append([
            r.experiment, e.label, f"{e.at_s:g}", f"{(e.end - e.start) * dt:g}",
            _frac(r.n_before, r.n_runs), _frac(r.n_broken, r.n_runs),
            _frac(r.n_reached, r.n_runs),
            f"≤ {e.goal_s:g} s: {_frac(r.n_goal, r.n_runs)} {'✓' if r.goal_met else '✗'}",
            _time(r), "—" if r.median is None else f"{r.median:.1f}", f"{r.chain_end:.1f}",
        ])
    return body


def _bridge_notes(rows: Sequence[EventRow]) -> list[str]:
    conf = rows[0].confidence if rows else 0.99
    return [
        "connect: the first iteration before the first move with anchor 0 and anchor 1 linked by "
        "a path of mutual bonds, as iteration·dt; move k: (re)connected = the first connected "
        "iteration from the move until the next move (or the end), time from the move (0 = the "
        "move did not break the bridge); broken = connected just before the move and not at its "
        "first iteration.",
        f"time (s): mean ± half-width of the {conf:.0%} Student-t interval over the runs that "
        "(re)connected; chain at end: mean robots on the anchor-to-anchor path at the window's "
        "last iteration, over all runs (0 if not connected).",
        f"Goals: connected within {GOAL_CONNECT_S:g} s and reconnected within "
        f"{GOAL_RECONNECT_S:g} s of each move, in >= {GOAL_FRACTION:.0%} of the runs (✓ met, "
        "✗ not).",
    ]


def format_bridge_table(rows: Sequence[EventRow], dt_of: Mapping[str, float]) -> str:
    body = _cells(rows, dt_of)
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h)
              for i, h in enumerate(_HEADER)]

    def line(cells):
        return "  ".join(c.ljust(w) if i < 2 else c.rjust(w)
                         for i, (c, w) in enumerate(zip(cells, widths, strict=True)))

    out = [line(_HEADER), line(["-" * w for w in widths]), *(line(b) for b in body), ""]
    return "\n".join(out + _bridge_notes(rows))


def bridge_markdown(rows: Sequence[EventRow], dt_of: Mapping[str, float],
                    title: str = "# Bridge experiments (paper Sec. IV-C, Fig. 5)") -> str:
    body = _cells(rows, dt_of)
    out = [title, "", "| " + " | ".join(_HEADER) + " |",
           "|" + "|".join("---" if i < 2 else "---:" for i in range(len(_HEADER))) + "|"]
    out += ["| " + " | ".join(b) + " |" for b in body]
    out += [""] + [f"- {n}" for n in _bridge_notes(rows)]
    return "\n".join(out) + "\n"


def _num(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))


def write_bridge_csv(rows: Sequence[EventRow], path: str | Path) -> Path:
    path = Path(path)
    header = ["experiment", "event", "label", "at_s", "start_iteration", "end_iteration",
              "n_runs", "n_connected_before", "n_broken", "n_reached", "goal_s", "n_within_goal",
              "goal_met", "time_mean_s", "time_ci_s", "time_median_s", "chain_end_mean",
              "confidence"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            e = r.event
            m, hw = r.time if r.time is not None else (None, None)
            w.writerow([r.experiment, e.key, e.label, repr(e.at_s), e.start, e.end, r.n_runs,
                        "" if r.n_before is None else r.n_before,
                        "" if r.n_broken is None else r.n_broken, r.n_reached, repr(e.goal_s),
                        r.n_goal, int(r.goal_met), _num(m), _num(hw), _num(r.median),
                        repr(r.chain_end), r.confidence])
    return path


def _write_runs_csv(bs: Sequence[BridgeExperiment], path: Path) -> Path:
    header = ["experiment", "run", "seed", "event", "connected_before", "broken", "reached",
              "iteration", "time_s", "chain_end", "connected_fraction"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for b in bs:
            for pr in b.per_run:
                for r in pr:
                    w.writerow([b.name, r.run, r.seed, r.event,
                                "" if r.before is None else int(r.before),
                                "" if r.broken is None else int(r.broken), int(r.reached),
                                r.iteration, _num(r.time_s), r.chain_end,
                                repr(r.connected_fraction)])
    return path


# ---- re-simulating run 0 ---------------------------------------------------------------------
@dataclass(frozen=True)
class Capture:
    """A state of the re-simulated run (after ``iteration``; −1 = the initial state)."""

    iteration: int
    caption: str
    state: Any  # SwarmState copy
    connected: int
    chain_length: int


def _captures_wanted(b: BridgeExperiment, k: int = 0) -> dict[int, str]:
    """Iterations of run ``k`` to show (Fig. 5's panels): start, connected, after each move."""
    steps = b.runs.steps
    want: dict[int, str] = {-1: "start"}
    for e, r in zip(b.events, b.per_run[k], strict=True):
        last = e.end - 2 if e.end < steps else steps - 1  # before the next move is applied
        last = max(last, e.start)
        if r.reached:
            it = r.iteration
            what = "connected" if not e.is_move else (
                "bridge held" if r.time_s == 0 else "reconnected")
        else:
            it = last
            what = "not connected" if not e.is_move else "not reconnected"
        name = "" if not e.is_move else f"{e.label.split(':')[0]} (t = {e.at_s:g} s): "
        want.setdefault(it, f"{name}{what}")
    return want


def bridge_colors(config) -> np.ndarray:
    """The paper's colours by species symbol (C red, O blue; anchors black), else the palette."""
    from ..render import species_colors

    base = species_colors(config.n_species)
    return np.array([_SYMBOL_COLORS.get(s.symbol, base[k]) for k, s in
                     enumerate(config.species)], np.uint8)


def _stepper(config, seed: int, steps: int, capture: Mapping[int, str], got: dict,
             check: np.ndarray | None):
    """Re-run (config, seed), yielding ``(sim, iteration, metrics)``: first (sim, −1, None) for
    the initial state, then after every iteration; the states after the iterations in
    ``capture`` go into ``got``. ``check`` (a stored ``connected`` column) must match."""
    from ..simulator import Simulator

    sim = Simulator(config, seed=int(seed))
    if -1 in capture:
        got[-1] = Capture(-1, capture[-1], sim.state.copy(), 0, 0)
    yield sim, -1, None
    for t in range(int(steps)):
        m = sim.step()
        c = int(m.extra.get("connected", 0))
        if check is not None and c != check[t]:
            raise ReproduceError(
                f"re-simulating seed {seed} gives another 'connected' column than the stored "
                f"run (first at iteration {t}): the runs were made by another version of the "
                "simulator; run the sweep again with --overwrite")
        if t in capture:
            got[t] = Capture(t, capture[t], sim.state.copy(), c,
                             int(m.extra.get("chain_length", 0)))
        yield sim, t, m


def resimulate(config, seed: int, steps: int, capture: Mapping[int, str], *,
               check: np.ndarray | None = None) -> dict[int, Capture]:
    """Re-run (config, seed) for ``steps`` iterations, keeping the states after the iterations
    in ``capture`` ({iteration: caption}; −1 is the initial state). ``check`` (the stored
    ``connected`` column) must match the re-simulation (:class:`ReproduceError` otherwise: the
    runs were made by other code)."""
    got: dict[int, Capture] = {}
    for _ in _stepper(config, seed, steps, capture, got, check):
        pass
    return got


def plot_bridge(panels: Sequence[tuple[BridgeExperiment, dict[int, Capture]]], path, *,
                dpi: int = 110) -> Path:
    """Fig. 5 analogue: one row of snapshots per experiment (its run 0)."""
    from matplotlib.lines import Line2D

    from ..render import Scene
    from ..render.figures import new_figure, plot_scene

    ncols = max(len(c) for _, c in panels)
    fig = new_figure((3.3 * ncols, 3.7 * len(panels) + 0.4))
    axes = fig.subplots(len(panels), ncols, squeeze=False)
    for i, (b, caps) in enumerate(panels):
        cfg = b.config
        colors = bridge_colors(cfg)
        dt = cfg.world.dt
        scene = Scene.from_config(cfg, colors=colors, legend=False)  # the legend goes below
        for j in range(ncols):
            ax = axes[i, j]
            if j >= len(caps):
                ax.set_axis_off()
                continue
            c = caps[sorted(caps)[j]]
            st = c.state
            t = (c.iteration + 1) * dt
            chain = f", chain {c.chain_length}" if c.connected else ""
            plot_scene(ax, scene, st.positions, st.species, st.bonds, st.bond_counts,
                       flags=st.anchor,
                       title=f"({chr(97 + j)}) {c.caption}\nt = {t:.1f} s{chain}")
            ax.title.set_fontsize("small")
            for sp in ax.spines.values():
                sp.set_visible(False)
        rgb = colors.astype(float) / 255.0
        handles = [Line2D([], [], marker="o", linestyle="", markerfacecolor=rgb[k],
                          markeredgecolor=rgb[k] * 0.6, label=s.name)
                   for k, s in enumerate(cfg.species) if s.count]
        axes[i, 0].set_ylabel(f"{b.name}: run {b.runs.runs[0]} (seed {b.runs.seeds[0]})")
        axes[i, 0].legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                          ncol=len(handles), frameon=False, fontsize="x-small")
    fig.suptitle("Bridge: snapshots of run 0 (red flags: the anchors; lines: bonds)")
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    return path


def plot_bridge_timecourse(bs: Sequence[BridgeExperiment], path, *, dpi: int = 110) -> Path:
    """Per experiment: the fraction of runs connected and the mean chain length over simulated
    time, the anchor moves marked."""
    from ..render.figures import new_figure

    fig = new_figure((9.0, 2.6 * len(bs) + 0.5))
    axes = fig.subplots(len(bs), 1, squeeze=False)[:, 0]
    for ax, b in zip(axes, bs, strict=True):
        dt = b.config.world.dt
        t = np.arange(b.runs.steps) * dt
        frac = b.runs.metric("connected").mean(axis=0)
        chain = b.runs.metric("chain_length").mean(axis=0)
        ax.plot(t, frac, color="C0", linewidth=1.0, label="fraction of runs connected")
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel(f"{b.name}\n(n = {b.runs.n_runs})")
        ax2 = ax.twinx()
        ax2.plot(t, chain, color="C1", linewidth=0.8, alpha=0.8, label="mean chain length")
        ax2.set_ylabel("chain length")
        for e in b.events:
            if e.is_move:
                ax.axvline(e.at_s, color="k", linestyle=":", linewidth=1.0)
                ax.text(e.at_s, 1.0, f" {e.key}", va="top", fontsize="x-small")
        ax.grid(True, alpha=0.3)
        lines = ax.get_lines()[:1] + ax2.get_lines()[:1]
        ax.legend(lines, [ln.get_label() for ln in lines], loc="lower right",
                  fontsize="x-small")
    axes[-1].set_xlabel("simulated time (s)")
    fig.suptitle("Bridge: runs connected over time (dotted: anchor moves)")
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    return path


def write_bridge_gif(b: BridgeExperiment, path, *, frames: int = 250, fps: float = 20.0,
                     size: tuple[int, int] = (480, 480),
                     capture: Mapping[int, str] | None = None) -> tuple[Path, dict[int, Capture]]:
    """Re-simulate run 0 of ``b`` (checked against its stored ``connected`` column) into a gif
    of about ``frames`` frames, walls drawn and anchors flagged; returns the path and the states
    captured on the way (``capture``, as :func:`resimulate`)."""
    from ..render import Scene, Snapshot, animate, snapshot_frames

    cfg = b.config
    steps = b.runs.steps
    seed = b.runs.seeds[0]
    dt = cfg.world.dt
    every = max(1, steps // max(1, int(frames)))
    got: dict[int, Capture] = {}

    def snapshots():
        for sim, t, m in _stepper(cfg, seed, steps, capture or {}, got,
                                  b.runs.metric("connected")[0]):
            if m is None:
                yield Snapshot.from_state(sim.state, text=f"{b.name} seed {seed}",
                                          flag_anchors=True)
            elif (t + 1) % every == 0 or t == steps - 1:
                con = m.extra.get("connected", 0)
                txt = f"t {(t + 1) * dt:.1f} s  " + (
                    f"connected, chain {m.extra['chain_length']}" if con else "not connected")
                yield Snapshot.from_state(sim.state, text=txt, flag_anchors=True)

    vf = snapshot_frames(snapshots(), scene=Scene.from_config(cfg, colors=bridge_colors(cfg)),
                         size=size)
    return animate(vf, path, fps=fps), got


# ---- the report -------------------------------------------------------------------------------
@dataclass
class BridgeReport:
    """What :func:`write_bridge_report` produced."""

    experiments: list[BridgeExperiment]
    rows: list[EventRow]
    table: str
    paths: dict[str, Path] = field(default_factory=dict)


def gif_name(name: str, several: bool) -> str:
    return f"bridge_{name}_run0.gif" if several else "bridge_run0.gif"


def write_bridge_report(out: str | Path, exps: Sequence[ExperimentRuns], *, figures: bool = True,
                        gif: bool = True, confidence: float = 0.99,
                        log: Callable[[str], None] | None = None) -> BridgeReport:
    """The bridge table (printed text, ``bridge_summary.md``/``.csv``, ``bridge_runs.csv``) and,
    with ``figures``, ``fig_bridge.png`` and the gif(s) of run 0 (``gif``; needs imageio)."""
    import importlib.util

    log = log or (lambda msg: None)
    out = Path(out)
    bs = [analyse_experiment(e) for e in exps]
    rows = [r for b in bs for r in event_rows(b, confidence)]
    dt_of = {b.name: b.config.world.dt for b in bs}
    rep = BridgeReport(bs, rows, format_bridge_table(rows, dt_of))
    rep.paths["bridge_summary.csv"] = write_bridge_csv(rows, out / "bridge_summary.csv")
    md = out / "bridge_summary.md"
    md.write_text(bridge_markdown(rows, dt_of), encoding="utf-8")
    rep.paths["bridge_summary.md"] = md
    rep.paths["bridge_runs.csv"] = _write_runs_csv(bs, out / "bridge_runs.csv")
    if not figures:
        return rep
    make_gif = gif and importlib.util.find_spec("imageio") is not None
    if gif and not make_gif:
        log("[summarize] skipped the bridge gif: it needs imageio "
            "(pip install 'swarm_chem_env[media]')")
    panels = []
    for b in bs:
        want = _captures_wanted(b)
        if make_gif:
            name = gif_name(b.name, len(bs) > 1)
            p, caps = write_bridge_gif(b, out / name, capture=want)
            rep.paths[name] = p
        else:
            caps = resimulate(b.config, b.runs.seeds[0], b.runs.steps, want,
                              check=b.runs.metric("connected")[0])
        panels.append((b, caps))
    try:
        rep.paths["fig_bridge.png"] = plot_bridge(panels, out / "fig_bridge.png")
        rep.paths["fig_bridge_connected.png"] = plot_bridge_timecourse(
            bs, out / "fig_bridge_connected.png")
    except ImportError as exc:
        log(f"[summarize] skipped the bridge figures: {exc}")
    return rep
