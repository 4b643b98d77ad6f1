"""Reconnection against the distance an anchor is moved to: where "≥ 80 % within 60 s" holds.

The moves of ``BRIDGE_MOVES`` put the anchors 1.15–2.38 m apart, where the bridge-design results
(``benchmarks/bridge_design.py``) reconnect in at most 16 of 20 runs. This script measures the
limit directly: the preset's launch places, its connect window (the first move's time) under the
rules designed for the launch distance, then anchor 1 moved along the direction of the preset's
first move to a distance D from anchor 0, and the next 60 s under the rules designed for the
designed distance nearest D (``switch``, as in ``bridge_design.py``) or the paper's. Reconnected
within 60 s of the move, as the bridge report counts it, over ``--fresh`` fresh seeds (4·10⁶ + k),
with Clopper–Pearson 95 % intervals. The physics is the preset's throughout.

    python benchmarks/bridge_reconnect.py --out docs/results/bridge_design        # full
    python benchmarks/bridge_reconnect.py --tiny --out runs/bridge_reconnect_tiny  # CI

Needs ``bridge_design.py``'s learned rules in ``--out`` (``jobs/rspg_<preset>.json``). Writes
``reconnect.md``/``.csv`` into ``--out``; the last stdout line is one JSON object.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env.experiments import map_jobs, write_csv  # noqa: E402
from swarm_chem_env.experiments.bridge import (  # noqa: E402
    DISTANCES,
    PAPER,
    moves_sim,
    nearest,
    rate_interval,
)
from swarm_chem_env.experiments.seeds import BRIDGE_RECONNECT  # noqa: E402

SEED0 = BRIDGE_RECONNECT.start  # 4·10⁶
REACT_S = 60.0


def moved_config(preset: str, distance: float, settle_s: float, move_s: float | None = None):
    """The ``<preset>:moves`` swarm with one move: anchor 1 at the first move's time (or at
    ``move_s``), to ``distance`` from anchor 0 along the direction of the preset's first move;
    the run ends ``settle_s`` after it."""
    from swarm_chem_env.configs.schema import AnchorMove
    from swarm_chem_env.design.swarm import design_swarm

    cfg = design_swarm(f"{preset}:moves")
    first = cfg.anchor_schedule[0]
    a0 = np.array(cfg.anchor_positions[0], float)
    u = np.array(first.position, float) - a0
    p = a0 + distance * u / np.linalg.norm(u)
    t = first.t if move_s is None else move_s
    move = AnchorMove(t=t, anchor=1, position=(float(p[0]), float(p[1])))
    return dataclasses.replace(cfg, anchor_schedule=(move,)), t + settle_s


def _run(job: dict) -> dict:
    """One (distance, rules) cell: every seed's connect and reconnection outcome."""
    from swarm_chem_env.design.bridge import CHECK
    from swarm_chem_env.reproduce.bridge import analyse_run, bridge_events

    cfg, end_s = moved_config(job["preset"], job["distance"], job["react_s"], job.get("move_s"))
    dt = cfg.world.dt
    steps = round(end_s / dt)
    events = bridge_events(cfg, steps)
    out = []
    for seed in job["seeds"]:
        probe, _ = moves_sim(cfg, seed, events, job["phases"], 0.0)
        c = np.repeat(probe.connected, CHECK)[:steps]
        chain = np.zeros(steps, np.int64)
        evs = analyse_run(c, chain, events, dt, seed=seed)
        out.append({"seed": seed, "connected_before": bool(evs[1].before),
                    "reconnected_s": evs[1].time_s if evs[1].reached else None})
    return {**job, "runs": out}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/results/bridge_design")
    ap.add_argument("--preset", default="bridge-real", choices=tuple(DISTANCES))
    ap.add_argument("--distances", default=None,
                    help="comma-separated metres (default: 0.8 up to the preset's first move)")
    ap.add_argument("--fresh", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tiny", action="store_true",
                    help="CI size: 2 distances, 2 seeds, the move at 2 s, 1 s after it")
    args = ap.parse_args(argv)
    out = Path(args.out)
    rspg = out / "jobs" / f"rspg_{args.preset}.json"
    if not rspg.is_file():
        ap.error(f"--out: expected bridge_design.py's learned rules in {rspg}; run "
                 f"benchmarks/bridge_design.py --out {out} first")
    learned = json.loads(rspg.read_text())["per_target"]
    from swarm_chem_env.design.swarm import design_swarm

    cfg = design_swarm(f"{args.preset}:moves")
    launch = float(np.linalg.norm(np.subtract(*cfg.anchor_positions)))
    first = float(np.linalg.norm(np.subtract(cfg.anchor_schedule[0].position,
                                             cfg.anchor_positions[0])))
    try:
        ds = ([float(x) for x in args.distances.split(",")] if args.distances else
              [d for d in (0.8, 0.9, 1.0, 1.1) if d < first] + [round(first, 2)])
    except ValueError:
        ap.error(f"--distances: expected comma-separated metres, found {args.distances!r}")
    fresh, react = (2, 1.0) if args.tiny else (args.fresh, REACT_S)
    ds = ds[:2] if args.tiny else ds
    designed = sorted(float(t.split(":")[1]) for t in learned)  # the distances designed for

    def rules(d):
        return learned[f"{args.preset}:{nearest(designed, d):g}"]

    jobs = [{"preset": args.preset, "distance": d, "rules": name, "react_s": react,
             "phases": [{"bound": r["bound"], "orbitals": r["orbitals"]} for r in phases],
             "seeds": [SEED0 + k for k in range(fresh)],
             # tiny: the move at 2 s, not after the preset's whole connect window (120 s)
             **({"move_s": 2.0} if args.tiny else {})}
            for d in ds for name, phases in (("switch", (rules(launch), rules(d))),
                                             ("paper", (PAPER, PAPER)))]
    t0 = time.perf_counter()
    res = map_jobs(_run, jobs, 1 if args.tiny else args.workers)
    rows = []
    for r in res:
        n = len(r["runs"])
        k = sum(x["reconnected_s"] is not None for x in r["runs"])
        lo, hi = rate_interval(k, n)
        t = [x["reconnected_s"] for x in r["runs"] if x["reconnected_s"] is not None]
        rows.append({"preset": r["preset"], "distance_m": r["distance"], "rules": r["rules"],
                     "reconnected": k, "runs": n, "rate": k / n, "rate_lo95": lo,
                     "rate_hi95": hi, "window_s": r["react_s"],
                     "connected_before": sum(x["connected_before"] for x in r["runs"]),
                     "median_s": float(np.median(t)) if t else None})
    _write(out, rows, launch)
    last = {"rows": len(rows), "wall_time_s": round(time.perf_counter() - t0, 1),
            "holds_80": {name: _holds(rows, name) for name in ("switch", "paper")}}
    print(json.dumps(last))
    return {"rows": rows, **last}


def _holds(rows: list[dict], rules: str) -> float | None:
    """The largest distance up to which every measured distance reconnected in >= 80 % of
    the runs under ``rules`` (None: not even the nearest)."""
    best = None
    for r in sorted((r for r in rows if r["rules"] == rules), key=lambda r: r["distance_m"]):
        if r["rate"] < 0.8:
            break
        best = r["distance_m"]
    return best


def _write(out: Path, rows: list[dict], launch: float) -> None:
    write_csv(out / "reconnect.csv", rows)
    lines = [f"Anchor 1 moved from {launch:.2f} m to D m from anchor 0 after the connect "
             f"window; reconnected within {rows[0]['window_s']:g} s:", "",
             "| swarm | moved to | rules | reconnected [95 % CI] | bridged at the move | "
             "median time |", "|---|---:|---|---|---:|---:|"]
    for r in rows:
        med = "—" if r["median_s"] is None else f"{r['median_s']:.1f} s"
        lines.append(f"| {r['preset']} | {r['distance_m']:g} m | {r['rules']} | "
                     f"{r['reconnected']}/{r['runs']} [{r['rate_lo95']:.2f}, "
                     f"{r['rate_hi95']:.2f}] | {r['connected_before']}/{r['runs']} | {med} |")
    (out / "reconnect.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
