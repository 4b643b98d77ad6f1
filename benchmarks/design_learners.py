"""Learners against searches at equal simulated cost, over several seeds, scored on fresh seeds.

For every target of :data:`design_benchmark.TARGETS` and every method — random search, TPE
(``swarm_chem_env.design.search``) and the risk-seeking policy-gradient learner
(``train/rspg_bond_design.py``) — ``--seeds`` independent runs of ``--budget`` episodes of
``--iterations`` iterations each (every episode simulated and charged; the searches' free
re-tellings of classes they already evaluated are theirs to keep). Each run's proposal (its
best class) is then scored on ``--eval-seeds`` fresh seeds (10 000 + k, never used in a run) at
``--eval-iterations`` iterations, with a 95 % t-interval; so is the proposal each run had after
``--early`` episodes (a prefix of the same run: a quarter of the budget by default).

``--rspg-iterations N`` gives the learners shorter (or longer) episodes at the same simulated
cost: a learner run gets ``budget × iterations / N`` episodes of N iterations, and its early
proposal is the one it had after the same simulated iterations as the searches' early one
(``early × iterations / N`` episodes). Every method is still charged for every iteration; the
fresh-seed scoring is the same for all.

    python benchmarks/design_learners.py --out docs/results/design_learners      # full
    python benchmarks/design_learners.py --tiny --out runs/design_learners_tiny  # CI smoke

Writes ``table.md`` (per target and method: the fresh-seed graded and exact scores of the
proposals, mean over runs with the range, at the full and the early budget), ``table.csv``
(one row per run), ``curves.png`` (best training score so far against simulated iterations:
mean over runs with a min–max band, one panel per target) and ``results.json``; the last
stdout line is one JSON object.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env.experiments import (  # noqa: E402
    curve_figure,
    map_jobs,
    portable,
    resolve,
    setting_text,
    write_csv,
)
from swarm_chem_env.experiments.design_targets import TARGETS  # noqa: E402
from swarm_chem_env.experiments.scoring import evaluate_setting  # noqa: E402

METHODS = ("random", "tpe", "rspg", "marl")
COLORS = {"random": "C1", "tpe": "C2", "rspg": "C3", "marl": "C4"}
LABELS = {"random": "random", "tpe": "TPE", "rspg": "RSPG (RL)",
          "marl": "per-species RSPG (MARL)", "paper": "paper"}


def _slug(name: str) -> str:
    return name.replace(" ", "_").replace(":", "").replace("+", "_")


def _run(job: dict) -> dict:
    """One (target, method, seed) run: its curve and its proposals (full and early). A run
    whose ``run.json`` (same job) is already in its folder is read back, not repeated."""
    d = resolve(job["dir"])
    done = d / "run.json"
    if done.is_file():
        old = json.loads(done.read_text())
        if {k: old.get(k) for k in job} == job:
            return old
    res = _run_fresh(job, d)
    done.write_text(json.dumps(res))
    return res


def _run_fresh(job: dict, d: Path) -> dict:
    from swarm_chem_env.design.search import search

    if job["method"] in ("rspg", "marl"):
        if job["method"] == "rspg":
            from swarm_chem_env.design.learners.rspg import main as learn
        else:
            from swarm_chem_env.design.learners.per_species import main as learn

        s = learn(["--target", job["target"], "--species", job["species"],
                  "--budget", str(job["budget"]), "--iterations", str(job["iterations"]),
                  "--seed", str(job["seed"]), "--checkpoints", str(job["early"]),
                  "--out", str(d), *job.get("extra", [])])
        rows = list(csv.DictReader(open(d / "progress.csv")))
        curve = [(int(r["iterations"]), float(r["best_graded"])) for r in rows]
        early = s["checkpoints"].get(str(job["early"]), {}).get(s["target"])
        return {**job, "curve": curve, "iterations_used": s["iterations"],
                "episodes": s["episodes"], "full": s["proposal"], "early_prop": early}
    r = search(job["target"], species=job["species"], method=job["method"],
               budget=job["budget"], seeds=[job["seed"]], iterations=job["iterations"],
               workers=1, out=d, seed=job["seed"], progress=False)
    curve = [(u * job["iterations"], b) for u, b in r.history]
    first = r.evaluations[:job["early"]]  # one seed per class: one episode each
    e = min(first, key=lambda ev: ev.sort_key) if first else None

    def prop(ev):
        return {"bound": list(ev.bound), "orbitals": [list(x) for x in ev.orbitals],
                "class_id": ev.class_id, "graded": ev.graded, "exact": ev.exact}

    return {**job, "curve": curve, "iterations_used": r.simulated_iterations,
            "episodes": r.episodes, "full": prop(r.best), "early_prop": prop(e) if e else None}


def _evaluate(job: dict) -> dict:
    sc = evaluate_setting(job["target"], job["species"], job["bound"], job["orbitals"],
                          job["n"], job["iterations"])
    return {**job, "graded": sc["graded"], "graded_ci": sc["graded_ci95"],
            "exact": sc["exact"], "exact_ci": sc["exact_ci95"], "census": sc["census"]}


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--budget", type=int, default=448, help="episodes per run")
    ap.add_argument("--early", type=int, default=None, help="default: budget // 4")
    ap.add_argument("--iterations", type=int, default=1000)
    ap.add_argument("--seeds", type=int, default=3, help="runs per method and target")
    ap.add_argument("--seeds-per-target", default="",
                    help="exceptions to --seeds, e.g. 'CH4=5,C2H8N2=5'")
    ap.add_argument("--eval-seeds", type=int, default=20)
    ap.add_argument("--eval-iterations", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--targets", default=None, help="comma-separated target names (default all)")
    ap.add_argument("--custom", default=None,
                    help="targets instead of the benchmark's: 'TARGET|SPECIES;...', e.g. "
                         "'NH3|hydrogen=24,nitrogen=8;C2H6|hydrogen=24,carbon=8' (no "
                         "hand-set rules to compare with)")
    ap.add_argument("--methods", default="random,tpe,rspg")
    ap.add_argument("--marl-targets", default="C2H8N2,H2O+CH4 mixture",
                    help="targets that also get the per-species learners (marl)")
    ap.add_argument("--rspg-iterations", type=int, default=None,
                    help="episode length of the learners (rspg, marl), their budget in "
                         "episodes scaled to the same simulated iterations (default: "
                         "--iterations)")
    ap.add_argument("--baseline", default=None,
                    help="an earlier design_learners.py output folder: the rows and curves of "
                         "its methods not run here are added to the table and the figure (the "
                         "same protocol is checked)")
    ap.add_argument("--rspg-args", default="",
                    help="extra options for train/rspg_bond_design.py, e.g. '--rescore 4'")
    ap.add_argument("--tiny", action="store_true", help="CI smoke: small swarms and budgets")
    return ap


def _targets(args, ap) -> list:
    """The targets to run (``--tiny`` shrinks the sizes of ``args`` too)."""
    targets = TARGETS
    if args.tiny:
        args.budget, args.iterations, args.seeds = 16, 60, 1
        args.eval_seeds, args.eval_iterations, args.workers = 2, 100, 1
        targets = [("H2O", "H2O", "hydrogen=8,oxygen=4", TARGETS[0][3]),
                   ("C2H8N2", "C2H8N2", "hydrogen=8,nitrogen=2,carbon=2", TARGETS[4][3])]
    if args.custom:
        targets = []
        for item in (x.strip() for x in args.custom.split(";")):
            target, _, species = item.partition("|")
            if not (target.strip() and species.strip()):
                ap.error(f"--custom: expected 'TARGET|SPECIES;...' (e.g. 'NH3|hydrogen=24,"
                         f"nitrogen=8'), found {item!r}")
            targets.append((target.strip(), target.strip(), species.strip(), None))
    if args.targets:
        keep = {t.strip() for t in args.targets.split(",")}
        unknown = keep - {t[0] for t in targets}
        if unknown:
            ap.error(f"--targets: unknown {sorted(unknown)}; expected some of "
                     f"{[t[0] for t in targets]}")
        targets = [t for t in targets if t[0] in keep]
    return targets


def _learner_budget(args, early: int) -> tuple[int, int, int]:
    """The learners' (episodes, iterations per episode, early episodes): with
    ``--rspg-iterations N`` the searches' simulated iterations in episodes of N."""
    n = args.rspg_iterations or args.iterations
    return args.budget * args.iterations // n, n, early * args.iterations // n


def _jobs(args, targets, methods, marl, early, n_seeds) -> list[dict]:
    """One training job per (target, method, seed); the learners' at the same simulated
    iterations as the searches' (:func:`_learner_budget`)."""
    out = args.out
    lb = _learner_budget(args, early)

    def sizes(m):
        if m in ("rspg", "marl"):
            return dict(zip(("budget", "iterations", "early"), lb, strict=True))
        return {"budget": args.budget, "iterations": args.iterations, "early": early}

    return [{"name": name, "target": t, "species": sp, "method": m, "seed": s, **sizes(m),
             "dir": portable(out / "runs" / _slug(name) / f"{m}_seed{s}")}
            | ({"extra": args.rspg_args.split()} if m == "rspg" and args.rspg_args else {})
            for name, t, sp, _ in targets for m in methods + (["marl"] if name in marl else [])
            for s in range(1, (n_seeds[name] if m != "marl" else args.seeds) + 1)]


def _evaluations(runs, targets, args) -> dict[tuple[str, str], dict]:
    """Fresh-seed evaluations, one per distinct (target, constraints), of every run's
    proposals and of the paper's setting."""
    evals: dict[tuple[str, str], dict] = {}
    want = []
    for name, t, sp, paper in targets:
        props = [r[k] for r in runs if r["name"] == name for k in ("full", "early_prop")
                 if r[k]]
        if paper is not None:
            props.append({"bound": paper[0], "orbitals": paper[1], "class_id": "paper"})
        for p in props:
            key = (name, json.dumps([p["bound"], p["orbitals"]]))
            if key not in evals:
                evals[key] = {}
                want.append({"name": name, "target": t, "species": sp, "bound": p["bound"],
                             "orbitals": p["orbitals"], "n": args.eval_seeds,
                             "iterations": args.eval_iterations, "key": key[1]})
    # evaluations are deterministic: the ones an earlier run of this folder made are read back
    store = Path(args.out) / "runs" / "evaluations.jsonl"
    known = {}
    if store.is_file():
        for line in store.read_text().splitlines():
            e = json.loads(line)
            known[json.dumps({k: e[k] for k in want[0]} if want else {})] = e
    todo = [j for j in want if json.dumps(j) not in known]
    fresh = map_jobs(_evaluate, todo, args.workers)
    if fresh:
        store.parent.mkdir(parents=True, exist_ok=True)
        with open(store, "a") as fh:
            fh.writelines(json.dumps(e) + "\n" for e in fresh)
    for e in fresh + [known[json.dumps(j)] for j in want if json.dumps(j) in known]:
        evals[(e["name"], e["key"])] = e
    return evals


def _rows(runs, evals, early) -> list[dict]:
    """One table row per run and stage (full budget, early) with its evaluation."""
    rows = []
    for r in runs:
        for stage, k in (("full", "full"), ("early", "early_prop")):
            p = r[k]
            if not p:
                continue
            e = evals[(r["name"], json.dumps([p["bound"], p["orbitals"]]))]
            rows.append({"target": r["name"], "method": r["method"], "seed": r["seed"],
                         "stage": stage,
                         "episodes": r["budget"] if stage == "full" else r["early"],
                         "iterations_per_episode": r["iterations"],
                         "constraints": _fmt(r["target"], r["species"], p),
                         "train_graded": p["graded"], "graded": e["graded"],
                         "graded_ci95": e["graded_ci"], "exact": e["exact"],
                         "exact_ci95": e["exact_ci"],
                         "census": ", ".join(f"{f}×{c}" for f, c in e["census"].items())})
    return rows


def main(argv=None) -> dict:
    ap = _parser()
    args = ap.parse_args(argv)
    targets = _targets(args, ap)
    methods = [m.strip() for m in args.methods.split(",")]
    if set(methods) - set(METHODS):
        ap.error(f"--methods: expected some of {list(METHODS)}, found {methods}")
    marl = {t.strip() for t in args.marl_targets.split(",") if t.strip()}
    if "marl" in methods:
        marl = set()
    early = args.early if args.early is not None else max(1, args.budget // 4)
    n = args.rspg_iterations
    if n is not None and (n < 1 or (args.budget * args.iterations) % n
                          or (early * args.iterations) % n):
        ap.error(f"--rspg-iterations: expected a positive divisor of the budget's and the "
                 f"early stage's iterations ({args.budget} x {args.iterations} and {early} x "
                 f"{args.iterations}), found {n}")
    base = _load_baseline(args, ap, early)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        per = {k.strip(): int(v) for k, v in (x.split("=") for x in
                                               args.seeds_per_target.split(",") if x.strip())}
    except ValueError:
        ap.error(f"--seeds-per-target: expected NAME=INT,..., found {args.seeds_per_target!r}")
    n_seeds = {name: per.get(name, args.seeds) for name, *_ in targets}
    runs = map_jobs(_run, _jobs(args, targets, methods, marl, early, n_seeds), args.workers)
    for r in runs:
        print(f"{r['name']:16s} {r['method']:7s} seed {r['seed']}  train best "
              f"{r['full']['graded']:.3f}  ({r['episodes']} episodes)", flush=True)
    evals = _evaluations(runs, targets, args)
    rows = _rows(runs, evals, early)
    paper_rows = {}
    for name, _, _, paper in targets:
        if paper is not None:
            e = evals[(name, json.dumps([paper[0], paper[1]]))]
            paper_rows[name] = {"graded": e["graded"], "graded_ci95": e["graded_ci"],
                                "exact": e["exact"], "exact_ci95": e["exact_ci"]}
    results = {"settings": {k: (portable(v) if isinstance(v, Path) else v)
                            for k, v in vars(args).items()} | {"early": early},
               "rows": rows, "paper": paper_rows, "n_seeds": n_seeds,
               "curves": {f"{r['name']}|{r['method']}|{r['seed']}": r["curve"] for r in runs},
               "wall_time_s": time.perf_counter() - t0}
    names = [t[0] for t in targets]
    if base is not None:
        _with_baseline(results, base, names, methods)
    _write(out, results["rows"], paper_rows, results, names,
           [m for m in METHODS if any(r["method"] == m for r in results["rows"])], args, early)
    last = {"targets": len(targets), "runs": len(runs), "out": str(out),
            "wall_time_s": round(results["wall_time_s"], 1)}
    print(json.dumps(last))
    return results


def _load_baseline(args, ap, early: int) -> dict | None:
    """``--baseline``'s results, checked (before anything runs) to share this run's protocol:
    the budget in simulated iterations, the early stage's, the fresh seeds."""
    if not args.baseline:
        return None
    path = Path(args.baseline) / "results.json"
    if not path.is_file():
        ap.error(f"--baseline: expected a design_learners.py output folder with results.json, "
                 f"found {args.baseline!r}")
    base = json.loads(path.read_text())
    b = base["settings"]
    mine = (args.budget * args.iterations, early * args.iterations, args.eval_seeds,
            args.eval_iterations)
    theirs = (b["budget"] * b["iterations"], b["early"] * b["iterations"], b["eval_seeds"],
              b["eval_iterations"])
    if mine != theirs:
        ap.error(f"--baseline: expected the same protocol (simulated iterations of the budget "
                 f"and of the early stage, fresh seeds, their iterations) {mine}, found "
                 f"{theirs} in {path}")
    return base


def _with_baseline(results: dict, base: dict, names: list, methods: list) -> None:
    """Add to ``results`` the rows and curves of the methods run in the baseline (an earlier
    ``design_learners.py`` output, :func:`_load_baseline`) and not here, on this run's
    targets."""
    b = base["settings"]
    keep = [m for m in METHODS if m not in methods]
    rows = [{"iterations_per_episode": b["iterations"], **r} for r in base["rows"]
            if r["method"] in keep and r["target"] in names]
    results["rows"] = results["rows"] + rows
    results["curves"].update({k: v for k, v in base["curves"].items()
                              if k.split("|")[1] in keep and k.split("|")[0] in names})
    results["baseline"] = {"from": b["out"], "methods": [m for m in keep if any(
        r["method"] == m for r in rows)]}


def _fmt(target, species, p) -> str:
    from swarm_chem_env.design.swarm import design_swarm

    return setting_text(p["bound"], p["orbitals"], design_swarm(target, species).symbols)


def _write(out, rows, paper_rows, results, names, methods, args, early) -> None:
    write_csv(out / "table.csv", rows, list(rows[0]) if rows else [])
    head = (f"Fresh-seed scores ({args.eval_seeds} seeds x {args.eval_iterations} iterations) "
            f"of each run's proposal; mean over the runs per method (runs: "
            f"{', '.join(f'{k} {v}' for k, v in results['n_seeds'].items())}) [min, max]; "
            f"budget {args.budget} episodes x {args.iterations} iterations, early = after "
            f"{early} episodes.")
    if results.get("baseline"):
        head += (f" The {', '.join(LABELS[m] for m in results['baseline']['methods'])} rows "
                 f"and curves are those of `{results['baseline']['from']}` (the same protocol "
                 f"and fresh seeds).")
    if args.rspg_iterations and args.rspg_iterations != args.iterations:
        lb = _learner_budget(args, early)
        head += (f" The learners spend the same simulated iterations in episodes of "
                 f"{lb[1]} iterations: {lb[0]} episodes, early = after {lb[2]}.")
    lines = [head, "", "| target | method | graded @ full | exact @ full | graded @ early | "
             "exact @ early |", "|---|---|---|---|---|---|"]

    def cell(vals):
        if not vals:
            return "-"
        return f"{np.mean(vals):.3f} [{min(vals):.3f}, {max(vals):.3f}]"

    for name in names:
        for m in methods:
            sel = {st: [r for r in rows if r["target"] == name and r["method"] == m
                        and r["stage"] == st] for st in ("full", "early")}
            if not sel["full"]:
                continue
            lines.append(f"| {name} | {LABELS[m]} | "
                         + " | ".join(cell([r[k] for r in sel[st]])
                                      for st in ("full", "early") for k in ("graded", "exact"))
                         + " |")
        if name in paper_rows:
            p = paper_rows[name]
            lines.append(f"| {name} | paper (hand-set) | {p['graded']:.3f} ± "
                         f"{p['graded_ci95']:.3f} | {p['exact']:.3f} ± {p['exact_ci95']:.3f} "
                         "| | |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1, default=str))
    _plot(out, results["curves"], names, methods, args)


def _plot(out, curves, names, methods, args) -> None:
    """``curves.png``: per target, each method's best training score so far against simulated
    iterations, mean over runs with a min-max band."""
    panels = {}
    for name in names:
        panels[name] = {}
        for m in methods:
            runs = [pts for key, pts in curves.items()
                    if key.split("|")[:2] == [name, m] and pts]
            if runs:
                panels[name][LABELS[m]] = runs
    curve_figure(panels, out / "curves.png", np.linspace(0, args.budget * args.iterations, 200),
                 stat="mean", band="minmax", xlabel="simulated iterations (millions)",
                 ylabel="best graded so far (training)", xscale=1e6, ylim=(-0.02, 1.02),
                 colors={LABELS[k]: c for k, c in COLORS.items()})


if __name__ == "__main__":
    main()
