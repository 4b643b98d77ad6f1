"""Which compounds a shape needs: the designer chooses the swarm's composition and its bond
constraints together, against the best constraints for a composition fixed by hand.

The paper's future work: "tackle the problem of which compounds are required to generate a given
shape". For each shape target (default ``ring:6``, ``chain:4``, ``star:4``) on oxygen and
carbon robots:

* **fixed by hand**: the composition ``--fixed`` (default 24 O + 12 C, the schedules' swarm) and
  the exhaustive search over every canonical class (``--static-seeds`` seeds each); its
  ``--static-top`` best classes by mean exact score are re-scored on the fresh seeds and the best
  of them is reported (picking on the fresh seeds favours this side: the comparison is
  conservative);
* **composition + constraints**: the risk-seeking learner (``train/rspg_bond_design.py
  --composition N``) with the robot budget N of the fixed swarm (36): its action is the
  composition weights and the constraints, the swarm is built per episode, reward the exact
  score, ``--budget`` episodes with ``--rescore`` charged re-scoring generations, ``--seeds``
  runs; its proposal (counts and constraints) is scored on the fresh seeds with its own swarm.

Fresh seeds: ``run_episodes`` seeds 10 000 + k, ``--eval-seeds`` of them, 95 % t-intervals, at
the episodes' ``--iterations``. Every search and learner episode is charged.

    python benchmarks/design_composition.py --out docs/results/design_composition       # full
    python benchmarks/design_composition.py --tiny --out runs/design_composition_tiny   # CI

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

from swarm_chem_env.experiments import (  # noqa: E402
    cached,
    map_jobs,
    portable,
    resolve,
    setting_text,
    write_csv,
)
from swarm_chem_env.experiments.scoring import fresh_seed_episodes, scores  # noqa: E402
from swarm_chem_env.experiments.seeds import DESIGN_EVAL  # noqa: E402

TARGETS = ("ring:6", "chain:4", "star:4")


def _static(job: dict) -> dict:
    from swarm_chem_env.design.search import search

    r = search(job["target"], species=job["species"], method="exhaustive",
               seeds=list(range(job["seeds"])), iterations=job["iterations"], workers=1,
               out=resolve(job["dir"]), progress=False)
    top = sorted(r.ranking(), key=lambda e: (-e.exact, -e.graded, e.class_id))[:job["top"]]
    return {"iterations_used": r.simulated_iterations,
            "top": [{"bound": list(e.bound), "orbitals": [list(o) for o in e.orbitals]}
                    for e in top]}


def _learn(job: dict) -> dict:
    from swarm_chem_env.design.learners.rspg import main as learn

    s = learn(["--target", job["target"], "--species", job["names"], "--composition",
               str(job["budget_robots"]), "--iterations", str(job["iterations"]),
               "--reward", "exact", "--budget", str(job["budget"]), "--rescore",
               str(job["rescore"]), "--seed", str(job["seed"]), "--checkpoints", "",
               "--out", str(resolve(job["dir"]))])
    p = s["proposal"]
    return {"iterations_used": s["iterations"], "bound": p["bound"],
            "orbitals": p["orbitals"], "composition": p["composition"]}


def _score(job: dict) -> dict:
    rows = fresh_seed_episodes(job["target"], job["species"], job["bound"], job["orbitals"],
                               job["seeds"], job["iterations"])
    return {**scores(rows), "census": rows[0][3]}


def _run_job(item) -> dict:
    kind, job, path = item
    return cached(resolve(path), job, {"static": _static, "learn": _learn,
                                     "score": _score}[kind])


def _species_text(comp: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in comp.items())


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--targets", default=",".join(TARGETS))
    ap.add_argument("--fixed", default="oxygen=24,carbon=12",
                    help="the hand-fixed composition (its total is the robot budget)")
    ap.add_argument("--iterations", type=int, default=1000)
    ap.add_argument("--budget", type=int, default=448, help="learner episodes per run")
    ap.add_argument("--seeds", type=int, default=3, help="learner runs per target")
    ap.add_argument("--rescore", type=int, default=4)
    ap.add_argument("--static-seeds", type=int, default=2)
    ap.add_argument("--static-top", type=int, default=5)
    ap.add_argument("--eval-seeds", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tiny", action="store_true", help="CI smoke size")
    args = ap.parse_args(argv)
    if args.tiny:
        # one chain's worth of robots (3): the exhaustive search on the fixed side has 260
        # classes (1 360 on 4 O + 2 C) and is most of the tiny run's cost
        args.targets, args.fixed, args.iterations = "chain:3", "oxygen=2,carbon=1", 60
        args.budget, args.seeds, args.rescore = 16, 1, 1
        args.static_seeds, args.static_top, args.eval_seeds = 1, 2, 2
    from swarm_chem_env.design.swarm import parse_species

    fixed = parse_species(args.fixed)
    names = ",".join(f"{k}=1" for k in fixed)
    n_robots = sum(fixed.values())
    targets = [t for t in args.targets.split(",") if t]
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    jobs = []
    for t in targets:
        slug = t.replace(":", "")
        jobs.append(("static", {"target": t, "species": args.fixed, "seeds": args.static_seeds,
                                "top": args.static_top, "iterations": args.iterations,
                                "dir": portable(out / f"{slug}_static")},
                     portable(out / f"{slug}_static.json")))
        jobs += [("learn", {"target": t, "names": names, "budget_robots": n_robots,
                            "iterations": args.iterations, "budget": args.budget,
                            "rescore": args.rescore, "seed": s,
                            "dir": portable(out / f"{slug}_learn_{s}")},
                  portable(out / f"{slug}_learn_{s}.json")) for s in range(1, args.seeds + 1)]
    done = map_jobs(_run_job, jobs, args.workers)
    fresh = DESIGN_EVAL.seeds(args.eval_seeds)
    evals, meta = [], []
    for (kind, job, path), res in zip(jobs, done, strict=True):
        if kind == "static":
            for k, s in enumerate(res["top"]):
                evals.append(("score", {"target": job["target"], "species": args.fixed,
                                        **s, "seeds": fresh, "iterations": args.iterations},
                              f"{path[:-5]}_fresh{k}.json"))
                meta.append(("fixed by hand", job, res, args.fixed))
        else:
            sp = _species_text(res["composition"])
            evals.append(("score", {"target": job["target"], "species": sp,
                                    "bound": res["bound"], "orbitals": res["orbitals"],
                                    "seeds": fresh, "iterations": args.iterations},
                          f"{path[:-5]}_fresh.json"))
            meta.append(("composition + constraints", job, res, sp))
    scored = map_jobs(_run_job, evals, args.workers)
    rows = _rows(evals, scored, meta)
    summary = _summarise(rows, targets)
    results = {"settings": {k: (portable(v) if isinstance(v, Path) else v)
                            for k, v in vars(args).items()},
               "rows": rows, "summary": summary,
               "wall_time_s": round(time.perf_counter() - t0, 1)}
    _write(out, rows, summary, results, args)
    print(json.dumps({"out": str(out), "summary": summary,
                      "wall_time_s": results["wall_time_s"]}))
    return results


def _rows(evals, scored, meta) -> list[dict]:
    """One row per fresh-seed score; of the fixed side only the best of its re-scored top."""
    from swarm_chem_env.design.swarm import design_swarm

    best_fixed: dict[str, dict] = {}
    rows = []
    for (_, ev, _), sc, (method, job, res, sp) in zip(evals, scored, meta, strict=True):
        syms = design_swarm(ev["target"], sp).symbols
        row = {"target": ev["target"], "method": method,
               "run": job.get("seed", ""), "composition": sp,
               "constraints": setting_text(ev["bound"], ev["orbitals"], syms),
               "exact": sc["exact"],
               "exact_ci95": sc["exact_ci95"], "graded": sc["graded"],
               "graded_ci95": sc["graded_ci95"], "cost_iterations": res["iterations_used"],
               "census": json.dumps(sc["census"])}
        if method == "fixed by hand":
            cur = best_fixed.get(ev["target"])
            if cur is None or (row["exact"], row["graded"]) > (cur["exact"], cur["graded"]):
                best_fixed[ev["target"]] = row
        else:
            rows.append(row)
    return list(best_fixed.values()) + rows


def _summarise(rows, targets) -> dict:
    out = {}
    for t in targets:
        fx = next(r for r in rows if r["target"] == t and r["method"] == "fixed by hand")
        lr = [r for r in rows if r["target"] == t and r["method"] != "fixed by hand"]
        best = max(lr, key=lambda r: (r["exact"], r["graded"]))
        out[t] = {"fixed_exact": fx["exact"], "fixed_ci95": fx["exact_ci95"],
                  "designed_mean_exact": sum(r["exact"] for r in lr) / len(lr),
                  "designed_best_exact": best["exact"], "designed_best_ci95":
                  best["exact_ci95"], "designed_best_composition": best["composition"],
                  "runs_above_fixed": sum(r["exact"] > fx["exact"] for r in lr),
                  "runs": len(lr)}
    return out


def _write(out: Path, rows, summary, results, args) -> None:
    write_csv(out / "table.csv", rows)
    budget = sum(int(x.split("=")[1]) for x in args.fixed.split(","))
    lines = [f"Fresh-seed exact scores ({args.eval_seeds} seeds x {args.iterations} iterations, "
             f"mean ± 95 % CI); robot budget {budget}; the learner's cost includes its "
             f"re-scoring.", "",
             "| target | method | run | composition | constraints | exact | graded | "
             "simulated iterations |", "|---|---|---|---|---|---|---|---:|"]
    for r in rows:
        lines.append(f"| {r['target']} | {r['method']} | {r['run']} | {r['composition']} | "
                     f"`{r['constraints']}` | {r['exact']:.3f} ± {r['exact_ci95']:.3f} | "
                     f"{r['graded']:.3f} ± {r['graded_ci95']:.3f} | "
                     f"{r['cost_iterations']:,} |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
