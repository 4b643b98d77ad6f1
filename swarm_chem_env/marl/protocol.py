"""The MARL results protocol: learned controllers against the paper's, over seeds, resumable.

One :class:`Plan` fixes the runs (configuration × training seeds) and the evaluation; :func:`run`
executes what is missing (each run's folder holds its checkpoint and curve; a folder with them
is never recomputed, so a killed protocol resumes), then evaluates every checkpoint and the
reference controllers on the same fresh seeds and writes the tables and figures:

- ``iqm.md/.csv``: per configuration, the IQM over (training seeds × evaluation episodes) of the
  complete target molecules at 100 / 250 / 500 iterations, with 95 % stratified-bootstrap
  intervals (episodes are the strata: every training seed is scored on the same fresh swarms),
  the share of ``GibbsPolicy``'s IQM, and every run's frame budget (PPO + imitation +
  evaluation frames), beside ``GibbsPolicy``, ``RandomPolicy`` and a still swarm on those swarms;
- ``curves.png``: complete molecules, the paper's metric and the episode return against
  training frames (IQM over seeds with bootstrap bands), Gibbs and random as reference lines;
- ``transfer.md/.csv``: the best permutation-invariant configuration's policies run unchanged on
  the paper's 180-robot presets.

``python benchmarks/marl_protocol.py --out docs/results/marl`` runs it; ``--tiny`` at a smoke
size (CI).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..experiments.curves import curve_figure
from ..experiments.intervals import bootstrap_iqm, iqm, t_interval
from ..experiments.tables import write_table
from .evaluate import checkpoints_for, evaluate, evaluate_policy_net
from .imitation import BCConfig, clone
from .ppo import PPOConfig, train
from .tasks import Task, get_task

__all__ = ["RunSpec", "Plan", "PLANS", "run"]


@dataclass(frozen=True)
class RunSpec:
    """One configuration: a PPO algorithm and encoder (``algorithm="bc"``: imitation only),
    warm-started from the imitation run of the same encoder and seed or not, over ``seeds``."""

    name: str
    algorithm: str
    encoder: str
    seeds: tuple[int, ...]
    warm_start: bool = True


@dataclass(frozen=True)
class Plan:
    """Everything one protocol run needs (see the module docstring)."""

    task: str | Task = "water-mini"
    specs: tuple[RunSpec, ...] = ()
    ppo: PPOConfig = field(default_factory=PPOConfig)
    bc: BCConfig = field(default_factory=BCConfig)
    eval_seeds: int = 16
    transfer: tuple[str, ...] = ("water", "methane")
    transfer_seeds: int = 10
    transfer_steps: int | None = None
    transfer_trained: dict = field(default_factory=lambda: {"methane": "methane-mini"})
    """transfer tasks that also get policies imitated on their own mini task (a water-mini
    policy has never seen carbon)"""
    transfer_policies: int = 3
    """the transfer runs the policies of the first this many training seeds of the best
    permutation-invariant configuration"""


_FULL = (RunSpec("bc-deepsets", "bc", "deepsets", (0, 1, 2, 3, 4)),
         RunSpec("bc-mlp", "bc", "mlp", (0, 1, 2)),
         RunSpec("ippo-mlp", "ippo", "mlp", (0, 1, 2)),
         RunSpec("mappo-mlp", "mappo", "mlp", (0, 1, 2)),
         RunSpec("ippo-deepsets", "ippo", "deepsets", (0, 1, 2, 3, 4)),
         RunSpec("mappo-deepsets", "mappo", "deepsets", (0, 1, 2, 3, 4)))

PLANS = {
    "full": Plan(specs=_FULL, ppo=PPOConfig(total_frames=19_200),
                 bc=BCConfig(num_envs=16, steps=500, epochs=3, dagger_rounds=2)),
    "tiny": Plan(specs=tuple(dataclasses.replace(s, seeds=s.seeds[:2])
                             for s in (_FULL[0], _FULL[4], _FULL[5])),
                 # one PPO rollout per run (200 frames); the transfer runs one training
                 # seed's policies (the 180-robot swarms are most of its cost)
                 ppo=PPOConfig(total_frames=200, num_envs=4, rollout_steps=50,
                               minibatch_frames=100, epochs=1, eval_every=1, eval_seeds=2),
                 bc=BCConfig(num_envs=2, steps=40, epochs=1, dagger_rounds=1, eval_seeds=2),
                 eval_seeds=3, transfer_seeds=2, transfer_steps=30, transfer_policies=1,
                 task=get_task("water-mini").with_options(horizon=60)),
}


def _run_dir(out: Path, spec: RunSpec, seed: int) -> Path:
    return out / "runs" / f"{spec.name}-s{seed}"


def _bc_dir(out: Path, encoder: str, seed: int) -> Path:
    return out / "runs" / f"bc-{encoder}-s{seed}"


def _train_one(plan: Plan, out: Path, spec: RunSpec, seed: int, log) -> Path:
    d = _run_dir(out, spec, seed)
    if (d / "policy.pt").is_file():
        return d
    task = get_task(plan.task)
    if spec.algorithm == "bc":
        clone(dataclasses.replace(plan.bc, task=task, encoder=spec.encoder, seed=seed), d,
              log=lambda s: None)
        return d
    warm = ""
    if spec.warm_start:
        bc = _bc_dir(out, spec.encoder, seed)
        if not (bc / "policy.pt").is_file():
            clone(dataclasses.replace(plan.bc, task=task, encoder=spec.encoder, seed=seed),
                  bc, log=lambda s: None)
        warm = str(bc / "policy.pt")
    cfg = dataclasses.replace(plan.ppo, task=task, algorithm=spec.algorithm,
                              encoder=spec.encoder, seed=seed, warm_start=warm)
    train(cfg, d, log=lambda s: log(f"{spec.name} s{seed}: {s}"))
    return d


def _eval_cached(path: Path, policy, task, n: int, label: str, steps=None) -> dict:
    f = path / "eval.json" if path.suffix != ".json" else path
    if f.is_file():
        res = json.loads(f.read_text())
        if res.get("n_seeds") == n and res.get("steps") == steps:
            return res
    res = evaluate(policy, task, n, steps=steps, label=label)
    res["n_seeds"], res["steps"] = n, steps
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps(res) + "\n")
    return res


def _frames(d: Path) -> dict:
    """The frames a run was charged: PPO's, imitation's, evaluation's."""
    if (d / "curve.json").is_file():
        r = json.loads((d / "curve.json").read_text())
        return {"ppo": r["frames"], "bc": r["bc_frames"], "eval": r["eval_frames"]}
    r = json.loads((d / "result.json").read_text())
    return {"ppo": 0, "bc": r["frames"], "eval": 0}


def _gibbs_iqm(res: dict) -> float:
    """GibbsPolicy's IQM over its evaluation episodes at the horizon (the ratio's reference:
    the same statistic as the learned rows')."""
    return float(iqm(np.asarray([r[-1] for r in res["per_seed"]["complete"]], np.float64)))


def _iqm_row(name, scores_by_point: dict, points, gibbs_ref: float, frames=None) -> dict:
    row = {"controller": name}
    for p in points:
        a = np.asarray(scores_by_point[p], dtype=np.float64)
        # one run (a reference controller): its episodes are the sample, bootstrapped as such
        iv = bootstrap_iqm(a[0] if a.shape[0] == 1 else a)
        row[f"complete@{p}"] = f"{iv.point:.2f} [{iv.low:.2f}, {iv.high:.2f}]"
        if p == points[-1]:
            row["of_gibbs"] = f"{iv.point / gibbs_ref:.3f}"
            row["_iqm"], row["_low"], row["_high"] = iv.point, iv.low, iv.high
    if frames is not None:
        row["frames_per_run"] = frames
    return row


def _per_point(evals: list[dict], key: str = "complete") -> dict:
    pts = evals[0]["points"]
    return {p: [[r[j] for r in e["per_seed"][key]] for e in evals] for j, p in enumerate(pts)}


def _baselines(plan: Plan, out: Path) -> dict[str, dict]:
    task = get_task(plan.task)
    return {name: _eval_cached(out / "baselines" / name, name, task, plan.eval_seeds, name)
            for name in ("gibbs", "random", "still")}


def _results_table(plan: Plan, out: Path, trained: dict[str, list[Path]], base: dict) -> list:
    task = get_task(plan.task)
    pts = list(checkpoints_for(task))
    gibbs_mean = _gibbs_iqm(base["gibbs"])
    rows = []
    for name, res in base.items():
        row = _iqm_row(name, _per_point([res]), pts, gibbs_mean, 0)
        row["seeds"] = "-"
        rows.append(row)
    for spec in plan.specs:
        dirs = trained[spec.name]
        evals = [_eval_cached(d, str(d / "policy.pt"), task, plan.eval_seeds, spec.name)
                 for d in dirs]
        fr = [_frames(d) for d in dirs]
        per_run = int(np.mean([f["ppo"] + f["bc"] + f["eval"] for f in fr]))
        row = _iqm_row(spec.name, _per_point(evals), pts, gibbs_mean, per_run)
        row["seeds"] = len(dirs)
        rows.append(row)
    cols = ["controller", "seeds"] + [f"complete@{p}" for p in pts] + ["of_gibbs",
                                                                        "frames_per_run"]
    write_table(out / "iqm", [{k: v for k, v in r.items() if not k.startswith("_")}
                              for r in rows], cols,
                caption=f"Complete {task.target} on {task.name} ({task.max_target} possible), "
                        f"IQM over training seeds x {plan.eval_seeds} fresh evaluation swarms "
                        "with 95 % stratified-bootstrap intervals; of_gibbs = IQM at the "
                        "horizon / GibbsPolicy's IQM there",
                notes=["frames_per_run: simulated swarm steps charged to one run (PPO "
                       "collection + the imitation rollouts it started from + its "
                       "evaluations); an agent-step is a frame times the robots"])
    return rows


def _curves(plan: Plan, out: Path, trained: dict[str, list[Path]]) -> None:
    task = get_task(plan.task)
    h = checkpoints_for(task)[-1]
    panels: dict[str, dict] = {f"complete {task.target} @{h}": {}, f"paper's molecules @{h}": {},
                               "episode return": {}}
    keys = (f"complete@{h}", f"molecules@{h}", "return")
    xmax = 1
    for spec in plan.specs:
        if spec.algorithm == "bc":
            continue
        for title, k in zip(panels, keys, strict=True):
            runs = []
            for d in trained[spec.name]:
                c = json.loads((d / "curve.json").read_text())["curve"]
                runs.append([(p["frames"], p[k]) for p in c])
                xmax = max(xmax, c[-1]["frames"])
            panels[title][spec.name] = runs
    refs = {title: {} for title in panels}
    for name in ("gibbs", "random"):
        f = out / "baselines" / f"curve-{name}.json"
        if f.is_file():
            summ = json.loads(f.read_text())
        else:  # the reference lines on the curves' own seeds
            summ = evaluate_policy_net(name, task, plan.ppo.eval_seeds)["summary"]
            f.write_text(json.dumps(summ) + "\n")
        for title, k in zip(panels, keys, strict=True):
            refs[title][name] = summ[k]
    grid = np.linspace(0, xmax, 25)
    curve_figure(panels, out / "curves.png", grid, stat="iqm", band="minmax", refs=refs,
                 xlabel="training frames (swarm steps)", ylabel="value (eval swarms' mean)")


def best_deepsets(plan: Plan, rows: list) -> str | None:
    """The permutation-invariant configuration with the highest IQM at the horizon."""
    ds = [r for r in rows if r["controller"] in {s.name for s in plan.specs
                                                   if s.encoder == "deepsets"}]
    return max(ds, key=lambda r: r["_iqm"])["controller"] if ds else None


def _own_task_evals(plan: Plan, out: Path, mini: str, task, d: Path) -> list[dict]:
    """DAgger clones of GibbsPolicy on ``mini`` (training seeds 0..transfer_policies-1), each
    evaluated on the full-size ``task``."""
    evals = []
    for seed in range(plan.transfer_policies):
        run_dir = out / "runs" / f"{mini}-bc-deepsets-s{seed}"
        if not (run_dir / "policy.pt").is_file():
            clone(dataclasses.replace(plan.bc, task=get_task(mini), encoder="deepsets",
                                      seed=seed), run_dir, log=lambda s: None)
        evals.append(_eval_cached(d / f"{run_dir.name}.json", str(run_dir / "policy.pt"),
                                  task, plan.transfer_seeds, run_dir.name,
                                  plan.transfer_steps))
    return evals


def _transfer(plan: Plan, out: Path, trained: dict[str, list[Path]], rows: list) -> None:
    best = best_deepsets(plan, rows)
    if best is None or not plan.transfer:
        return
    table = []
    for tname in plan.transfer:
        task = get_task(tname)
        steps = plan.transfer_steps
        d = out / "transfer" / tname
        ref = {n: _eval_cached(d / f"{n}.json", n, task, plan.transfer_seeds, n, steps)
               for n in ("gibbs", "random")}
        pts = ref["gibbs"]["points"]
        gm = _gibbs_iqm(ref["gibbs"])
        evals = [_eval_cached(d / f"{best}-{p.name}.json", str(p / "policy.pt"), task,
                              plan.transfer_seeds, best, steps)
                 for p in trained[best][:plan.transfer_policies]]
        entries = [("gibbs", [ref["gibbs"]]), ("random", [ref["random"]]),
                   (f"{best} (trained on {get_task(plan.task).name})", evals)]
        own = plan.transfer_trained.get(tname)
        if own:  # imitation on the task's own mini swarm, then the paper's swarm unchanged
            entries.append((f"bc-deepsets (trained on {own})",
                            _own_task_evals(plan, out, own, task, d)))
        for name, res in entries:
            row = {"task": tname, **_iqm_row(name, _per_point(res), pts, gm)}
            table.append({k: v for k, v in row.items() if not k.startswith("_")})
    cols = ["task", "controller"] + [k for k in table[0] if k.startswith("complete@")] + [
        "of_gibbs"]
    write_table(out / "transfer", table, cols,
                caption=f"{best}'s policies of training seeds 0-{plan.transfer_policies - 1} "
                        f"(trained on {get_task(plan.task).name}), run "
                        "unchanged on the paper's presets: complete molecules, IQM over "
                        f"training seeds x {plan.transfer_seeds} fresh swarms, 95 % "
                        "stratified-bootstrap "
                        "intervals; GibbsPolicy with 48 neighbour slots")


def run(plan: Plan, out, log=print) -> list[dict]:
    """Train what is missing, evaluate everything, write the tables and figures (module
    docstring); returns the IQM table's rows."""
    out = Path(out)
    trained: dict[str, list[Path]] = {}
    for spec in plan.specs:
        trained[spec.name] = []
        for seed in spec.seeds:
            trained[spec.name].append(_train_one(plan, out, spec, seed, log))
            log(f"done {spec.name} s{seed}")
    base = _baselines(plan, out)
    rows = _results_table(plan, out, trained, base)
    _curves(plan, out, trained)
    _transfer(plan, out, trained, rows)
    gm = t_interval([r[-1] for r in base["gibbs"]["per_seed"]["complete"]])
    log(f"gibbs complete at the horizon: {gm.point:.2f} ± {gm.half_width:.2f}")
    for r in rows:
        log(json.dumps({k: v for k, v in r.items() if not k.startswith("_")}))
    return rows
