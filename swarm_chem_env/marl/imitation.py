"""Behaviour cloning (and DAgger) of the paper's controller: a baseline and a PPO warm start.

``GibbsPolicy`` acts on rows with ``task.gibbs_k`` (48) neighbour slots; a learned policy reads
``task.k_neighbours`` (8). Slots are nearest first, so the K = 8 row is the first
23 + 11·8 entries of the K = 48 row: one rollout of the batched env at K = 48 gives both the
expert's action and the learner's input. The network's mean action v_max·tanh(loc) is fitted to
the expert's velocity by mean squared error (Adam, minibatches); the log-std parameter is left
for PPO. With ``dagger_rounds`` > 0 (DAgger, Ross, Gordon & Bagnell 2011) the fitted network then
drives fresh training swarms, GibbsPolicy labels every state it visits, the labels join the
data set and the network is fitted again — the states a cloned policy drifts into are where
plain cloning has no data. The rollouts' frames are recorded in the checkpoint
(``meta["frames"]``), so a PPO run warm-started from it is charged for them.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from .batch import SwarmBatchEnv
from .evaluate import GibbsController, evaluate_policy_net, training_seeds
from .models import PolicyNet, save_policy
from .tasks import get_task

__all__ = ["BCConfig", "gibbs_dataset", "clone", "main"]


@dataclass(frozen=True)
class BCConfig:
    """Behaviour-cloning options (the script's typed options)."""

    task: str = "water-mini"
    """a task of swarm_chem_env.marl.TASKS (from Python, a Task too)"""
    encoder: str = "deepsets"
    """mlp or deepsets"""
    seed: int = 0
    """training seed (network init, minibatch order, the expert swarms' seeds)"""
    num_envs: int = 32
    """expert swarms rolled out"""
    steps: int = 500
    """iterations per expert swarm (frames = num_envs x steps)"""
    epochs: int = 4
    """epochs over the aggregated data after each round"""
    dagger_rounds: int = 2
    """DAgger rounds (Ross et al. 2011) after plain cloning: the current network drives fresh
    training swarms and GibbsPolicy labels the states it visits; 0 is plain behaviour cloning"""
    batch: int = 2048
    """robot rows per minibatch"""
    lr: float = 1e-3
    hidden: int = 64
    threads: int = 1
    eval_seeds: int = 8
    out: str = ""
    """output folder (policy.pt, result.json); empty: runs/marl/<task>-bc-<encoder>-s<seed>"""


def gibbs_dataset(task, num_envs: int, steps: int, seed: int, driver=None,
                  first_seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(obs (N, D_K), actions (N, 2))``: the learner's K-slot rows and GibbsPolicy's
    velocities on them, N = num_envs·steps·n_robots. The swarms are driven by the expert, or by
    ``driver`` (a network: DAgger's rollouts, labelled by the expert all the same)."""
    task = get_task(task)
    env = SwarmBatchEnv(task.with_options(k_neighbours=task.gibbs_k, horizon=steps), num_envs,
                        seed=training_seeds(seed) if first_seed is None else first_seed)
    obs = env.reset()
    expert = GibbsController(env)
    width = SwarmBatchEnv(task, 1).obs_dim
    v_max = env.v_max
    xs, ys = [], []
    for t in range(steps):
        a = expert(obs, t)
        x = obs[..., :width]
        xs.append(x.reshape(-1, width).copy())
        ys.append(a.reshape(-1, 2).astype(np.float32))
        if driver is not None:
            with torch.no_grad():
                a = driver.mean_action(torch.from_numpy(np.ascontiguousarray(x)),
                                       v_max).numpy().astype(np.float64)
        obs, _, _ = env.step(a)
    return np.concatenate(xs), np.concatenate(ys)


def _fit(net, opt, X, Y, v_max, epochs, batch, g, log, tag) -> list[float]:
    losses = []
    for ep in range(epochs):
        perm = torch.randperm(X.shape[0], generator=g)
        total = 0.0
        for i in range(0, X.shape[0], batch):
            idx = perm[i:i + batch]
            loss = torch.mean((net.mean_action(X[idx], v_max) - Y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * idx.numel()
        losses.append(total / X.shape[0])
        log(f"{tag} epoch {ep + 1}/{epochs}: mse {losses[-1]:.4f}")
    return losses


def clone(cfg: BCConfig, out: Path | None = None, log=print) -> dict:
    """Fit a :class:`PolicyNet` to GibbsPolicy's actions; writes ``policy.pt`` under ``out``."""
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    task = get_task(cfg.task)
    t0 = time.perf_counter()
    x, y = gibbs_dataset(task, cfg.num_envs, cfg.steps, cfg.seed)
    net = PolicyNet(cfg.encoder, x.shape[1], cfg.hidden)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    X, Y = torch.from_numpy(x), torch.from_numpy(y)
    v_max = task.config().world.v_max
    g = torch.Generator().manual_seed(cfg.seed)
    losses = _fit(net, opt, X, Y, v_max, cfg.epochs, cfg.batch, g, log, "bc")
    first = training_seeds(cfg.seed)
    for r in range(cfg.dagger_rounds):
        first += cfg.num_envs
        x, y = gibbs_dataset(task, cfg.num_envs, cfg.steps, cfg.seed, driver=net,
                             first_seed=first)
        X, Y = torch.cat([X, torch.from_numpy(x)]), torch.cat([Y, torch.from_numpy(y)])
        losses += _fit(net, opt, X, Y, v_max, cfg.epochs, cfg.batch, g, log, f"dagger {r + 1}")
    net.eval()
    frames = cfg.num_envs * cfg.steps * (1 + cfg.dagger_rounds)
    ev = evaluate_policy_net(net, task, cfg.eval_seeds)
    result = {"config": {**asdict(cfg), "task": task.name}, "frames": frames,
              "pairs": int(X.shape[0]),
              "mse": losses,
              "wall_s": round(time.perf_counter() - t0, 1), "eval": ev["summary"]}
    if out is not None:
        (Path(out)).mkdir(parents=True, exist_ok=True)
        (Path(out) / "result.json").write_text(json.dumps(result, indent=1) + "\n")
        save_policy(Path(out) / "policy.pt", net, task.name, cfg.encoder,
                    {"algorithm": "dagger" if cfg.dagger_rounds else "bc", "seed": cfg.seed,
                     "frames": frames})
    return result


def main(argv=None) -> int:
    """``train/marl_imitate.py``: behaviour cloning / DAgger of GibbsPolicy from typed options."""
    import tyro

    cfg = tyro.cli(BCConfig, args=argv, prog="train/marl_imitate.py",
                   description="Behaviour cloning (+ DAgger) of the paper's GibbsPolicy on a "
                               "swarm_chem_env MARL task: a baseline and a PPO warm start.")
    get_task(cfg.task)
    out = Path(cfg.out or f"runs/marl/{cfg.task}-bc-{cfg.encoder}-s{cfg.seed}")
    res = clone(cfg, out)
    print(json.dumps({"out": str(out), "frames": res["frames"], **res["eval"]}))
    return 0
