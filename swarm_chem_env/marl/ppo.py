"""Shared-parameter IPPO and MAPPO on TorchRL's own PPO machinery.

The learner is TorchRL's, not ours: a ``Collector`` over
:class:`~swarm_chem_env.marl.torchrl_env.SwarmChemTorchRLEnv`, ``GAE`` advantages,
``ClipPPOLoss``, a ``ReplayBuffer`` with ``SamplerWithoutReplacement`` for the minibatches — the
layout of TorchRL's multi-agent PPO tutorial (which trains VMAS scenarios the same way). What
this module adds is the swarm's networks (:mod:`.models`), the choice IPPO (local critic) /
MAPPO (centralised critic), an optional warm start from a behaviour-cloned ``GibbsPolicy``
(:mod:`.imitation`), periodic evaluation on fresh seeds (:mod:`.evaluate`) and checkpoints.

Every run is charged for every simulated frame (one frame = one step of one swarm, as TorchRL
and VMAS count them; agent-steps = frames × robots): the collector's frames, the evaluation's
frames and, for a warm start, the frames of the Gibbs rollouts it imitated are all counted in
``frames`` / ``eval_frames`` / ``bc_frames`` of the result.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

import torch
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.modules import ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from .evaluate import evaluate_policy_net, training_seeds
from .models import CriticNet, PolicyNet, load_policy, save_policy
from .tasks import get_task
from .torchrl_env import SwarmChemTorchRLEnv

__all__ = ["PPOConfig", "ALGORITHMS", "train", "load_policy", "save_policy", "main"]

ALGORITHMS = {"ippo": "local", "mappo": "central"}
_OBS, _ACT = ("agents", "observation"), ("agents", "action")


@dataclass(frozen=True)
class PPOConfig:
    """One training run's options (the script's typed options; every field is a CLI flag)."""

    task: str = "water-mini"
    """a task of swarm_chem_env.marl.TASKS (from Python, a Task too)"""
    algorithm: str = "ippo"
    """ippo (local critic) or mappo (centralised critic)"""
    encoder: str = "deepsets"
    """mlp (the padded row) or deepsets (permutation-invariant over the neighbour slots)"""
    seed: int = 0
    """training seed: network init, sampling, and the training swarms' episode seeds"""
    total_frames: int = 400_000
    """frames collected for training (one frame = one step of one swarm)"""
    num_envs: int = 32
    """swarms stepped together (B)"""
    rollout_steps: int = 100
    """steps per swarm per PPO iteration (frames per batch = num_envs x rollout_steps)"""
    epochs: int = 3
    """PPO epochs per batch"""
    minibatch_frames: int = 800
    """frames per minibatch (each holds all robots of those frames)"""
    lr: float = 1e-4
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coef: float = 0.0
    hidden: int = 64
    log_std: float = -1.5
    """initial log standard deviation of the Gaussian before the tanh"""
    warm_start: str = ""
    """a behaviour-cloned policy checkpoint (train/marl_imitate.py) to start the actor from"""
    critic_warmup: int = 1
    """PPO iterations at the start that train the critic alone (a warm-started actor is not
    moved by a random critic's advantages)"""
    eval_every: int = 1
    """evaluate every this many PPO iterations (and before the first, and at the end); always on
    the same fresh curve seeds, so the points differ by the policy alone"""
    eval_seeds: int = 8
    """fresh evaluation swarms per evaluation"""
    threads: int = 1
    """torch threads"""
    out: str = ""
    """output folder (policy.pt, curve.json); empty: runs/marl/TASK-ALGORITHM-ENCODER-sSEED"""

    def check(self) -> PPOConfig:
        get_task(self.task)
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm: expected one of {list(ALGORITHMS)}, found "
                             f"{self.algorithm!r}")
        if self.encoder not in ("mlp", "deepsets"):
            raise ValueError(f"encoder: expected 'mlp' or 'deepsets', found {self.encoder!r}")
        batch = self.num_envs * self.rollout_steps
        if self.total_frames < batch:
            raise ValueError(f"total_frames: expected at least one batch (num_envs x "
                             f"rollout_steps = {batch}), found {self.total_frames}")
        if batch % self.minibatch_frames:
            raise ValueError(f"minibatch_frames: expected a divisor of num_envs x rollout_steps "
                             f"({batch}), found {self.minibatch_frames}")
        return self


def _modules(cfg: PPOConfig, env: SwarmChemTorchRLEnv):
    core = env.core
    net = PolicyNet(cfg.encoder, core.obs_dim, cfg.hidden, cfg.log_std)
    if cfg.warm_start:
        bc, _ = load_policy(cfg.warm_start)
        net.load_state_dict({k: v for k, v in bc.state_dict().items() if k != "log_std"},
                            strict=False)
    actor = ProbabilisticActor(
        TensorDictModule(net, in_keys=[_OBS], out_keys=[("agents", "loc"), ("agents", "scale")]),
        in_keys=[("agents", "loc"), ("agents", "scale")], out_keys=[_ACT],
        spec=env.full_action_spec_unbatched[_ACT], distribution_class=TanhNormal,
        distribution_kwargs={"low": -core.v_max, "high": core.v_max}, return_log_prob=True)
    critic = TensorDictModule(CriticNet(core.obs_dim, cfg.hidden,
                                        ALGORITHMS[cfg.algorithm]),
                              in_keys=[_OBS], out_keys=[("agents", "state_value")])
    return net, actor, critic


def _loss(cfg: PPOConfig, actor, critic) -> ClipPPOLoss:
    loss = ClipPPOLoss(actor_network=actor, critic_network=critic,
                       clip_epsilon=cfg.clip_epsilon, entropy_coeff=cfg.entropy_coef,
                       normalize_advantage=False)  # normalised over the whole batch below
    loss.set_keys(reward=("agents", "reward"), action=_ACT, value=("agents", "state_value"),
                  done=("agents", "done"), terminated=("agents", "terminated"),
                  advantage=("agents", "advantage"), value_target=("agents", "value_target"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=cfg.gamma, lmbda=cfg.lmbda)
    return loss


def _agent_done(batch, n_agents: int) -> None:
    """Expand the swarm-level done flags to the agent dimension (the loss reads them there)."""
    for key in ("done", "terminated"):
        flag = batch.get(("next", key))
        batch.set(("next", "agents", key),
                  flag.unsqueeze(-1).expand(*flag.shape[:-1], n_agents, 1))


def train(cfg: PPOConfig, out: Path | None = None, log=print) -> dict:
    """One run of ``cfg``; writes ``policy.pt`` and ``curve.json`` under ``out`` (if given) and
    returns the result (the curve: evaluation points against frames)."""
    cfg = cfg.check()
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    task = get_task(cfg.task)
    env = SwarmChemTorchRLEnv(task, cfg.num_envs, seed=training_seeds(cfg.seed))
    net, actor, critic = _modules(cfg, env)
    loss = _loss(cfg, actor, critic)
    batch_frames = cfg.num_envs * cfg.rollout_steps
    collector = Collector(env, actor, frames_per_batch=batch_frames,
                          total_frames=cfg.total_frames - cfg.total_frames % batch_frames,
                          auto_register_policy_transforms=False)
    buffer = ReplayBuffer(storage=LazyTensorStorage(batch_frames),
                          sampler=SamplerWithoutReplacement(), batch_size=cfg.minibatch_frames)
    opt = torch.optim.Adam(loss.parameters(), lr=cfg.lr)
    curve, frames, t0, eval_frames = [], 0, time.perf_counter(), 0
    n = env.core.n_agents

    def point(frames: int, reward: float | None) -> None:
        nonlocal eval_frames
        ev = evaluate_policy_net(net, task, cfg.eval_seeds)
        eval_frames += ev["frames"]
        p = {"frames": frames, "agent_steps": frames * n, "train_reward": reward,
             "wall_s": round(time.perf_counter() - t0, 1), **ev["summary"]}
        curve.append(p)
        log(json.dumps(p))

    point(0, None)  # no training batch yet: no training reward (null in curve.json)
    for it, batch in enumerate(collector):
        _agent_done(batch, n)
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params,
                                 target_params=loss.target_critic_network_params)
            adv = batch.get(("agents", "advantage"))
            batch.set(("agents", "advantage"), (adv - adv.mean()) / adv.std().clamp_min(1e-6))
        buffer.extend(batch.reshape(-1))
        for _ in range(cfg.epochs * (batch_frames // cfg.minibatch_frames)):
            sub = buffer.sample()
            vals = loss(sub)
            total = vals["loss_critic"]
            if it >= cfg.critic_warmup:
                total = total + vals["loss_objective"] + vals["loss_entropy"]
            opt.zero_grad()
            total.backward()
            torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
            opt.step()
        collector.update_policy_weights_()
        frames += batch.numel()
        last = frames + batch_frames > collector.total_frames
        if (it + 1) % cfg.eval_every == 0 or last:
            point(frames, float(batch.get(("next", "agents", "reward")).mean()))
    collector.shutdown()
    result = {"config": {**dataclasses.asdict(cfg), "task": task.name}, "frames": frames,
              "eval_frames": eval_frames,
              "bc_frames": _bc_frames(cfg.warm_start), "n_agents": n,
              "wall_s": round(time.perf_counter() - t0, 1), "curve": curve}
    if out is not None:
        out = Path(out)
        save_policy(out / "policy.pt", net, task.name, cfg.encoder,
                    {"algorithm": cfg.algorithm, "seed": cfg.seed, "frames": frames})
        (out / "curve.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def main(argv=None) -> int:
    """``train/marl_ppo.py``: one run from typed options (``--help`` lists them)."""
    import tyro

    cfg = tyro.cli(PPOConfig, args=argv, prog="train/marl_ppo.py",
                   description="Shared-parameter IPPO / MAPPO on a swarm_chem_env MARL task "
                               "(TorchRL's ClipPPOLoss, GAE and Collector).")
    try:
        cfg.check()
    except ValueError as exc:
        raise SystemExit(f"train/marl_ppo.py: error: {exc}") from None
    out = Path(cfg.out or f"runs/marl/{cfg.task}-{cfg.algorithm}-{cfg.encoder}-s{cfg.seed}")
    res = train(cfg, out)
    last = res["curve"][-1]
    print(json.dumps({"out": str(out), "frames": res["frames"], **last}))
    return 0


def _bc_frames(path: str) -> int:
    if not path:
        return 0
    _, ck = load_policy(path)
    return int(ck["meta"].get("frames", 0))
