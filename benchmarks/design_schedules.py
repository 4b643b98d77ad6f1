"""Shapes by changing the constraints during the run: learned schedules against the best static
setting, at equal total iterations, scored on fresh seeds.

For one shape target on one swarm (default ``ring:6`` on 24 O + 12 C):

* **static optimum**: the exhaustive search over every canonical class at ``--total``
  iterations (``--static-seeds`` seeds each); its ``--static-top`` best classes by mean exact
  score are re-scored on the fresh seeds and the best of them is the static optimum (picking
  on the fresh seeds favours the static side, so the comparison is conservative);
* **open-loop schedule**: the risk-seeking learner (``train/rspg_bond_design.py``) with
  ``--decisions`` decisions of ``total / decisions`` iterations and ``--inputs open`` (it knows
  only which decision it is), reward the exact score; its proposal is the best schedule it
  sampled, after ``--rescore`` generations that re-run its current best schedules on new
  swarms (charged, within the budget: a single lucky episode does not make a proposal);
* **closed-loop schedule**: the same learner with ``--inputs closed``: it sees the census, the
  setting in force and the scores at each decision. It is scored twice: its greedy policy run
  in closed loop on each fresh swarm, and its best sampled schedule replayed open loop.

Every setting is scored through the design env with ``--decisions`` decisions on the same
``--eval-seeds`` fresh swarms (``reset(seed=10 000 + k)``; a static class is the schedule that
repeats it, which is bit-identical to not changing it), 95 % t-intervals. Every search and
learner episode is charged.

    python benchmarks/design_schedules.py --out docs/results/design_schedules/ring6       # full
    python benchmarks/design_schedules.py --tiny --out runs/design_schedules_tiny         # CI

Writes ``table.md``, ``table.csv``, ``results.json``; the last stdout line is one JSON object.
Resumable: finished jobs (``*.json`` in ``--out``) are read back.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env.experiments import (  # noqa: E402
    cached,
    map_jobs,
    mean_ci,
    portable,
    resolve,
    setting_text,
    write_csv,
)
from swarm_chem_env.experiments.seeds import DESIGN_EVAL  # noqa: E402


def schedule_episodes(target: str, species: str, schedule: list[dict], seeds: list[int],
                      iterations: int) -> list[dict]:
    """Each fresh swarm's last info under a fixed schedule (one ``{"bound", "orbitals"}`` per
    decision, ``iterations`` each), all swarms in one compiled batch."""
    from swarm_chem_env.design.canonical import encode_action
    from swarm_chem_env.design.vector import BondDesignVectorEnv

    env = BondDesignVectorEnv(len(seeds), target=target, species=species,
                              iterations=iterations, decisions=len(schedule))
    env.reset(seed=list(seeds))
    mb = env.envs[0].max_bond
    for step in schedule:
        act = encode_action(step["bound"], step["orbitals"], mb)
        res = env.decide(np.repeat(act[None], len(seeds), 0))
    return [r[4] for r in res]


def greedy_policy_episodes(target: str, species: str, policy_path: str, seeds: list[int],
                           iterations: int, decisions: int) -> list[dict]:
    """Each fresh swarm's last info when the saved policy chooses every decision greedily from
    what it sees then (closed loop)."""
    import torch

    from swarm_chem_env.design.learners.rspg import greedy_episodes, load_policy
    from swarm_chem_env.design.vector import BondDesignVectorEnv

    torch.set_num_threads(1)
    env = BondDesignVectorEnv(len(seeds), target=target, species=species,
                              iterations=iterations, decisions=decisions)
    first = env.envs[0]
    inputs = torch.load(resolve(policy_path), weights_only=False)["args"]["inputs"]
    policy = load_policy(resolve(policy_path), env.single_observation_space.shape[0], first.S,
                         first.max_bond)
    return greedy_episodes(policy, env, seeds, inputs)


def _stats(infos: list[dict]) -> dict:
    g, gh = mean_ci([i["graded"] for i in infos], 0.95)
    x, xh = mean_ci([i["exact"] for i in infos], 0.95)
    return {"graded": g, "graded_ci95": gh, "exact": x, "exact_ci95": xh,
            "census": infos[0]["census"]}


def _static(job: dict) -> dict:
    from swarm_chem_env.design.search import search

    r = search(job["target"], species=job["species"], method="exhaustive",
               seeds=list(range(job["seeds"])), iterations=job["total"],
               workers=job["workers"], out=resolve(job["dir"]), progress=False)
    top = sorted(r.ranking(), key=lambda e: (-e.exact, -e.graded, e.class_id))[:job["top"]]
    return {"iterations_used": r.simulated_iterations, "episodes": r.episodes,
            "top": [{"bound": list(e.bound), "orbitals": [list(o) for o in e.orbitals],
                     "class_id": e.class_id, "exact": e.exact, "graded": e.graded}
                    for e in top]}


def _learn(job: dict) -> dict:
    from swarm_chem_env.design.learners.rspg import main as learn

    s = learn(["--target", job["target"], "--species", job["species"],
               "--decisions", str(job["decisions"]),
               "--iterations", str(job["total"] // job["decisions"]),
               "--inputs", job["inputs"], "--reward", "exact", "--budget", str(job["budget"]),
               "--rescore", str(job["rescore"]), "--seed", str(job["seed"]),
               "--checkpoints", "", "--out", str(resolve(job["dir"]))])
    return {"iterations_used": s["iterations"], "episodes": s["episodes"],
            "proposal": s["proposal"]}


def _run_job(item) -> dict:
    kind, job, path = item
    return cached(resolve(path), job, _static if kind == "static" else _learn)


def _score(job: dict) -> dict:
    seeds = DESIGN_EVAL.seeds(job["n"])
    per = job["total"] // job["decisions"]
    if job.get("policy"):
        infos = greedy_policy_episodes(job["target"], job["species"], job["policy"], seeds,
                                       per, job["decisions"])
    else:
        infos = schedule_episodes(job["target"], job["species"], job["schedule"], seeds, per)
    return {**_stats(infos), "schedules": [[s["class_id"] for s in i["schedule"]]
                                           for i in infos] if job.get("policy") else None}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--target", default="ring:6")
    ap.add_argument("--species", default="oxygen=24,carbon=12")
    ap.add_argument("--total", type=int, default=2000, help="iterations per episode, in all")
    ap.add_argument("--decisions", type=int, default=2)
    ap.add_argument("--budget", type=int, default=448, help="learner episodes per run")
    ap.add_argument("--seeds", type=int, default=3, help="learner runs per kind")
    ap.add_argument("--rescore", type=int, default=4,
                    help="the learners' re-scoring generations (within --budget)")
    ap.add_argument("--static-seeds", type=int, default=2)
    ap.add_argument("--static-top", type=int, default=5)
    ap.add_argument("--eval-seeds", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tiny", action="store_true", help="CI smoke size")
    args = ap.parse_args(argv)
    if args.tiny:
        # one chain's worth of robots: the exhaustive static search has 260 classes (1 360
        # on 4 O + 2 C) and is most of the tiny run's cost
        args.target, args.species, args.total = "chain:3", "oxygen=2,carbon=1", 80
        args.budget, args.seeds, args.static_seeds, args.static_top, args.eval_seeds = \
            16, 1, 1, 2, 2
        args.rescore = 1
    if args.total % args.decisions:
        ap.error(f"--total: expected a multiple of --decisions ({args.decisions}), found "
                 f"{args.total}")
    t0 = time.perf_counter()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    base = {"target": args.target, "species": args.species, "total": args.total}
    static_job = {**base, "seeds": args.static_seeds, "top": args.static_top,
                  "workers": args.workers, "dir": portable(out / "static")}
    static = _run_job(("static", static_job, portable(out / "static.json")))
    learn_jobs = [("learn", {**base, "decisions": args.decisions, "inputs": inp,
                             "budget": args.budget, "rescore": args.rescore, "seed": s,
                             "dir": portable(out / f"{inp}_{s}")},
                   portable(out / f"{inp}_{s}.json"))
                  for inp in ("open", "closed") for s in range(1, args.seeds + 1)]
    runs = map_jobs(_run_job, learn_jobs, args.workers)
    entries = _entries(static, learn_jobs, runs, args)
    ev = {"n": args.eval_seeds, "decisions": args.decisions, **base}
    scored = map_jobs(_score, [{**ev, **e["job"]} for e in entries], args.workers)
    rows = []
    for e, sc in zip(entries, scored, strict=True):
        rows.append({"method": e["method"], "run": e["run"], "setting": e["setting"],
                     "exact": sc["exact"], "exact_ci95": sc["exact_ci95"],
                     "graded": sc["graded"], "graded_ci95": sc["graded_ci95"],
                     "cost_iterations": e["cost"], "census": json.dumps(sc["census"]),
                     "greedy_schedules": json.dumps(sc["schedules"])})
    summary = _summarise(rows)
    results = {"settings": {k: (portable(v) if isinstance(v, Path) else v)
                            for k, v in vars(args).items()},
               "rows": rows, "summary": summary, "wall_time_s": time.perf_counter() - t0}
    _write(out, rows, results, args)
    print(json.dumps({"target": args.target, "out": str(out), **summary,
                      "wall_time_s": round(results["wall_time_s"], 1)}))
    return results


def _fmt(syms, p) -> str:
    return setting_text(p["bound"], p["orbitals"], syms)


def _sched_text(syms, sched) -> str:
    return " → ".join(_fmt(syms, s) for s in sched)


def _entries(static: dict, learn_jobs, runs, args) -> list[dict]:
    """Everything to score: the static top classes, each run's best schedule, and each
    closed-loop run's greedy policy."""
    from swarm_chem_env.design.swarm import design_swarm

    syms = design_swarm(args.target, args.species).symbols
    out = []
    for k, c in enumerate(static["top"]):
        sched = [{"bound": c["bound"], "orbitals": c["orbitals"]}] * args.decisions
        out.append({"method": "static", "run": k, "setting": _fmt(syms, c),
                    "cost": static["iterations_used"], "job": {"schedule": sched}})
    for (_, job, _), r in zip(learn_jobs, runs, strict=True):
        sched = r["proposal"]["schedule"]
        name = f"{job['inputs']}-loop"
        out.append({"method": f"{name} (best sampled)", "run": job["seed"],
                    "setting": _sched_text(syms, sched), "cost": r["iterations_used"],
                    "job": {"schedule": sched}})
        if job["inputs"] == "closed":
            out.append({"method": "closed-loop (greedy policy)", "run": job["seed"],
                        "setting": "policy", "cost": r["iterations_used"],
                        "job": {"policy": portable(resolve(job["dir"]) / "policy.pt")}})
    return out


def _summarise(rows: list[dict]) -> dict:
    """The static optimum (best fresh-seed exact of the static top classes) and, per learned
    method, the mean over runs and the best run, with its ratio to the static optimum."""
    static = max((r for r in rows if r["method"] == "static"), key=lambda r: r["exact"])
    out = {"static optimum": {"exact": static["exact"], "exact_ci95": static["exact_ci95"],
                              "setting": static["setting"]}}
    for m in sorted({r["method"] for r in rows} - {"static"}):
        sel = [r for r in rows if r["method"] == m]
        best = max(sel, key=lambda r: r["exact"])
        out[m] = {"mean_exact": float(np.mean([r["exact"] for r in sel])),
                  "best_exact": best["exact"], "best_exact_ci95": best["exact_ci95"],
                  "best_ratio_to_static": (best["exact"] / static["exact"]
                                           if static["exact"] > 0 else None),
                  "best_disjoint_from_static": bool(
                      best["exact"] - best["exact_ci95"]
                      > static["exact"] + static["exact_ci95"]),
                  "runs": len(sel)}
    return out


def _write(out: Path, rows: list[dict], results: dict, args) -> None:
    write_csv(out / "table.csv", rows)
    lines = [f"`{args.target}` on {args.species}, {args.total} iterations per episode "
             f"({args.decisions} decisions of {args.total // args.decisions} for the "
             f"schedules). Exact and graded scores on {args.eval_seeds} fresh swarms, mean ± "
             f"95 % t-interval; cost = simulated iterations of the search or the learner run.",
             "", "| method | run | setting (per decision) | exact | graded | cost |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['run']} | `{r['setting']}` | {r['exact']:.3f} ± "
                     f"{r['exact_ci95']:.3f} | {r['graded']:.3f} ± {r['graded_ci95']:.3f} | "
                     f"{r['cost_iterations']:,} |")
    lines.append("")
    s = results["summary"]
    st = s["static optimum"]
    lines.append(f"- static optimum: `{st['setting']}`, exact {st['exact']:.3f} ± "
                 f"{st['exact_ci95']:.3f}")
    for m, v in s.items():
        if m == "static optimum":
            continue
        ratio = "-" if v["best_ratio_to_static"] is None else f"{v['best_ratio_to_static']:.2f}"
        lines.append(f"- {m}: mean over {v['runs']} runs {v['mean_exact']:.3f}; best run "
                     f"{v['best_exact']:.3f} ± {v['best_exact_ci95']:.3f} = {ratio} × the "
                     f"static optimum; intervals disjoint: {v['best_disjoint_from_static']}")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1, default=str))


if __name__ == "__main__":
    main()
