"""Bridges on demand: bond constraints designed for a bridge of a given length, and changed when an
anchor moves, against the paper's constraints — on the Gazebo and the real-robot bridge swarms.

The physics is the authors' throughout (potentials, gains, sensing, kinematics: the ``bridge``
and ``bridge-real`` presets); the designers choose only the bond constraints
(:mod:`swarm_chem_env.design.bridge`). Three stages, every simulated iteration charged:

1. **design** (per preset): the risk-seeking policy-gradient learner (``train/rspg_bond_design.py``)
   trained once over the bridge targets ``<preset>:D`` for the distances ``D`` (goal-conditioned:
   each generation draws one distance), ``--budget`` episodes of 200 s; and, at the same total
   cost, a TPE search per distance (``swarm-chem design search``, ``--budget / len(D)`` episodes,
   2 seeds per class). The reward is the bridge's graded score (the fraction of the 200 s
   connected, plus half the arms' reach while not).
2. **success against distance**: the paper's constraints and each designer's proposal per
   distance, 200 s from ``--fresh`` fresh seeds (10⁶ + k): connected within 200 s (a Clopper–
   Pearson 95 % interval) and the fraction of the time connected (mean ± 95 % t-interval).
3. **reconnection after the moves** (the presets' own places and moves, ``bridge:moves``):
   ``--fresh`` fresh seeds (2·10⁶ + k) under the paper's constraints; the learner's proposals
   switched at each move to those for the distance nearest the anchors' new distance
   (``switch``); the same with 2 s of no bonds at each move first (``switch+dissolve``: frees
   the robots that closed rings hold); a TPE search on ``bridge:moves`` itself (static,
   ``--moves-budget`` episodes); and a **learned per-move schedule**: the risk-seeking learner
   on ``BridgeDesign-v0`` with ``decisions="moves"`` (one decision at the start and one at each
   move, each running to the next; closed loop: it sees the swarm's bridge state when it
   decides), rewarded by the mean of the windows' graded scores, ``--schedule-budget`` whole
   runs (the last 2 generations re-run its 8 best schedules; ``--schedule-presets``); its best
   schedule is applied window by window; and **rules designed per move from the states the
   moves leave** (``designed per move``, :func:`_design_permove`): after the connect window
   under the ``switch`` rules, for each move a TPE search (``--permove-budget`` trials) whose
   episodes start from ``--permove-seeds`` snapshots of the swarm at that move and last the 60
   s reconnection window, then the best run through the window for the next move's snapshots.
   Reconnected within 60 s after each move, as the bridge report counts it
   (:func:`swarm_chem_env.reproduce.bridge.analyse_run`, at the checks' 0.1 s resolution).

    python benchmarks/bridge_design.py --out docs/results/bridge_design          # full
    python benchmarks/bridge_design.py --tiny --out runs/bridge_design_tiny      # CI

Writes ``distance.md``/``.csv``, ``moves.md``/``.csv``, ``fig_distance.png``, ``results.json``;
the last stdout line is one JSON object. Resumable: finished jobs (``jobs/*.json``) are read
back.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env import load_config  # noqa: E402
from swarm_chem_env.design.targets import BRIDGE_SYMBOLS  # noqa: E402
from swarm_chem_env.experiments import (  # noqa: E402
    cached,
    map_jobs,
    mean_ci,
    portable,
    resolve,
    setting_text,
    write_csv,
)
from swarm_chem_env.experiments.bridge import (  # noqa: E402
    DISSOLVE_S,
    DISTANCES,
    PAPER,
    anchor_distances,
    moves_sim,
    nearest,
    rate_interval,
)
from swarm_chem_env.experiments.seeds import (  # noqa: E402
    BRIDGE_FRESH,
    BRIDGE_MOVES,
    BRIDGE_PERMOVE,
)

FRESH_SEED0 = BRIDGE_FRESH.start  # 10⁶
MOVES_SEED0 = BRIDGE_MOVES.start  # 2·10⁶
PERMOVE_SEED0 = BRIDGE_PERMOVE.start  # 3·10⁶: the swarms the per-move design runs from
ITERATIONS = 20000  # 200 s: the paper's connection window


def _design_rspg(job: dict) -> dict:
    from swarm_chem_env.design.learners.rspg import main as learn

    s = learn(["--targets", ";".join(job["targets"]), "--budget", str(job["budget"]),
               "--iterations", str(job["iterations"]), "--batch", str(job["batch"]),
               "--rescore", str(job["rescore"]), "--seed", str(job["seed"]),
               "--checkpoints", "", "--out", str(resolve(job["dir"]))])
    per = {t: {"bound": p["bound"], "orbitals": p["orbitals"], "graded": p["graded"],
               "exact": p["exact"], "source": "best sampled"}
           for t, p in s["per_target"].items()}
    for t in job["targets"]:  # a distance no generation drew: the policy's one-shot choice
        if t not in per:
            per[t] = {**_one_shot(resolve(job["dir"]) / "policy.pt", t), "source": "one-shot"}
    return {"per_target": per,
            "episodes": s["episodes"], "iterations_used": s["iterations"],
            "wall_time_s": s["wall_time_s"]}


def _design_schedule(job: dict) -> dict:
    """The learned per-move schedule: one setting per window of ``<preset>:moves``."""
    from swarm_chem_env.design.learners.rspg import main as learn

    s = learn(["--target", job["target"], "--decide-at-moves", "--episode-reward", "mean",
               "--budget", str(job["budget"]), "--batch", str(job["batch"]),
               "--rescore", str(job["rescore"]), "--seed", str(job["seed"]),
               "--checkpoints", "", "--out", str(resolve(job["dir"]))])
    p = s["proposal"]
    return {"schedule": [{"bound": x["bound"], "orbitals": x["orbitals"]} for x in p["schedule"]],
            "graded": p["graded"], "exact": p["exact"], "episodes": s["episodes"],
            "iterations_used": s["iterations"], "wall_time_s": s["wall_time_s"]}


def _design_permove(job: dict) -> dict:
    """Rules designed for each move from the states the moves leave: window by window (after
    the connect window under ``job["phase0"]``), a TPE search (Optuna) over the constraints
    whose episodes start at the move from ``job["seeds"]``' snapshots and last the reconnection
    window (``react_s``: 60 s), scored by the graded bridge score of that window (connected, or
    half the reach); the best is then run through the whole window from every snapshot, which
    gives the next move's snapshots. Greedy: each move's rules are chosen for that move alone.
    Every iteration simulated is charged (snapshots included); a class TPE proposes again is
    read back, not re-run. ``job["enqueue"]``: settings tried first, per move;
    ``job["window_cap_s"]`` (the CI size only): no window longer than that."""
    import optuna

    from swarm_chem_env import Constraints, Simulator
    from swarm_chem_env.design.bridge import CHECK, run_bridge, score_checks
    from swarm_chem_env.design.canonical import (
        action_constraints,
        action_id,
        action_nvec,
        canonical,
        encode_action,
    )
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.reproduce.bridge import bridge_events, default_steps

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    cfg = design_swarm(f"{job['preset']}:moves")
    events = bridge_events(cfg, default_steps(cfg))
    S, mb, counts = cfg.n_species, 4, [sp.count for sp in cfg.species]
    nvec = action_nvec(S, mb)
    sims = [Simulator(cfg, seed=s) for s in job["seeds"]]
    used = {"iterations": 0}
    cap = round(job["window_cap_s"] / cfg.world.dt) if "window_cap_s" in job else None

    def run_from(snaps, c, n):
        out = []
        for sim, st in zip(sims, snaps, strict=True):
            if st is not None:
                sim.set_state(st.copy())
            sim.set_constraints(c)
            out.append(run_bridge(sim, n, CHECK))
            used["iterations"] += n
        return out

    c0 = Constraints(*canonical(job["phase0"]["bound"], job["phase0"]["orbitals"], counts))
    run_from([None] * len(sims), c0, _capped(events[0].end - events[0].start, cap))
    snaps = [sim.state.copy() for sim in sims]
    phases, found = [job["phase0"]], []
    react = round(job["react_s"] / cfg.world.dt)
    for k, e in enumerate(events[1:], start=1):
        n = _capped(e.end - e.start, cap)
        seen: dict[int, float] = {}

        def objective(trial, snaps=snaps, n=n, seen=seen):
            a = np.array([trial.suggest_int(f"a{j}", 0, int(v) - 1) for j, v in enumerate(nvec)])
            c = canonical(action_constraints(a, S, mb), counts)
            cid = action_id(c, mb)
            if cid not in seen:
                seen[cid] = float(np.mean([score_checks(p)[1]
                                           for p in run_from(snaps, c, min(n, react))]))
            return seen[cid]

        study = optuna.create_study(direction="maximize",
                                    sampler=optuna.samplers.TPESampler(seed=job["seed"] + k))
        for q in job["enqueue"][k - 1]:
            a = encode_action(q["bound"], q["orbitals"], mb)
            study.enqueue_trial({f"a{j}": int(x) for j, x in enumerate(a)})
        study.optimize(objective, n_trials=job["budget"])
        a = np.array([study.best_params[f"a{j}"] for j in range(len(nvec))])
        best = canonical(action_constraints(a, S, mb), counts)
        phases.append({"bound": best.bound.tolist(), "orbitals": best.orbitals.tolist()})
        found.append({"move": k, "score": study.best_value, "classes": len(seen)})
        run_from(snaps, best, n)
        snaps = [sim.state.copy() for sim in sims]
    return {"schedule": phases, "moves": found, "iterations_used": used["iterations"]}


def _capped(n: int, cap: int | None) -> int:
    return n if cap is None else min(n, cap)


def _one_shot(policy_path: Path, target: str) -> dict:
    """The trained policy's most likely setting for ``target`` (no simulation)."""
    import torch

    from swarm_chem_env.design.bridge_env import BridgeDesignEnv
    from swarm_chem_env.design.learners.rspg import load_policy

    env = BridgeDesignEnv(target)
    obs, _ = env.reset(seed=0)
    policy = load_policy(policy_path, obs.shape[0], env.S, env.max_bond)
    a = policy.actions(policy.mode(torch.as_tensor(obs[None])))[0]
    b, o = env.canonical(a)
    return {"bound": b.tolist(), "orbitals": o.tolist()}


def _design_tpe(job: dict) -> dict:
    from swarm_chem_env.design.search import search

    r = search(job["target"], method="tpe", budget=job["budget"], seeds=2,
               iterations=job["iterations"], workers=1, out=resolve(job["dir"]), seed=job["seed"],
               progress=False)
    return {"bound": list(r.best_bound), "orbitals": [list(x) for x in r.best_orbitals],
            "graded": r.best_score, "exact": r.best_exact, "episodes": r.budget_used,
            "iterations_used": r.simulated_iterations, "wall_time_s": r.wall_time}


def _distance_eval(job: dict) -> dict:
    from swarm_chem_env.design.swarm import design_swarm, run_episodes

    cfg = design_swarm(job["target"])
    res = run_episodes(cfg, job["target"], [(job["bound"], job["orbitals"], s)
                                            for s in job["seeds"]],
                       iterations=job["iterations"])
    return {"runs": [{"seed": r.seed, "exact": r.exact, "graded": r.graded, **r.details}
                     for r in res]}


def _moves_run(job: dict) -> dict:
    """One ``<preset>:moves`` run whose constraints change at each move (``job["phases"]``:
    one setting per window, the first before any move), optionally with ``dissolve`` seconds of
    no bonds at each move; the per-event outcomes of the bridge report."""
    from swarm_chem_env.design.bridge import CHECK
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.reproduce.bridge import analyse_run, bridge_events

    cfg = design_swarm(f"{job['preset']}:moves")
    steps = job["steps"]
    events = bridge_events(cfg, steps)
    dt = cfg.world.dt
    out, checks = [], {}
    for seed in job["seeds"]:
        probe, _ = moves_sim(cfg, seed, events, job["phases"], job["dissolve_s"])
        # per iteration: the check at the end of its block of CHECK iterations (0.1 s
        # resolution; a move starts a block, so no block mixes the before and the after)
        c = np.repeat(probe.connected, CHECK)[:steps]
        chain = np.zeros(steps, np.int64)
        chain[-1] = probe.chain_end
        for ev in analyse_run(c, chain, events, dt, seed=seed):
            out.append({"seed": seed, "event": ev.event, "before": ev.before,
                        "reached": ev.reached, "time_s": ev.time_s,
                        "connected_fraction": ev.connected_fraction})
        checks[str(seed)] = "".join("1" if x else "0" for x in probe.connected)
    return {"runs": out, "checks": checks, "check_every": CHECK}


def _run_job(item) -> dict:
    path, job = item
    fn = {"rspg": _design_rspg, "tpe": _design_tpe, "eval": _distance_eval,
          "moves": _moves_run, "schedule": _design_schedule,
          "permove": _design_permove}[job["kind"]]
    return cached(resolve(path), job, fn)


def _key(out: Path, name: str) -> str:
    """The (repo-relative) path of a job's file, the key its result is found by."""
    return portable(out / "jobs" / f"{name}.json")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/results/bridge_design")
    ap.add_argument("--presets", default="bridge,bridge-real")
    ap.add_argument("--budget", type=int, default=384, help="design episodes per preset")
    ap.add_argument("--moves-budget", type=int, default=64)
    ap.add_argument("--schedule-budget", type=int, default=192,
                    help="whole moves runs for the learned per-move schedule (0: none)")
    ap.add_argument("--schedule-presets", default="bridge-real",
                    help="the presets that get the learned per-move schedule")
    ap.add_argument("--permove-budget", type=int, default=40,
                    help="TPE trials per move for the rules designed from the move states")
    ap.add_argument("--permove-seeds", type=int, default=8,
                    help="swarms (snapshots) each per-move trial runs from")
    ap.add_argument("--fresh", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tiny", action="store_true", help="CI size: 2 distances, 200 iterations")
    return ap


def main(argv=None) -> dict:
    args = _parser().parse_args(argv)
    out = Path(args.out)
    (out / "jobs").mkdir(parents=True, exist_ok=True)
    presets = [p for p in args.presets.split(",") if p]
    its = 200 if args.tiny else ITERATIONS
    dists = {p: DISTANCES[p][:2] if args.tiny else DISTANCES[p] for p in presets}
    budget, mbudget, fresh = ((12, 4, 2) if args.tiny else
                              (args.budget, args.moves_budget, args.fresh))
    t0 = time.perf_counter()

    def job(name, **kw):
        return (_key(out, name), kw)

    design = _design_jobs(args, presets, dists, its, budget, mbudget, out, job)
    done = dict(zip([j[0] for j in design], map_jobs(_run_job, design, args.workers), strict=True))
    learned = {p: done[_key(out, f"rspg_{p}")]["per_target"] for p in presets}
    switch = {p: [learned[p][f"{p}:{nearest(dists[p], d):g}"] for d in anchor_distances(p)]
              for p in presets}
    permove = [job(f"permove_{p}", kind="permove", preset=p, phase0=_rules(switch[p][0]),
                   enqueue=[[_rules(x), PAPER] for x in switch[p][1:]],
                   seeds=[PERMOVE_SEED0 + k for k in range(1 if args.tiny else
                                                           args.permove_seeds)],
                   budget=2 if args.tiny else args.permove_budget,
                   react_s=1.0 if args.tiny else 60.0, seed=args.seed,
                   # tiny: every window cut to 2 s (a smoke run of the code path: the moves
                   # then fall after the snapshots); absent at full size, so that committed
                   # jobs are read back
                   **({"window_cap_s": 2.0} if args.tiny else {})) for p in presets]
    done.update(zip([j[0] for j in permove], map_jobs(_run_job, permove, args.workers),
                    strict=True))
    print(f"designs done ({time.perf_counter() - t0:.0f} s)", flush=True)

    evals, moves, fig_variants = [], [], {}
    fresh_seeds = [FRESH_SEED0 + k for k in range(fresh)]
    for p in presets:
        for d in dists[p]:
            t = f"{p}:{d:g}"
            tpe = done[_key(out, f"tpe_{t}")]
            for rules, s in (("paper", PAPER), ("rspg", learned[p][t]), ("tpe", tpe)):
                evals.append(job(f"eval_{t}_{rules}", kind="eval", target=t, rules=rules,
                                 bound=s["bound"], orbitals=s["orbitals"], seeds=fresh_seeds,
                                 iterations=its))
        variants = _variants(p, switch[p], done, out, args.tiny)
        fig_variants[p] = {k: variants[k] for k in ("paper", "switch+dissolve",
                                                    "designed per move") if k in variants}
        moves += _moves_jobs(p, variants, fresh, args.tiny, job)
    later = evals + moves
    res = dict(zip([j[0] for j in later], map_jobs(_run_job, later, args.workers), strict=True))
    results = _summarise(presets, dists, done, res, evals, moves, out)
    results.update(wall_time_s=round(time.perf_counter() - t0, 1), tiny=args.tiny,
                   budget=budget, moves_budget=mbudget, fresh=fresh, iterations=its)
    _write(out, results, args.tiny)
    if not args.tiny:
        for p, variants in fig_variants.items():
            _fig5(out / f"fig_bridge_{p}.png", p, variants, MOVES_SEED0,
                  _moves_iterations(p, False))
    print(json.dumps({k: results[k] for k in ("wall_time_s", "goal_moves", "budget")}))
    return results


def _fmt(p: dict) -> str:
    return setting_text(p["bound"], p["orbitals"], BRIDGE_SYMBOLS)


def _rules(s: dict) -> dict:
    return {"bound": list(s["bound"]), "orbitals": [list(r) for r in s["orbitals"]]}


def _design_jobs(args, presets, dists, its, budget, mbudget, out, job) -> list:
    """Stage 1: the learner over the distances and a TPE search per distance, a TPE search on
    the moves, and the learned per-move schedule, per preset."""
    scheduled = {p for p in args.schedule_presets.split(",") if p}
    design = []
    for p in presets:
        targets = [f"{p}:{d:g}" for d in dists[p]]
        # tiny: batches of 4, one generation and the re-scoring one (12 episodes)
        design.append(job(f"rspg_{p}", kind="rspg", targets=targets, budget=budget,
                          iterations=its, batch=4 if args.tiny else 8, rescore=1, seed=args.seed,
                          dir=portable(out / "train" / p)))
        per = budget // len(targets)
        design += [job(f"tpe_{t}", kind="tpe", target=t, budget=per, iterations=its,
                       seed=args.seed, dir=portable(out / "search" / t)) for t in targets]
        design.append(job(f"tpe_{p}:moves", kind="tpe", target=f"{p}:moves", budget=mbudget,
                          iterations=_moves_iterations(p, args.tiny), seed=args.seed,
                          dir=portable(out / "search" / f"{p}:moves")))
        if p in scheduled and args.schedule_budget:
            # tiny: one generation of 2 whole runs (a moves run is never shortened)
            design.append(job(f"schedule_{p}:moves", kind="schedule", target=f"{p}:moves",
                              budget=2 if args.tiny else args.schedule_budget,
                              batch=2 if args.tiny else 8, rescore=0 if args.tiny else 2,
                              seed=args.seed, dir=portable(out / "schedule" / p)))
    return design


def _variants(p, switch, done, out, tiny) -> dict:
    """The rule sets of the moves runs: name -> (one setting per window, dissolve seconds)."""
    windows = switch[:1] if tiny else switch  # tiny: 200 iterations, the connect window only
    w = len(windows)
    tpe_m = done[_key(out, f"tpe_{p}:moves")]
    variants = {"paper": ([PAPER] * w, 0.0), "switch": (windows, 0.0),
                "switch+dissolve": (windows, DISSOLVE_S),
                "tpe (static, on the moves)": ([tpe_m] * w, 0.0)}
    sched = done.get(_key(out, f"schedule_{p}:moves"))
    if sched is not None:
        variants["learned schedule"] = (sched["schedule"][:w], 0.0)
        _write_schedule(out / f"schedule_{p}.json", p, sched["schedule"])
    per = done[_key(out, f"permove_{p}")]["schedule"]
    variants["designed per move"] = (per[:w], 0.0)
    _write_schedule(out / f"permove_{p}.json", p, per)
    return variants


def _moves_jobs(p, variants, fresh, tiny, job) -> list:
    """One job per variant and quarter of the fresh moves seeds (both cores busy)."""
    moves_seeds = [MOVES_SEED0 + k for k in range(fresh)]
    windows = anchor_distances(p)[:1] if tiny else anchor_distances(p)
    out = []
    for name, (phases, dis) in variants.items():
        for k in range(0, fresh, max(1, fresh // 4)):
            seeds = moves_seeds[k:k + max(1, fresh // 4)]
            out.append(job(f"moves_{p}_{name.split()[0]}_{k}", kind="moves", preset=p,
                           analysis=2, variant=name, windows=windows,
                           steps=_moves_iterations(p, tiny),
                           phases=[_rules(s) for s in phases], dissolve_s=dis, seeds=seeds))
    return out


def _write_schedule(path: Path, preset: str, schedule: list[dict]) -> None:
    """The learned per-move schedule as a plain schedule file that ``swarm-chem play PRESET
    --schedule FILE`` replays live (:mod:`swarm_chem_env.play.schedule_demand`): one phase
    per window of the preset's moves run."""
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.reproduce.bridge import bridge_events, default_steps

    cfg = design_swarm(f"{preset}:moves")
    events = bridge_events(cfg, default_steps(cfg))
    phases = [{"iterations": e.end - e.start, "bound": x["bound"], "orbitals": x["orbitals"]}
              for e, x in zip(events, schedule, strict=True)]
    path.write_text(json.dumps({"target": f"{preset}:moves", "species": cfg.species_names,
                                "phases": phases}, indent=1) + "\n")


def _moves_iterations(preset: str, tiny: bool) -> int:
    from swarm_chem_env.reproduce.bridge import default_steps

    return 200 if tiny else default_steps(load_config(preset))


def _summarise(presets, dists, done, res, evals, moves, out) -> dict:
    rows = []
    for path, j in evals:
        runs = res[path]["runs"]
        n = len(runs)
        k = sum(r["first_connected_s"] is not None for r in runs)
        lo, hi = rate_interval(k, n)
        f, fh = mean_ci([r["exact"] for r in runs], 0.95) if n > 1 else (runs[0]["exact"], 0)
        t = [r["first_connected_s"] for r in runs if r["first_connected_s"] is not None]
        rows.append({"preset": j["target"].split(":")[0], "distance_m": float(
            j["target"].split(":")[1]), "rules": j["rules"], "bound": j["bound"],
            "orbitals": j["orbitals"], "connected": k, "runs": n, "rate": k / n,
            "rate_lo95": lo, "rate_hi95": hi, "fraction_connected": f,
            "fraction_ci95": fh, "median_connect_s": float(np.median(t)) if t else None})
    mrows = []
    by_variant: dict[tuple, list] = {}
    for path, j in moves:
        by_variant.setdefault((j["preset"], j["variant"]), []).extend(res[path]["runs"])
    goal = {}
    for (p, v), runs in by_variant.items():
        ds = anchor_distances(p)
        for e in sorted({r["event"] for r in runs}, key=lambda s: (s != "connect", s)):
            ev = [r for r in runs if r["event"] == e]
            n = len(ev)
            win = 200.0 if e == "connect" else 60.0
            k = sum(r["reached"] and r["time_s"] <= win for r in ev)
            lo, hi = rate_interval(k, n)
            idx = 0 if e == "connect" else int(e[4:])
            mrows.append({"preset": p, "variant": v, "event": e, "anchors_m": ds[idx],
                          "within": k, "runs": n, "rate": k / n, "rate_lo95": lo,
                          "rate_hi95": hi, "window_s": win,
                          "connected_fraction": float(np.mean([r["connected_fraction"]
                                                               for r in ev]))})
        goal[f"{p} / {v}"] = all(r["rate"] >= 0.8 for r in mrows
                                 if r["preset"] == p and r["variant"] == v)
    cost = {}
    for p in presets:
        r = done[_key(out, f"rspg_{p}")]
        tp = [done[_key(out, f"tpe_{p}:{d:g}")] for d in dists[p]]
        cost[p] = {"rspg_iterations": r["iterations_used"],
                   "tpe_iterations": sum(x["iterations_used"] for x in tp),
                   "rspg_wall_s": r["wall_time_s"],
                   "tpe_wall_s": round(sum(x["wall_time_s"] for x in tp), 1)}
        pm = done.get(_key(out, f"permove_{p}"))
        if pm:  # the rules designed per move from the move states: cost, settings, scores
            cost[p].update(permove_iterations=pm["iterations_used"],
                           permove=[_fmt(x) for x in pm["schedule"]],
                           permove_search=pm["moves"])
        sj = done.get(_key(out, f"schedule_{p}:moves"))
        if sj:  # the learned per-move schedule: its cost and its settings, window by window
            cost[p].update(schedule_iterations=sj["iterations_used"],
                           schedule_episodes=sj["episodes"], schedule_wall_s=sj["wall_time_s"],
                           schedule=[_fmt(x) for x in sj["schedule"]])
    return {"distance": rows, "moves": mrows, "goal_moves": goal, "cost": cost,
            "anchor_distances": {p: anchor_distances(p) for p in presets}}


def _write(out: Path, results: dict, tiny: bool) -> None:
    rows, mrows = results["distance"], results["moves"]
    for name, rs in (("distance", rows), ("moves", mrows)):
        if rs:
            write_csv(out / f"{name}.csv", rs)
    lines = ["| swarm | anchors | rules | constraints (canonical) | connected ≤ 200 s [95 % CI] "
             "| time connected | median connect |", "|---|---:|---|---|---|---|---:|"]
    for r in rows:
        med = "—" if r["median_connect_s"] is None else f"{r['median_connect_s']:.1f} s"
        lines.append(
            f"| {r['preset']} | {r['distance_m']:g} m | {r['rules']} | "
            f"`{_fmt(r)}` | {r['connected']}/{r['runs']} "
            f"[{r['rate_lo95']:.2f}, {r['rate_hi95']:.2f}] | "
            f"{r['fraction_connected']:.2f} ± {r['fraction_ci95']:.2f} | {med} |")
    (out / "distance.md").write_text("\n".join(lines) + "\n")
    ml = ["| swarm | rules | event | anchors apart | within window [95 % CI] | time connected |",
          "|---|---|---|---:|---|---:|"]
    for r in mrows:
        ml.append(f"| {r['preset']} | {r['variant']} | {r['event']} (≤ {r['window_s']:g} s) | "
                  f"{r['anchors_m']:.2f} m | {r['within']}/{r['runs']} "
                  f"[{r['rate_lo95']:.2f}, {r['rate_hi95']:.2f}] | "
                  f"{r['connected_fraction']:.2f} |")
    (out / "moves.md").write_text("\n".join(ml) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    if rows and not tiny:
        _figure(out / "fig_distance.png", rows)


def _fig5(path: Path, preset: str, variants: dict, seed: int, steps: int) -> None:
    """Fig. 5 analogue: one moves run (``seed``) per variant, a row of snapshots at the end
    of each window (just before each move, and at the end), bonds drawn, anchors flagged."""
    from matplotlib.lines import Line2D

    from swarm_chem_env.design.bridge import bridge_probe
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.render import Scene
    from swarm_chem_env.render.figures import new_figure, plot_scene
    from swarm_chem_env.reproduce.bridge import bridge_colors, bridge_events

    cfg = design_swarm(f"{preset}:moves")
    events = bridge_events(cfg, steps)
    w = cfg.world
    colors = bridge_colors(cfg)
    scene = Scene.from_config(cfg, colors=colors, legend=False)  # the legend goes below
    fig = new_figure((3.1 * len(events), 3.5 * len(variants) + 0.4))
    axes = fig.subplots(len(variants), len(events), squeeze=False)
    for i, (name, (phases, dis)) in enumerate(variants.items()):
        _, ends = moves_sim(cfg, seed, events, phases, dis)
        for j, (e, st) in enumerate(zip(events, ends, strict=True)):
            a = np.flatnonzero(st.anchor)[:2]
            connected = bridge_probe(st.bonds, st.bond_counts, st.positions, a[0], a[1])[0]
            when = "before the next move" if j + 1 < len(events) else "at the end"
            plot_scene(axes[i, j], scene, st.positions, st.species, st.bonds, st.bond_counts,
                       flags=st.anchor,
                       title=f"{e.label if e.is_move else 'connect'}\n{when} "
                             f"(t = {e.end * w.dt:.0f} s): "
                             f"{'bridged' if connected else 'not bridged'}")
            axes[i, j].title.set_fontsize("x-small")
        axes[i, 0].set_ylabel(name)
    rgb = colors.astype(float) / 255.0
    handles = [Line2D([], [], marker="o", linestyle="", markerfacecolor=rgb[k],
                      markeredgecolor=rgb[k] * 0.6, label=sp.name)
               for k, sp in enumerate(cfg.species)]
    axes[-1, 0].legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                       ncol=len(handles), frameon=False, fontsize="x-small")
    fig.suptitle(f"{preset}: the paper's constraints and the designed ones, one run "
                 f"(seed {seed}); red flags: the anchors, lines: bonds")
    fig.savefig(path, dpi=100, bbox_inches="tight", pad_inches=0.15)


def _figure(path: Path, rows) -> None:
    from swarm_chem_env.render.figures import new_figure

    presets = list(dict.fromkeys(r["preset"] for r in rows))
    fig = new_figure((5.2 * len(presets), 3.8))
    axes = np.atleast_1d(fig.subplots(1, len(presets)))
    style = {"paper": ("k", "o", "paper's constraints"), "rspg": ("C3", "s", "designed (RSPG)"),
             "tpe": ("C0", "^", "designed (TPE)")}
    for ax, p in zip(axes, presets, strict=True):
        for rules, (c, m, label) in style.items():
            rs = sorted((r for r in rows if r["preset"] == p and r["rules"] == rules),
                        key=lambda r: r["distance_m"])
            if not rs:
                continue
            x = [r["distance_m"] for r in rs]
            y = [r["rate"] for r in rs]
            err = [[r["rate"] - r["rate_lo95"] for r in rs], [r["rate_hi95"] - r["rate"]
                                                               for r in rs]]
            ax.errorbar(x, y, yerr=err, color=c, marker=m, capsize=3, label=label)
        ax.axhline(0.8, color="0.6", ls=":", lw=1)
        ax.set_title(f"{p}: connected within 200 s")
        ax.set_xlabel("anchor distance (m)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("fraction of fresh seeds (95 % CI)")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
