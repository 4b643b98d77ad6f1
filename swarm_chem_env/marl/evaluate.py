"""Any controller on a task, over fresh seeds: molecule-count curves and tables.

A *controller* acts on the batched env's observation rows only:

- ``"gibbs"``: the paper's GRF/Metropolis–Hastings controller
  (:class:`~swarm_chem_env.agents.GibbsPolicy`, one per swarm keyed by the swarm's episode seed,
  reading ``task.gibbs_k`` neighbour slots — the same actions ``swarm_chem_v0`` gets from it);
- ``"random"``: uniform velocities in the action box (seeded);
- ``"still"``: zero velocity commands (the robots stay where they are);
- a checkpoint path (``policy.pt`` of ``train/marl_ppo.py`` or ``train/marl_imitate.py``): the
  learned policy's deterministic action, v_max·tanh(loc).

:func:`rollout` runs B swarms of the task from the given seeds for ``steps`` iterations and
records per step the complete target molecules (the census count), the paper's molecule metric
and the task reward; :func:`evaluate` reduces that to a table at checkpoints (mean with a 95 %
t-interval over the seeds) and a curve. Evaluation seeds come from
:data:`swarm_chem_env.experiments.seeds.MARL_EVAL`, which no training run reaches; the seeds of
the evaluations *during* training (:func:`curve_seeds`) are another block of that range than
the final ones (:func:`final_seeds`).

``python -m swarm_chem_env.marl.evaluate --task water-mini --policy gibbs --seeds 16 --out DIR``
writes ``DIR/curve.csv``, ``DIR/table.md`` / ``.csv`` and ``DIR/curve.png``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..agents import GibbsPolicy
from ..experiments.intervals import t_interval
from ..experiments.seeds import MARL_EVAL, TRAIN_SEED_BASE, check_disjoint
from ..experiments.tables import write_table
from .batch import SwarmBatchEnv
from .tasks import Task, get_task

__all__ = ["rollout", "evaluate", "make_controller", "GibbsController", "final_seeds",
           "curve_seeds", "training_seeds", "checkpoints_for", "evaluate_policy_net", "main"]

#: offset of the seeds used by evaluations during training inside MARL_EVAL (the final
#: evaluations use the range from its start)
CURVE_OFFSET = 50_000_000


def training_seeds(seed: int) -> int:
    """The first episode seed of training run ``seed`` (episodes take the next ones)."""
    first = TRAIN_SEED_BASE * (int(seed) + 1)
    check_disjoint([first, first + TRAIN_SEED_BASE - 1], MARL_EVAL)
    return first


def final_seeds(n: int) -> list[int]:
    """The fresh seeds of final evaluations (the same n swarms for every controller)."""
    return MARL_EVAL.seeds(n)


def curve_seeds(n: int, block: int = 0) -> list[int]:
    """Fresh seeds of the evaluations during training (block ``block``)."""
    return MARL_EVAL.seeds(n, CURVE_OFFSET + int(block) * n)


def checkpoints_for(task: Task) -> tuple[int, ...]:
    """The iterations a table reports: 100, 250, 500 and the horizon (and 2000 on long ones)."""
    pts = [p for p in (100, 250, 500, 1000, 2000) if p < task.horizon]
    return tuple(pts + [task.horizon])


class GibbsController:
    """GibbsPolicy for every swarm of a batched env, keyed by each swarm's episode seed."""

    def __init__(self, env: SwarmBatchEnv):
        self.env = env
        self.ids = np.arange(env.n_agents, dtype=np.int64)
        self.policies = [GibbsPolicy(env.config, seed=int(s)) for s in env.episode_seeds]

    def __call__(self, obs: np.ndarray, t: int) -> np.ndarray:
        return np.stack([p.act(obs[b], self.ids, t) for b, p in enumerate(self.policies)])


class _Random:
    def __init__(self, env: SwarmBatchEnv, seed: int):
        self.rng = np.random.default_rng(seed)
        self.shape, self.v = (env.num_envs, env.n_agents, 2), env.v_max

    def __call__(self, obs, t):
        return self.rng.uniform(-self.v, self.v, size=self.shape)


class _Still:
    def __init__(self, env: SwarmBatchEnv):
        self.zero = np.zeros((env.num_envs, env.n_agents, 2))

    def __call__(self, obs, t):
        return self.zero


class _Net:
    def __init__(self, net, env: SwarmBatchEnv):
        import torch

        self.torch, self.net, self.v = torch, net, env.v_max

    def __call__(self, obs, t):
        with self.torch.no_grad():
            a = self.net.mean_action(self.torch.from_numpy(obs), self.v)
        return a.numpy().astype(np.float64)


def make_controller(policy, env: SwarmBatchEnv, seed: int = 0):
    """``callable(obs (B, n, D), t) -> actions (B, n, 2)`` for ``policy`` (see the module
    docstring), built for ``env`` after its reset."""
    if not isinstance(policy, str):
        return _Net(policy, env)
    if policy == "gibbs":
        return GibbsController(env)
    if policy == "random":
        return _Random(env, seed)
    if policy == "still":
        return _Still(env)
    path = Path(policy)
    if not path.is_file():
        raise ValueError(f"policy: expected 'gibbs', 'random', 'still' or a checkpoint file, "
                         f"found {policy!r} (no such file)")
    from .models import load_policy  # torch only when a checkpoint is evaluated

    net, _ = load_policy(path)
    return _Net(net, env)


def _env_for(policy, task: Task, n: int) -> SwarmBatchEnv:
    if isinstance(policy, str) and policy == "gibbs":
        task = task.with_options(k_neighbours=task.gibbs_k)
    return SwarmBatchEnv(task, n)


def rollout(policy, task, seeds: Sequence[int], steps: int | None = None) -> dict:
    """Run ``policy`` on ``len(seeds)`` swarms of ``task``; per-step arrays (B, steps):
    ``complete``, ``molecules``, ``reward`` (the task reward, robots' mean)."""
    task = get_task(task)
    steps = task.horizon if steps is None else int(steps)
    seeds = [int(s) for s in seeds]
    env = _env_for(policy, task.with_options(horizon=max(steps, 1)), len(seeds))
    obs = env.reset(seeds=seeds)
    act = make_controller(policy, env, seed=seeds[0] if seeds else 0)
    B = env.num_envs
    out = {k: np.zeros((B, steps), dt) for k, dt in
           (("complete", np.int64), ("molecules", np.int64), ("reward", np.float64))}
    for t in range(steps):
        obs, r, _ = env.step(act(obs, t))
        out["complete"][:, t] = env.complete
        out["molecules"][:, t] = env.molecules
        out["reward"][:, t] = r.mean(axis=1)
    out["frames"] = B * steps
    out["seeds"] = seeds
    return out


def _summary(res: dict, points: Sequence[int]) -> dict:
    out = {}
    for p in points:
        out[f"complete@{p}"] = float(res["complete"][:, p - 1].mean())
        out[f"molecules@{p}"] = float(res["molecules"][:, p - 1].mean())
    out["return"] = float(res["reward"].sum(axis=1).mean())
    return out


def evaluate_policy_net(net, task, n: int, seed_block: int = 0) -> dict:
    """A network's (or a named controller's) score on the curve seeds (``seed_block``)."""
    task = get_task(task)
    res = rollout(net, task, curve_seeds(n, seed_block))
    return {"frames": res["frames"], "summary": _summary(res, checkpoints_for(task))}


def evaluate(policy, task, n_seeds: int, out: Path | None = None, label: str | None = None,
             steps: int | None = None) -> dict:
    """Final evaluation of ``policy`` on ``n_seeds`` fresh seeds: the table at
    :func:`checkpoints_for` (mean and 95 % t-interval over seeds), written with the per-step
    mean curve under ``out`` if given. Returns ``{"rows", "per_seed", "curve", "frames"}``."""
    task = get_task(task)
    res = rollout(policy, task, final_seeds(n_seeds), steps)
    horizon = res["complete"].shape[1]
    pts = [p for p in checkpoints_for(task) if p <= horizon] or [horizon]
    if label is None:
        named = isinstance(policy, str) and policy in ("gibbs", "random", "still")
        label = policy if named else (Path(policy).parent.name or Path(policy).stem
                                      if isinstance(policy, str) else "policy")
    rows = []
    for p in pts:
        row = {"controller": label, "iteration": p}
        for key in ("complete", "molecules"):
            iv = t_interval(res[key][:, p - 1])
            row[key] = round(iv.point, 3)
            row[f"{key}_ci95"] = round(iv.half_width, 3)
        rows.append(row)
    result = {"rows": rows, "frames": res["frames"],
              "per_seed": {k: res[k][:, [p - 1 for p in pts]].tolist()
                           for k in ("complete", "molecules")},
              "return": res["reward"].sum(axis=1).tolist(), "points": pts,
              "curve": {k: res[k].mean(axis=0).tolist() for k in ("complete", "molecules")},
              "curve_ci95": {k: _half_widths(res[k]) for k in ("complete", "molecules")}}
    if out is not None:
        _write(Path(out), task, label, result, n_seeds)
    return result


def _half_widths(a: np.ndarray) -> list[float]:
    """Per step, the 95 % t half-width of the mean over the seeds (0 with one seed)."""
    if a.shape[0] < 2:
        return [0.0] * a.shape[1]
    from scipy import stats

    sem = a.std(axis=0, ddof=1) / np.sqrt(a.shape[0])
    return (stats.t.ppf(0.975, a.shape[0] - 1) * sem).tolist()


def _write(out: Path, task: Task, label: str, result: dict, n: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    cols = ["controller", "iteration", "complete", "complete_ci95", "molecules",
            "molecules_ci95"]
    write_table(out / "table", result["rows"], cols,
                caption=f"{label} on {task.name}: complete {task.target} (census) and the "
                        f"paper's molecule metric, mean and 95 % t half-width over {n} fresh "
                        "seeds")
    (out / "result.json").write_text(json.dumps(result) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.3))
    x = np.arange(1, len(result["curve"]["complete"]) + 1)
    for key, name, ls in (("complete", f"complete {task.target}", "-"),
                          ("molecules", "paper's molecules", "--")):
        m, h = np.asarray(result["curve"][key]), np.asarray(result["curve_ci95"][key])
        (line,) = ax.plot(x, m, label=name, ls=ls)
        ax.fill_between(x, m - h, m + h, color=line.get_color(), alpha=0.2)
    ax.axhline(task.max_target, color="0.4", lw=0.8, ls=":", label="most possible")
    ax.set_xlabel("iteration")
    ax.set_ylabel("count (mean, 95 % t band)")
    ax.set_title(f"{label} on {task.name}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "curve.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m swarm_chem_env.marl.evaluate",
        description="Evaluate a controller (gibbs, random, still or a policy checkpoint) on a "
                    "MARL task over fresh seeds: the molecule-count table and curve.")
    p.add_argument("--task", default="water-mini")
    p.add_argument("--policy", default="gibbs",
                   help="gibbs, random, still, or a policy.pt checkpoint")
    p.add_argument("--seeds", type=int, default=16, help="fresh evaluation swarms")
    p.add_argument("--steps", type=int, default=None, help="iterations (default: the horizon)")
    p.add_argument("--out", default=None, help="folder for table.md/.csv, curve.png")
    p.add_argument("--threads", type=int, default=1, help="torch threads (a checkpoint's net)")
    a = p.parse_args(argv)
    if not (isinstance(policy := a.policy, str) and policy in ("gibbs", "random", "still")):
        import torch

        torch.set_num_threads(a.threads)
    res = evaluate(a.policy, a.task, a.seeds, a.out, steps=a.steps)
    for row in res["rows"]:
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
