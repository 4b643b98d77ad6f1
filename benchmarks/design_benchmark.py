"""The inverse-design benchmark: exhaustive optimum, PPO, random search and TPE on design targets.

For each target (:data:`TARGETS`) every method gets the same budget of simulated iterations
(``--budget`` episodes of ``--iterations`` iterations, one seed each): random search and TPE
(``swarm_chem_env.design.search``) and PPO (``train/ppo_bond_design.py``, one decision per
episode, so its timesteps are episodes). Two-species targets also get the exhaustive optimum
over every canonical class (same iterations per episode, one seed). The constraints each method
ends with (the best class found; PPO: its deterministic proposal) are then scored on fresh
seeds (``--eval-seeds``, ``--eval-iterations``), next to the paper's hand-set constraints where
the paper has them. Then: goal-conditioned PPO trained on a set of targets and evaluated
zero-shot on targets left out, with the number of TPE episodes needed to match its single
proposal; and the polyamine unit at the paper's full size (120 H + 30 N + 30 C).

    python benchmarks/design_benchmark.py --out docs/results/design       # full (~30 min)
    python benchmarks/design_benchmark.py --tiny --out runs/design_tiny   # CI smoke (~15 s)

Writes ``table.md``, ``table.csv``, ``curves.png`` (best graded score so far against simulated
iterations, per target and method), ``goal_conditioned.md`` and ``results.json`` into
``--out``; prints the table; the last line is one JSON object.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env.design.search import search  # noqa: E402
from swarm_chem_env.design.swarm import design_swarm, run_episode  # noqa: E402
from swarm_chem_env.experiments import portable  # noqa: E402
from swarm_chem_env.experiments.design_targets import TARGETS  # noqa: E402
from swarm_chem_env.experiments.seeds import DESIGN_EVAL  # noqa: E402

GOAL_TRAIN = ["H2O", "H2O2", "H2"]
GOAL_TEST = ["HO", "H2O:0.5,H2:0.5"]
GOAL_SPECIES = "hydrogen=24,oxygen=12"
TINY_WATER = "hydrogen=2,oxygen=1"  # --tiny: one molecule's robots
TINY_GOAL_SPECIES = "hydrogen=4,oxygen=2"  # --tiny: the goal-conditioned swarm


def _fmt_setting(config, bound, orbitals) -> str:
    from swarm_chem_env import Constraints

    return Constraints(bound, orbitals).text(config.symbols)


def _evaluate(config, target, bound, orbitals, seeds, iterations) -> dict:
    res = [run_episode(config, target, bound, orbitals, seed=s, iterations=iterations)
           for s in seeds]
    g = [r.graded for r in res]
    e = [r.exact for r in res]
    return {"bound": list(res[0].bound), "orbitals": [list(r) for r in res[0].orbitals],
            "class_id": res[0].class_id, "graded": float(np.mean(g)),
            "graded_sd": float(np.std(g)), "exact": float(np.mean(e)),
            "census": res[0].census}


def _ppo(target, species, budget, iterations, seed, out, n_envs, targets=None) -> dict:
    from swarm_chem_env.design.learners.ppo import main as ppo_main

    argv = ["--species", species, "--total-timesteps", str(budget), "--n-envs", str(n_envs),
            "--seed", str(seed), "--out", str(out), "--iterations", str(iterations),
            "--eval-episodes", "1"]
    argv += ["--targets", ";".join(targets)] if targets else ["--target", target]
    return ppo_main(argv)


def _ppo_curve(out: Path) -> list[tuple[int, float]]:
    rows = list(csv.DictReader(open(out / "progress.csv")))
    return [(int(r["iterations"]), float(r["best_graded"])) for r in rows]


def _tpe_episodes_to_match(history, iterations, value) -> int | None:
    for used, best in history:
        if best >= value - 1e-12:
            return int(used)
    return None


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--budget", type=int, default=448,
                    help="episodes per method (PPO rounds up to whole rollouts of 32 x 2 envs)")
    ap.add_argument("--iterations", type=int, default=1000)
    ap.add_argument("--eval-seeds", type=int, default=4)
    ap.add_argument("--eval-iterations", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--goal-budget", type=int, default=1216)
    ap.add_argument("--tiny", action="store_true", help="CI smoke: small budgets, 2 targets")
    ap.add_argument("--skip-full-size", action="store_true")
    ap.add_argument("--replot", action="store_true",
                    help="only redraw curves.png from the histories stored under --out/runs")
    return ap


def _search_methods(target, species, S, tdir, args) -> tuple[list, dict]:
    """Run every searcher on one target: ([(method, bound, orbitals, episodes, iterations)],
    {method: best-so-far curve})."""
    common = dict(species=species, seeds=[args.seed], iterations=args.iterations,
                  workers=args.workers, progress=False)
    methods, curves = [], {}
    if S == 2:
        ex = search(target, method="exhaustive", out=tdir / "exhaustive", **common)
        methods.append(("exhaustive optimum", ex.best_bound, ex.best_orbitals, ex.episodes,
                        ex.simulated_iterations))
        curves["exhaustive"] = [(u * args.iterations, b) for u, b in ex.history]
    for method in ("random", "tpe"):
        r = search(target, method=method, budget=args.budget, out=tdir / method,
                   seed=args.seed, **common)
        methods.append((method, r.best_bound, r.best_orbitals, r.episodes,
                        r.simulated_iterations))
        curves[method] = [(u * args.iterations, b) for u, b in r.history]
    summary = _ppo(target, species, args.budget, args.iterations, args.seed,
                   tdir / "ppo", args.workers)
    fp = summary["final_policy"]
    methods.append(("PPO", fp["bound"], fp["orbitals"], summary["episodes"],
                    summary["iterations"]))
    curves["PPO"] = _ppo_curve(tdir / "ppo")
    return methods, curves


def _one_target(name, target, species, paper, args, eval_seeds, rows) -> tuple[dict, dict]:
    """Search and evaluate one target; appends its table rows to ``rows``; returns (its
    results entry, its curves)."""
    cfg = design_swarm(target, species)
    tdir = args.out / "runs" / name.replace(" ", "_").replace(":", "")
    entry = {"target": target, "species": species, "methods": {}}
    methods, curves = _search_methods(target, species, cfg.n_species, tdir, args)
    if paper is not None:
        methods.append(("paper", paper[0], paper[1], 0, 0))
    for method, bound, orb, eps, its in methods:
        ev = _evaluate(cfg, target, bound, orb, eval_seeds, args.eval_iterations)
        entry["methods"][method] = {**ev, "episodes": eps, "iterations": its}
        rows.append({"target": name, "swarm": species, "method": method,
                     "search episodes": eps, "search iterations": its,
                     "constraints": _fmt_setting(cfg, ev["bound"], ev["orbitals"]),
                     "graded": ev["graded"], "exact": ev["exact"],
                     "census": ", ".join(f"{k}×{v}" for k, v in ev["census"].items())})
        print(f"{name:18s} {method:18s} episodes {eps:5d}  graded {ev['graded']:.3f}  "
              f"exact {ev['exact']:.3f}  {rows[-1]['constraints']}", flush=True)
    return entry, curves


def _goal_conditioned(args) -> dict:
    """Goal-conditioned PPO: train on GOAL_TRAIN, evaluate zero-shot on GOAL_TEST (and how
    many TPE episodes match the policy there)."""
    gdir = args.out / "runs" / "goal_conditioned"
    species = GOAL_SPECIES if not args.tiny else TINY_GOAL_SPECIES
    summary = _ppo(None, species, args.goal_budget, args.iterations, args.seed, gdir,
                   args.workers, targets=GOAL_TRAIN)
    from swarm_chem_env.design.learners.evaluate import main as eval_main

    goal = {"trained_on": GOAL_TRAIN, "species": species, "timesteps": summary["episodes"],
            "zero_shot": {}}
    cfg = design_swarm(GOAL_TEST[0], species)
    for t in GOAL_TEST:
        ev = eval_main(["--model", str(gdir / "model.zip"), "--target", t, "--species", species,
                        "--episodes", str(args.eval_seeds), "--deterministic",
                        "--iterations", str(args.eval_iterations)])
        c = ev["constraints"]
        tpe = search(t, species=species, method="tpe", budget=args.budget,
                     seeds=[args.seed], iterations=args.iterations, workers=args.workers,
                     out=gdir / ("tpe_" + t.replace(":", "_").replace(",", "_")),
                     seed=args.seed, progress=False)
        policy_score = _evaluate(cfg, t, c["bound"], c["orbitals"], [args.seed],
                                 args.iterations)["graded"]
        need = _tpe_episodes_to_match(tpe.history, args.iterations, policy_score)
        goal["zero_shot"][t] = {"policy": _fmt_setting(cfg, c["bound"], c["orbitals"]),
                                "policy_graded": ev["mean_graded"],
                                "policy_exact": ev["mean_exact"],
                                "tpe_best_graded": tpe.best_score,
                                "tpe_episodes_to_match": need, "tpe_budget": args.budget}
        print(f"zero-shot {t}: policy graded {ev['mean_graded']:.3f}; TPE needs {need} episodes "
              f"to match (budget {args.budget}, best {tpe.best_score:.3f})", flush=True)
    return goal


def _polyamine_full_size(methods: dict, eval_seeds) -> dict:
    """The polyamine unit at the paper's full size: the best found vs the paper's
    constraints."""
    full = "hydrogen=120,nitrogen=30,carbon=30"
    cfg_full = design_swarm("C2H8N2", full)
    best = max(((m, v) for m, v in methods.items() if m != "paper"),
               key=lambda mv: mv[1]["graded"])
    fs = {}
    for label, v in (("paper", methods["paper"]), (f"best ({best[0]})", best[1])):
        ev = _evaluate(cfg_full, "C2H8N2", v["bound"], v["orbitals"], eval_seeds, 20000)
        fs[label] = {**ev, "units": ev["exact"] * cfg_full.n_robots / 12}
        print(f"full size {label}: {fs[label]['units']:.2f} of 15 units "
              f"(graded {ev['graded']:.3f})", flush=True)
    return fs


def main(argv=None) -> dict:
    args = _parser().parse_args(argv)
    if args.replot:
        return _replot(args.out, args.iterations)
    targets = TARGETS
    if args.tiny:
        # water on 3 robots: the exhaustive search is most of the tiny run's cost, and it
        # has 260 classes there (1 360 on 8 H + 4 O)
        args.budget, args.iterations, args.eval_seeds, args.eval_iterations = 32, 40, 1, 150
        args.goal_budget, args.workers = 64, 1
        args.skip_full_size = True
        targets = [("H2O", "H2O", TINY_WATER, TARGETS[0][3]),
                   ("C2H8N2", "C2H8N2", "hydrogen=8,nitrogen=2,carbon=2", TARGETS[4][3])]
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    eval_seeds = DESIGN_EVAL.seeds(args.eval_seeds)
    t_all = time.perf_counter()
    rows, curves, results = [], {}, {"targets": {}}
    for name, target, species, paper in targets:
        results["targets"][name], curves[name] = _one_target(name, target, species, paper, args,
                                                             eval_seeds, rows)
    results["goal_conditioned"] = _goal_conditioned(args)
    if not args.skip_full_size and "C2H8N2" in results["targets"]:
        results["polyamine_full_size"] = _polyamine_full_size(
            results["targets"]["C2H8N2"]["methods"], eval_seeds)
    results["wall_time_s"] = time.perf_counter() - t_all
    results["settings"] = {k: (portable(v) if isinstance(v, Path) else v)
                           for k, v in vars(args).items()}
    _write(out, rows, curves, results)
    last = {"targets": len(targets), "rows": len(rows), "out": str(out),
            "wall_time_s": round(results["wall_time_s"], 1)}
    print(json.dumps(last))
    return results


def _replot(out: Path, iterations: int) -> dict:
    """curves.png again from the stored search histories and PPO progress files."""
    results = json.loads((out / "results.json").read_text())
    curves = {}
    for name in results["targets"]:
        tdir = out / "runs" / name.replace(" ", "_").replace(":", "")
        cs = {}
        for method in ("exhaustive", "random", "tpe"):
            f = tdir / method / "history.csv"
            if f.is_file():
                cs[method] = [(int(r["episode"]) * iterations, float(r["best_score"]))
                              for r in csv.DictReader(open(f))]
        if (tdir / "ppo" / "progress.csv").is_file():
            cs["PPO"] = _ppo_curve(tdir / "ppo")
        curves[name] = cs
    _plot(out, curves)
    return results


def _write(out: Path, rows, curves, results) -> None:
    cols = ["target", "swarm", "method", "search episodes", "search iterations", "constraints",
            "graded", "exact", "census"]
    with open(out / "table.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        vals = [f"{r[c]:.3f}" if isinstance(r[c], float) else str(r[c]) for c in cols]
        lines.append("| " + " | ".join(vals) + " |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    g = results["goal_conditioned"]
    gl = [f"Trained on {', '.join(g['trained_on'])} ({g['species']}, {g['timesteps']} episodes); "
          "zero-shot on targets left out:", "",
          "| target | policy's proposal | graded | exact | TPE best (budget) | TPE episodes to "
          "match |", "|---|---|---|---|---|---|"]
    for t, z in g["zero_shot"].items():
        gl.append(f"| {t} | {z['policy']} | {z['policy_graded']:.3f} | {z['policy_exact']:.3f} "
                  f"| {z['tpe_best_graded']:.3f} ({z['tpe_budget']}) | "
                  f"{z['tpe_episodes_to_match']} |")
    (out / "goal_conditioned.md").write_text("\n".join(gl) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1, default=str))
    _plot(out, curves)


def _plot(out: Path, curves) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(curves)
    cols_n = min(3, n)
    fig, axes = plt.subplots(math.ceil(n / cols_n), cols_n, figsize=(4.2 * cols_n,
                                                                      3.2 * math.ceil(n / cols_n)),
                             squeeze=False)
    colors = {"exhaustive": "C0", "random": "C1", "tpe": "C2", "PPO": "C3"}
    for ax, (name, cs) in zip(axes.ravel(), curves.items(), strict=False):
        for method, pts in cs.items():
            if pts:
                x, y = zip(*pts, strict=True)
                ax.step(np.array(x) / 1e6, y, where="post", label=method,
                        color=colors.get(method))
        ax.legend(fontsize=7, loc="lower right")
        ax.set_title(name)
        ax.set_xlabel("simulated iterations (millions)")
        ax.set_ylabel("best graded score (search)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(out / "curves.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
