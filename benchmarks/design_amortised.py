"""Amortised, goal-conditioned design: one learner trained over many targets, proposing settings
for targets it never saw — one-shot, and after a few fine-tuning episodes — against a TPE search
per held-out target.

One swarm (``--species``, default 24 H + 12 O; ``--tiny``: 8 H + 4 O) and a generated target set
(:func:`generate_targets`: formulas HₐOᵦ of 2–5 robots, chains, rings and stars of 3–6 robots,
two-formula mixtures); a seeded, per-kind split holds ``--holdout`` of them out. The
risk-seeking policy-gradient learner (``train/rspg_bond_design.py``) with a tanh-MLP policy over
the env's observation (which carries the target's descriptor: composition, kind, size) is
trained once on the training targets for ``--budget`` episodes (no restarts: a restart would
reset every target's policy), with hindsight relabeling (``--relabel``): every episode's end
state is scored against every training target, tallied and reinforced for each, and kept (the
learner's memory, ``train/outcomes.npz``). Then, per held-out target, with no held-out score
ever seen in training:

* **one-shot**: the goal-conditioned value of the memory — its end states scored against the
  held-out target (:func:`swarm_chem_env.design.learners.rspg.relabeled_classes`) — and the
  best class by the searches' rule (mean graded, then mean exact, then episodes); no
  simulation;
* **one-shot (policy)**: the policy's most likely setting for that target's observation (the
  descriptor alone; no simulation);
* **fine-tuned**: ``--finetune`` episodes on one new swarm: the memory's ``--finetune`` best
  classes for the target (topped up with the policy's most probable ones if it holds fewer),
  their episodes added to the memory's tallies, the best by the same rule;
* **TPE**: ``swarm-chem design search --method tpe`` with ``--tpe-budget`` episodes.

Every proposal is scored on ``--eval-seeds`` fresh seeds (10 000 + k) at ``--eval-iterations``
iterations with 95 % t-intervals; the cost column counts every simulated iteration (training
once for all held-out targets; fine-tuning and TPE per target).

    python benchmarks/design_amortised.py --out docs/results/design_amortised        # full
    python benchmarks/design_amortised.py --tiny --out runs/design_amortised_tiny    # CI

Writes ``table.md``, ``table.csv``, ``results.json`` and the training run (``train/``); the last
stdout line is one JSON object. Resumable: finished jobs (``*.json`` in ``--out``) are read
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

from swarm_chem_env.experiments import (  # noqa: E402
    cached,
    map_jobs,
    portable,
    resolve,
    setting_text,
    write_csv,
)
from swarm_chem_env.experiments.scoring import evaluate_setting  # noqa: E402
from swarm_chem_env.experiments.seeds import FINETUNE_SEED0  # noqa: E402

SPECIES = "hydrogen=24,oxygen=12"
TINY_SPECIES = "hydrogen=8,oxygen=4"  # --tiny's default swarm


def _formula(a: int, b: int) -> str:
    def part(sym, n):
        return "" if n == 0 else sym + ("" if n == 1 else str(n))

    return part("H", a) + part("O", b)


def generate_targets() -> dict[str, list[str]]:
    """The target set, by kind: H₂ and the formulas HₐOᵦ with 2 ≤ a + b ≤ 5, 1 ≤ b ≤ 3 (12),
    the shapes chain and ring of 3–6 robots and star of 4–6 (11), and six 50/50 mixtures of two
    formulas."""
    formulas = ["H2"] + [_formula(n - b, b) for n in range(2, 6) for b in range(1, min(n, 3) + 1)]
    shapes = ([f"chain:{n}" for n in range(3, 7)] + [f"ring:{n}" for n in range(3, 7)]
              + [f"star:{n}" for n in range(4, 7)])
    pairs = [("H2O", "O2"), ("H2O", "H2O2"), ("H2", "O2"), ("HO", "H2O"), ("H2O", "HO2"),
             ("H2O2", "O2")]
    mixtures = [f"{x}:0.5,{y}:0.5" for x, y in pairs]
    return {"formula": formulas, "shape": shapes, "mixture": mixtures}


def split(targets: dict[str, list[str]], holdout: int, seed: int) -> tuple[list, list]:
    """(train, held out): ``holdout`` targets held out, spread over the kinds in proportion
    (at least one of each), by a seeded permutation within each kind."""
    rng = np.random.default_rng(seed)
    total = sum(len(v) for v in targets.values())
    train, held = [], []
    kinds = list(targets)
    quota = {k: max(1, round(holdout * len(targets[k]) / total)) for k in kinds}
    while sum(quota.values()) > holdout:  # rounding: take from the largest kind
        quota[max(kinds, key=lambda k: quota[k])] -= 1
    while sum(quota.values()) < holdout:
        quota[max(kinds, key=lambda k: len(targets[k]) - quota[k])] += 1
    for k in kinds:
        order = rng.permutation(len(targets[k]))
        held += [targets[k][i] for i in order[:quota[k]]]
        train += [targets[k][i] for i in order[quota[k]:]]
    return train, held


def _train(job: dict) -> dict:
    from swarm_chem_env.design.learners.rspg import main as learn

    s = learn(["--targets", ";".join(job["targets"]), "--species", job["species"],
               "--budget", str(job["budget"]), "--iterations", str(job["iterations"]),
               "--hidden", str(job["hidden"]), "--restart-patience", "0",
               "--learning-rate", str(job["lr"]), "--seed", str(job["seed"]),
               "--checkpoints", "", "--out", str(resolve(job["dir"]))]
              + (["--relabel"] if job["relabel"] else [])
              + (["--explore", str(job["explore"])] if job.get("explore") else []))
    return {"episodes": s["episodes"], "iterations_used": s["iterations"],
            "wall_time_s": s["wall_time_s"]}


def _tpe(job: dict) -> dict:
    from swarm_chem_env.design.search import search

    r = search(job["target"], species=job["species"], method="tpe", budget=job["budget"],
               seeds=[job["seed"]], iterations=job["iterations"], workers=1,
               out=resolve(job["dir"]),
               seed=job["seed"], progress=False)
    b = r.best
    return {"bound": list(b.bound), "orbitals": [list(x) for x in b.orbitals],
            "class_id": b.class_id, "iterations_used": r.simulated_iterations}


def _target_obs(target: str, species: str):
    """The observation a learner sees for ``target`` before its decision (no bonds yet)."""
    from swarm_chem_env.design.env import BondDesignEnv

    env = BondDesignEnv(target, species)
    obs, _ = env.reset(seed=0)
    return env, obs


def _amortised(job: dict) -> dict:
    """The trained learner's proposals for one held-out target: its memory's (one-shot), its
    policy's (one-shot (policy)) and after ``finetune`` episodes (fine-tuned)."""
    import torch

    from swarm_chem_env.design.learners.rspg import (
        load_outcomes,
        load_policy,
        relabeled_classes,
    )
    from swarm_chem_env.design.tally import best_classes, ranked_keys, record
    from swarm_chem_env.design.vector import BondDesignVectorEnv

    torch.set_num_threads(1)
    env, obs = _target_obs(job["target"], job["species"])
    spec = job["target_spec"]
    policy = load_policy(resolve(job["policy"]), obs.shape[0], env.S, env.max_bond)
    o = torch.as_tensor(obs[None])
    one = policy.actions(policy.mode(o))[0]
    b, orb = env.canonical(one)
    out = {"policy": {"bound": b.tolist(), "orbitals": orb.tolist(),
                      "class_id": env.class_id(one)}}
    memory = relabeled_classes(load_outcomes(resolve(job["outcomes"])), job["target"], env.symbols,
                               iterations=job["iterations"])
    out["oneshot"] = _proposal(best_classes(memory)[spec])
    n = job["finetune"]
    if n:
        ranked = ranked_keys(memory, spec)
        acts = [_encode(env, memory[k]) for k in ranked[:n]]
        seen = {k[1] for k in ranked[:n]}
        for a in _likeliest_classes(env, policy, o, 2 * n):  # top up a small memory
            if len(acts) == n:
                break
            if env.class_id(a) not in seen:
                seen.add(env.class_id(a))
                acts.append(a)
        vec = BondDesignVectorEnv(len(acts), target=job["target"], species=job["species"],
                                  iterations=job["iterations"])
        vec.reset(seed=[FINETUNE_SEED0 + job["seed"]] * len(acts))
        for r in vec.decide(np.array(acts)):
            record(memory, r[4])
        out["finetuned"] = _proposal(best_classes(memory)[spec])
        out["finetune_iterations"] = len(acts) * job["iterations"]
    return out


def _proposal(best: dict) -> dict:
    return {"bound": best["bound"], "orbitals": best["orbitals"], "class_id": best["class_id"]}


def _encode(env, entry: list) -> np.ndarray:
    """The action of a tally entry's class (its canonical bound and orbitals)."""
    from swarm_chem_env.design.canonical import encode_action

    return encode_action(entry[3], entry[4], env.max_bond)


def _likeliest_classes(env, policy, obs, n: int) -> np.ndarray:
    """The actions of the policy's ``n`` most probable distinct canonical classes for ``obs``
    (the first is the policy's one-shot class)."""
    acts, seen = [], set()
    for a in policy.actions(policy.most_likely(obs, 16 * n)):
        cid = env.class_id(a)
        if cid not in seen:
            seen.add(cid)
            acts.append(a)
        if len(acts) == n:
            break
    return np.array(acts)


def _evaluate(job: dict) -> dict:
    return evaluate_setting(job["target"], job["species"], job["bound"], job["orbitals"],
                            job["n"], job["iterations"])


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--species", default=None,
                    help=f"the swarm (default {SPECIES}; --tiny: {TINY_SPECIES})")
    ap.add_argument("--holdout", type=int, default=10)
    ap.add_argument("--split-seed", type=int, default=0)
    ap.add_argument("--budget", type=int, default=3200, help="training episodes (all targets)")
    ap.add_argument("--hidden", type=int, default=64)
    ap.add_argument("--lr", type=float, default=0.01)
    ap.add_argument("--finetune", type=int, default=8, help="fine-tuning episodes per target")
    ap.add_argument("--tpe-budget", type=int, default=448)
    ap.add_argument("--iterations", type=int, default=1000)
    ap.add_argument("--eval-seeds", type=int, default=20)
    ap.add_argument("--eval-iterations", type=int, default=2000)
    ap.add_argument("--explore", type=float, default=0.0,
                    help="fraction of each training batch drawn uniformly (1: the ablation "
                         "without the policy, a random search's memory relabeled)")
    ap.add_argument("--seed", type=int, default=1, help="the learner's seed")
    ap.add_argument("--tpe-seed", type=int, default=None,
                    help="the TPE searches' seed (default: --seed)")
    ap.add_argument("--tpe-from", type=Path, default=None,
                    help="read the TPE searches from this earlier run's --out (another "
                         "learner seed against the same searches)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tiny", action="store_true",
                    help="CI smoke size: 4 targets, 2 held out, 12 robots, tiny budgets")
    return ap


def _design_jobs(args, train: list, held: list) -> tuple[dict, list[dict]]:
    """The training job and the TPE searches' jobs (their folders repo-relative)."""
    out = args.out
    tjob = {"targets": train, "species": args.species, "budget": args.budget,
            "iterations": args.iterations, "hidden": args.hidden, "lr": args.lr,
            "seed": args.seed, "relabel": True, "dir": portable(out / "train")}
    if args.explore:  # (absent at 0, so that earlier runs' training jobs are read back)
        tjob["explore"] = args.explore
    tpe_root = out if args.tpe_from is None else args.tpe_from
    tpe_seed = args.seed if args.tpe_seed is None else args.tpe_seed
    tpe_jobs = [{"target": t, "species": args.species, "budget": args.tpe_budget,
                 "iterations": args.iterations, "seed": tpe_seed,
                 "dir": portable(tpe_root / "tpe" / _slug(t))} for t in held]
    return tjob, tpe_jobs


def _check_tpe_from(ap, tpe_root: Path, tpe_jobs: list[dict]) -> None:
    """``--tpe-from``: another run's searches, read back, never re-run there."""
    for j in tpe_jobs:
        path = tpe_root / "tpe" / f"{_slug(j['target'])}.json"
        old = json.loads(path.read_text()).get("job") if path.is_file() else None
        if old != j:
            ap.error(f"--tpe-from {tpe_root}: expected a finished TPE search of "
                     f"{j['target']!r} with {j}, found {old}; fix: pass the --out of a run "
                     f"with the same --species, --holdout, --split-seed, --tpe-budget, "
                     f"--iterations and --tpe-seed")


def _proposals(args, held: list, spec: dict, tpe: dict) -> tuple[dict, list]:
    """The learner's proposals per held-out target (:func:`_amortised`) and every
    ``(target, method, proposal)`` to score, TPE's included."""
    out = args.out
    ajobs = [{"target": t, "target_spec": spec[t], "species": args.species,
              "policy": portable(out / "train" / "policy.pt"),
              "outcomes": portable(out / "train" / "outcomes.npz"), "finetune": args.finetune,
              "iterations": args.iterations, "seed": args.seed} for t in held]
    amort = dict(zip(held, [_amortised(j) for j in ajobs], strict=True))
    props = [(t, m, p) for t in held for m, p in (("one-shot", amort[t]["oneshot"]),
                                                   ("one-shot (policy)", amort[t]["policy"]),
                                                   ("fine-tuned", amort[t].get("finetuned")),
                                                   ("TPE", tpe[t])) if p is not None]
    return amort, props


def _score_rows(args, syms, amort: dict, tpe: dict, props: list) -> list[dict]:
    """Every proposal scored on the fresh seeds, one table row each with its cost."""
    ejobs = [{"target": t, "species": args.species, "bound": p["bound"],
              "orbitals": p["orbitals"], "n": args.eval_seeds,
              "iterations": args.eval_iterations} for t, _, p in props]
    evals = map_jobs(_evaluate, ejobs, args.workers)
    rows = []
    for (t, m, p), ev in zip(props, evals, strict=True):
        cost = {"one-shot": 0, "one-shot (policy)": 0,
                "fine-tuned": amort[t].get("finetune_iterations", 0),
                "TPE": tpe[t]["iterations_used"]}[m]
        rows.append({"target": t, "method": m, "setting": _fmt(syms, p), "graded": ev["graded"],
                     "graded_ci95": ev["graded_ci95"], "exact": ev["exact"],
                     "exact_ci95": ev["exact_ci95"], "iterations_per_target": cost})
    return rows


def main(argv=None) -> dict:
    ap = _parser()
    args = ap.parse_args(argv)
    if args.species is None:
        args.species = TINY_SPECIES if args.tiny else SPECIES
    if args.tiny:
        args.budget, args.finetune, args.tpe_budget, args.holdout = 16, 2, 4, 2
        args.iterations, args.eval_seeds, args.eval_iterations, args.hidden = 60, 2, 60, 8
    t0 = time.perf_counter()
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.design.targets import parse_target

    targets = generate_targets()
    if args.tiny:
        targets = {"formula": ["H2O", "HO"], "shape": ["chain:3"], "mixture": [
            "H2O:0.5,O2:0.5"]}
    train, held = split(targets, args.holdout, args.split_seed)
    out = args.out
    (out / "tpe" if args.tpe_from is None else out).mkdir(parents=True, exist_ok=True)
    syms = design_swarm(None, args.species).symbols
    spec = {t: parse_target(t, syms).spec for t in train + held}
    tjob, tpe_jobs = _design_jobs(args, train, held)
    tpe_root = out if args.tpe_from is None else args.tpe_from
    if args.tpe_from is not None:
        _check_tpe_from(ap, tpe_root, tpe_jobs)
    jobs = [("train", tjob)] + [("tpe", j) for j in tpe_jobs]
    done = map_jobs(_run_job, [(kind, j, str(out if kind == "train" else tpe_root))
                               for kind, j in jobs], args.workers)
    trained, tpe = done[0], dict(zip(held, done[1:], strict=True))
    amort, props = _proposals(args, held, spec, tpe)
    rows = _score_rows(args, syms, amort, tpe, props)
    summary = _summarise(rows, held)
    results = {"settings": {k: (portable(v) if isinstance(v, Path) else v)
                            for k, v in vars(args).items()},
               "train_targets": train, "held_out": held, "training": trained,
               "rows": rows, "summary": summary, "wall_time_s": time.perf_counter() - t0}
    _write(out, rows, results, args)
    last = {"held_out": len(held), "train_targets": len(train), "out": str(out), **summary,
            "wall_time_s": round(results["wall_time_s"], 1)}
    print(json.dumps(last))
    return results


def _run_job(item) -> dict:
    kind, job, out = item
    path = Path(out) / ("train.json" if kind == "train" else
                        f"tpe/{_slug(job['target'])}.json")
    return cached(path, job, _train if kind == "train" else _tpe)


def _slug(name: str) -> str:
    return name.replace(":", "").replace(",", "_").replace(".", "")


def _fmt(syms, p) -> str:
    return setting_text(p["bound"], p["orbitals"], syms)


def _summarise(rows: list[dict], held: list[str]) -> dict:
    """Per method, the mean over held-out targets of graded / TPE's graded, and on how many
    targets it is within 0.02 of TPE (or above)."""
    by = {(r["target"], r["method"]): r for r in rows}
    out = {}
    for m in ("one-shot", "one-shot (policy)", "fine-tuned"):
        ratios, equal = [], 0
        for t in held:
            if (t, m) not in by:
                continue
            ref, g = by[(t, "TPE")]["graded"], by[(t, m)]["graded"]
            ratios.append(g / ref if ref > 0 else (1.0 if g >= ref else 0.0))
            equal += g >= ref - 0.02
        if ratios:
            out[m] = {"mean_ratio_to_tpe": float(np.mean(ratios)), "within_0.02_of_tpe": equal,
                      "targets": len(ratios)}
    return out


def _write(out: Path, rows: list[dict], results: dict, args) -> None:
    write_csv(out / "table.csv", rows)
    tr = results["training"]
    lines = [f"Held-out targets on {args.species}: proposals of one learner trained once, with "
             f"hindsight relabeling{f', --explore {args.explore:g}' if args.explore else ''}, on "
             f"{len(results['train_targets'])} other targets ({tr['episodes']} episodes, "
             f"{tr['iterations_used']:,} simulated iterations in all) against a TPE search of "
             f"{args.tpe_budget} episodes per target. Scores on {args.eval_seeds} fresh seeds x "
             f"{args.eval_iterations} iterations, mean ± 95 % t-interval; cost = simulated "
             "iterations spent on that target after training.", "",
             "| target | method | setting | graded | exact | cost per target |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['target']} | {r['method']} | `{r['setting']}` | "
                     f"{r['graded']:.3f} ± {r['graded_ci95']:.3f} | {r['exact']:.3f} ± "
                     f"{r['exact_ci95']:.3f} | {r['iterations_per_target']:,} |")
    lines.append("")
    for m, s in results["summary"].items():
        lines.append(f"- {m}: mean graded / TPE's = {s['mean_ratio_to_tpe']:.3f}; within 0.02 "
                     f"of TPE (or above) on {s['within_0.02_of_tpe']} of {s['targets']}")
    lines.append(f"- training targets: {', '.join(results['train_targets'])}")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(results, indent=1, default=str))


if __name__ == "__main__":
    main()
