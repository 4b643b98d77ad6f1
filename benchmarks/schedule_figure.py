"""The schedule figure: the target's exact score over time under a learned schedule next to the
static optimum, the moments the constraints change marked, and snapshots of both swarms there.

    python benchmarks/schedule_figure.py --results docs/results/design_schedules/ring6 \\
        --out docs/results/design_schedules/ring6/schedule.png

Reads the schedules benchmark's ``results.json`` (``benchmarks/design_schedules.py``): the
static optimum (its best static class) and the learned schedule with the best fresh-seed exact
score. Both run from the same fresh swarms (``--seeds``, from 10 000: the evaluation's), through
the public API only (``Simulator.set_constraints`` at each decision); the curve is the mean exact
score over those swarms, scored every ``--every`` iterations; the snapshots are of the first
swarm, at each change and at the end.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env.experiments.seeds import DESIGN_EVAL  # noqa: E402


def trace(target: str, species: str, schedule: list[dict], seed: int, per: int, every: int):
    """``(iterations, exact scores, snapshots)`` of one swarm under a schedule: the exact score
    every ``every`` iterations, and the state at each change of constraints and at the end."""
    from swarm_chem_env import Simulator
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.design.targets import score

    cfg = design_swarm(target, species)
    sim = Simulator(cfg, seed=seed)
    ts, xs, snaps = [0], [0.0], []
    for d, step in enumerate(schedule):
        sim.set_constraints(bound=np.array(step["bound"]), orbitals=np.array(step["orbitals"]))
        for j in range(per // every):
            sim.advance(every)
            st = sim.state
            ts.append(d * per + (j + 1) * every)
            xs.append(score(target, st.species, st.bonds, st.bond_counts, st.bounded,
                            cfg.symbols).exact)
        st = sim.state
        snaps.append(((d + 1) * per, st.positions.copy(), st.species.copy(), st.bonds.copy(),
                      st.bond_counts.copy(), st.bounded.copy()))
    return np.array(ts), np.array(xs), snaps, cfg


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, required=True,
                    help="a design_schedules.py output directory")
    ap.add_argument("--out", type=Path, required=True, help="the figure (.png)")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--every", type=int, default=20)
    args = ap.parse_args(argv)
    res = json.loads((args.results / "results.json").read_text())
    s = res["settings"]
    per = s["total"] // s["decisions"]
    rows = res["rows"]
    learned = max((r for r in rows if r["method"] != "static"
                   and r["method"] != "closed-loop (greedy policy)"), key=lambda r: r["exact"])
    static = max((r for r in rows if r["method"] == "static"), key=lambda r: r["exact"])
    runs = {}
    for name, row in (("static optimum", static), (learned["method"], learned)):
        sched = _schedule_of(args.results, row, s["decisions"])
        curves, first = [], None
        for k in range(args.seeds):
            t, x, snaps, cfg = trace(s["target"], s["species"], sched, DESIGN_EVAL.start + k, per,
                                     args.every)
            curves.append(x)
            first = first or snaps
        runs[name] = (t, np.array(curves), first, row["setting"])
    _plot(args.out, runs, cfg, per, s)
    out = {"figure": str(args.out), **{k: float(v[1][:, -1].mean()) for k, v in runs.items()}}
    print(json.dumps(out))
    return out


def _schedule_of(results: Path, row: dict, decisions: int) -> list[dict]:
    """A row's schedule (one setting per decision) from the learner's or the static job's
    files."""
    if row["method"] == "static":
        top = json.loads((results / "static.json").read_text())["top"][int(row["run"])]
        return [{"bound": top["bound"], "orbitals": top["orbitals"]}] * decisions
    inputs = "open" if row["method"].startswith("open") else "closed"
    run = json.loads((results / f"{inputs}_{row['run']}.json").read_text())
    return run["proposal"]["schedule"]


def _plot(path: Path, runs: dict, cfg, per: int, s: dict) -> None:
    from swarm_chem_env.render import Scene
    from swarm_chem_env.render.figures import new_figure, plot_scene

    n_snap = max(len(v[2]) for v in runs.values())
    fig = new_figure((3.2 * max(n_snap, 2), 3.0 + 3.0 * len(runs)))
    grid = fig.add_gridspec(1 + len(runs), n_snap)
    ax = fig.add_subplot(grid[0, :])
    for (name, (t, xs, _, setting)), color in zip(runs.items(), ("C0", "C3"), strict=False):
        m = xs.mean(0)
        ax.plot(t, m, color=color, label=f"{name}: {setting}")
        ax.fill_between(t, xs.min(0), xs.max(0), color=color, alpha=0.15)
    for d in range(1, s["decisions"]):
        ax.axvline(d * per, color="k", ls="--", lw=0.8)
    ax.set_xlabel("iteration")
    ax.set_ylabel(f"exact score ({s['target']})")
    ax.set_title(f"{s['target']} on {s['species']}: mean over {len(next(iter(runs.values()))[1])}"
                 " fresh swarms, band = min–max;\ndashed: the constraints change", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    scenes = Scene.from_config(cfg), Scene.from_config(cfg, legend=False)  # legend: first only
    for row, (name, (_, _, snaps, _)) in enumerate(runs.items(), start=1):
        short = "static" if name.startswith("static") else "learned"
        for j, (it, pos, spc, bnd, cnt, sat) in enumerate(snaps):
            a = fig.add_subplot(grid[row, j])
            plot_scene(a, scenes[j > 0], pos, spc, bnd, cnt, bounded=sat,
                       title=f"{short}, iteration {it}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
