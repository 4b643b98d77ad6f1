"""PPO (Stable-Baselines3) on ``swarm_chem_env/BondDesign-v0``: learn the bond constraints that make
a target molecule or shape (the inverse-design problem of Rezeck & Chaimowicz's future work).

CleanRL style: one file, a typed :class:`Args` dataclass parsed from the command line, seeded and
deterministic, TensorBoard scalars.

Usage (from the repository root)::

    .venv/bin/python train/ppo_bond_design.py --target H2O --total-timesteps 20000 --n-envs 2 \\
        --seed 1 --out runs/ppo_h2o
    .venv/bin/python train/ppo_bond_design.py --targets H2O,H2O2 --species hydrogen=24,oxygen=12 \\
        --total-timesteps 40000 --out runs/ppo_goal
    .venv/bin/python -m train.ppo_bond_design --help

``--targets`` (a comma-separated list; use ``;`` as the separator when a target itself contains a
comma, e.g. a mixture ``"H2O:0.5,H2O2:0.5;CH4"``) makes the policy goal-conditioned: each episode
draws one target, whose descriptor is part of the observation. It overrides ``--target`` and
needs ``--species`` (one swarm for all targets).

Hyper-parameters
----------------
With ``--decisions 1`` (the default) an episode is one decision — a contextual bandit over the
MultiDiscrete action (per species ``[bound − 1, orbitals...]``) whose reward is the graded
score after ``--iterations`` simulated iterations. Hence the defaults:

* ``n_steps = 32`` per env: every step is a whole (expensive: one swarm run) episode, so small
  rollouts give frequent updates; ``batch_size = 64`` (capped at ``n_steps · n_envs``, so one
  env still gets full mini-batches without SB3's truncated-batch warning), ``n_epochs = 10``;
* ``gamma = 0.0`` when ``decisions == 1`` (there is no future: the advantage is r − V(s), and
  ``gae_lambda`` is irrelevant), ``0.99`` otherwise (``--gamma`` overrides);
* ``ent_coef = 0.01``: keeps the per-dimension categoricals exploring the canonical classes
  instead of collapsing on the first setting with a positive graded score;
* ``learning_rate = 3e-4``, ``clip_range = 0.2``, the default ``MlpPolicy`` (64-64 tanh).

Determinism: ``--seed S`` seeds Python, NumPy and torch (SB3 ``set_random_seed``) and env
rank r with S + r (``make_vec_env`` style); the policy runs on the CPU with
``--torch-threads`` (default 1) threads and every env worker is single-threaded
(``NUMBA_NUM_THREADS=1``, ``torch.set_num_threads(1)``), so the same command gives the same run.

Outputs in ``--out DIR``: ``tb/`` (TensorBoard: SB3's ``rollout/`` and ``train/`` scalars and
``design/``: episode graded and exact scores, census features — molecules, distinct formulas,
fraction of robots in molecules —, best score so far, simulated iterations, per target
``design/graded/<target>`` when there are several), ``checkpoints/`` (``CheckpointCallback``),
``model.zip`` (the final model; its ``design_meta`` attribute records the env options and the
swarm, which ``train/evaluate.py`` checks), ``progress.csv`` (one row per rollout: timesteps,
episodes, simulated iterations, mean graded / exact of the last ``--window`` episodes, best
graded / exact so far, wall time) and ``summary.json``. The last stdout line is that summary,
one JSON object::

    {"target": "H2O", "targets": ["H2O"], "species": {"hydrogen": 24, "oxygen": 12},
     "iterations_per_decision": 1000, "decisions": 1, "seed": 1, "out": "...",
     "requested_timesteps": 20000, "total_timesteps": 20032, "episodes": 20032,
     "iterations": 20032000,
     "best": {"bound": [1, 2], "orbitals": [[1, 1], [2, 0]], "class_id": 635, "graded": 1.0,
              "exact": 1.0, "target": "H2O", "census": {"H2O": 12}, "timesteps": 4101},
     "final_policy": {"bound": ..., "orbitals": ..., "class_id": ..., "mean_graded": ...,
                      "mean_exact": ..., "eval_seeds": [...],
                      "per_target": {"H2O": {"bound", "orbitals", "class_id", "mean_graded",
                                             "mean_exact"}}},
     "wall_time_s": 812.3}

``best`` is the best training episode (highest graded, then exact); ``final_policy`` runs the
deterministic policy on ``--eval-episodes`` seeds per target (seeds ``seed + 10000 + k``) and
reports the most frequent canonical setting it proposes (with several decisions: the last
decision's) and its mean scores. With ``--decisions > 1`` the constraints in ``best`` are the
last decision's too.
"""

from __future__ import annotations

import csv
import json
import os
import sys
import time
from collections import Counter, deque
from dataclasses import dataclass, field
from pathlib import Path

from ..._io import json_ready
from .options import DesignEnvArgs, census_features, env_kwargs, parse_args

__all__ = ["ENV_ID", "EVAL_SEED_OFFSET", "Args", "build_env", "main", "make_env",
           "most_frequent", "rollout"]

ENV_ID = "swarm_chem_env/BondDesign-v0"
EVAL_SEED_OFFSET = 10_000


@dataclass
class Args(DesignEnvArgs):
    """Command-line arguments (``--total-timesteps`` for ``total_timesteps``, ...)."""

    total_timesteps: int = field(default=20_000, metadata={
        "help": "env steps (decisions) to train for", "min": 1})
    n_envs: int = field(default=2, metadata={
        "help": "envs per rollout step", "min": 1})
    vec: str = field(default="batched", metadata={
        "help": "batched: one compiled batch of all the envs' swarms per step "
                "(swarm_chem_env.design.sb3.BondDesignVecEnv); subproc: one process per env "
                "(SubprocVecEnv; DummyVecEnv when --n-envs 1); the same episodes either way",
        "choices": ("batched", "subproc")})
    n_steps: int = field(default=32, metadata={"help": "rollout steps per env", "min": 1})
    batch_size: int = field(default=64, metadata={
        "help": "mini-batch size (capped at n_steps * n_envs)", "min": 2})
    n_epochs: int = field(default=10, metadata={"help": "PPO epochs per rollout", "min": 1})
    learning_rate: float = field(default=3e-4, metadata={"help": "Adam learning rate"})
    ent_coef: float = field(default=0.01, metadata={"help": "entropy coefficient"})
    gamma: float | None = field(default=None, metadata={
        "help": "discount (default: 0.0 when decisions == 1, else 0.99)"})
    gae_lambda: float = field(default=0.95, metadata={"help": "GAE lambda"})
    clip_range: float = field(default=0.2, metadata={"help": "PPO clip range"})
    vf_coef: float = field(default=0.5, metadata={"help": "value loss coefficient"})
    seed: int = field(default=1, metadata={"help": "seed of everything", "min": 0})
    out: str = field(default="runs/ppo_bond_design", metadata={"help": "output directory"})
    checkpoint_freq: int = field(default=0, metadata={
        "help": "timesteps between checkpoints (0: a quarter of --total-timesteps)", "min": 0})
    window: int = field(default=100, metadata={
        "help": "episodes in progress.csv's moving mean", "min": 1})
    eval_episodes: int = field(default=5, metadata={
        "help": "episodes per target of the final deterministic policy", "min": 1})
    torch_threads: int = field(default=1, metadata={
        "help": "torch threads of the learner process", "min": 1})
    device: str = field(default="cpu", metadata={"help": "torch device of the policy"})


def _single_thread_worker() -> None:
    """One thread per env worker process: ``NUMBA_NUM_THREADS=1`` (set before numba is imported,
    which reads it at import) and ``torch.set_num_threads(1)``."""
    if "numba" not in sys.modules:
        os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def build_env(kwargs: dict, seed: int | None):
    import gymnasium as gym

    import swarm_chem_env  # noqa: F401 - registers the env id

    env = gym.make(ENV_ID, **kwargs)
    if seed is not None:
        env.action_space.seed(seed)
        env.observation_space.seed(seed)
    return env


def make_env(kwargs: dict, rank: int, seed: int):
    """A thunk building env ``rank`` (seeded ``seed + rank`` by the VecEnv at its first reset;
    its action space too). In a worker process (``SubprocVecEnv``) it first makes the process
    single-threaded; in the learner's own process (``DummyVecEnv``) it leaves threads alone."""
    parent = os.getpid()

    def thunk():
        if os.getpid() != parent:
            _single_thread_worker()
        return build_env(kwargs, seed + rank)

    return thunk

def rollout(model, env, *, seed: int, target: str | None = None, deterministic: bool = True
            ) -> dict:
    """One episode of ``model`` on ``env`` (reset with ``seed``, optionally ``target``): the
    last decision's canonical constraints, scores and census, and every decision's class id."""
    obs, info = env.reset(seed=seed, options={"target": target} if target else None)
    done, classes, total = False, [], 0
    while not done:
        action, _ = model.predict(obs, deterministic=deterministic)
        obs, _, terminated, truncated, info = env.step(action)
        classes.append(int(info["class_id"]))
        total += int(info["iterations"])
        done = terminated or truncated
    return {"target": info["target"], "bound": info["bound"], "orbitals": info["orbitals"],
            "class_id": int(info["class_id"]), "classes": classes, "exact": info["exact"],
            "graded": info["graded"], "census": info["census"], "iterations": total}


def most_frequent(episodes: list[dict]) -> dict:
    """The most frequent canonical setting (bound, orbitals, class_id, count) of episodes."""
    counts = Counter(e["class_id"] for e in episodes)
    cid, n = max(counts.items(), key=lambda kv: (kv[1], -kv[0]))
    e = next(e for e in episodes if e["class_id"] == cid)
    return {"bound": e["bound"], "orbitals": e["orbitals"], "class_id": cid, "count": n}


# ---- the training callback -----------------------------------------------------------------------

class _DesignProgress:
    """The body of :func:`_design_callback_cls`'s ``DesignCallback`` (mixed in before SB3's
    ``BaseCallback``, which is imported only when training)."""

    def __init__(self, progress_path: Path, n_robots: int, window: int, multi: bool, t0: float):
        super().__init__(verbose=0)
        self.progress_path = progress_path
        self.n_robots = n_robots
        self.multi = multi
        self.t0 = t0
        self.recent = deque(maxlen=window)
        self.episodes = 0
        self.iterations = 0
        self.best: dict | None = None
        self._last_row_t = -1
        self._file = None
        self._writer = None

    def _on_training_start(self) -> None:
        self._file = open(self.progress_path, "w", newline="")  # noqa: SIM115
        self._writer = csv.writer(self._file)
        self._writer.writerow(["timesteps", "episodes", "iterations", "mean_graded",
                               "mean_exact", "best_graded", "best_exact", "wall_time_s"])

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            self.iterations += int(info.get("iterations", 0))
            if done:
                self._episode(info)
        return True

    def _episode(self, info: dict) -> None:
        self.episodes += 1
        g, x = float(info["graded"]), float(info["exact"])
        self.recent.append((g, x))
        rec = self.logger.record_mean
        rec("design/graded", g)
        rec("design/exact", x)
        for k, v in census_features(info["census"], self.n_robots).items():
            rec(f"design/{k}", v)
        if self.multi:
            rec(f"design/graded/{info['target']}", g)
        if self.best is None or (g, x) > (self.best["graded"], self.best["exact"]):
            self.best = {"bound": info.get("bound"), "orbitals": info.get("orbitals"),
                         "class_id": info.get("class_id"), "graded": g, "exact": x,
                         "target": info["target"], "census": dict(info["census"]),
                         "timesteps": int(self.num_timesteps)}

    def _row(self) -> None:
        if self.num_timesteps == self._last_row_t:
            return
        self._last_row_t = self.num_timesteps
        mg = sum(g for g, _ in self.recent) / len(self.recent) if self.recent else 0.0
        mx = sum(x for _, x in self.recent) / len(self.recent) if self.recent else 0.0
        bg = self.best["graded"] if self.best else 0.0
        bx = self.best["exact"] if self.best else 0.0
        wall = time.perf_counter() - self.t0
        self._writer.writerow([self.num_timesteps, self.episodes, self.iterations,
                               f"{mg:.6g}", f"{mx:.6g}", f"{bg:.6g}", f"{bx:.6g}",
                               f"{wall:.3f}"])
        self._file.flush()
        self.logger.record("design/best_graded", bg)
        self.logger.record("design/best_exact", bx)
        self.logger.record("design/iterations_total", self.iterations)
        self.logger.record("design/episodes", self.episodes)
        print(f"timesteps {self.num_timesteps}  episodes {self.episodes}  iterations "
              f"{self.iterations}  mean graded {mg:.3f}  best {bg:.3f}  ({wall:.0f} s)",
              flush=True)

    def _on_rollout_end(self) -> None:
        self._row()

    def _on_training_end(self) -> None:
        self._row()
        if self._file is not None:
            self._file.close()
            self._file = None


def _design_callback_cls():
    from stable_baselines3.common.callbacks import BaseCallback

    class DesignCallback(_DesignProgress, BaseCallback):
        """Episode scores, census features and the best episode, to TensorBoard and
        ``progress.csv`` (one row per rollout)."""

    return DesignCallback


# ---- main ----------------------------------------------------------------------------------------

def _make_venv(args, kwargs: dict):
    """The training VecEnv of ``args.n_envs`` envs (``--vec``), under ``VecMonitor`` by the
    caller."""
    if args.vec == "batched":
        from swarm_chem_env.design.sb3 import BondDesignVecEnv

        return BondDesignVecEnv(args.n_envs, **kwargs)
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    thunks = [make_env(kwargs, r, args.seed) for r in range(args.n_envs)]
    return DummyVecEnv(thunks) if args.n_envs == 1 else SubprocVecEnv(thunks)


def _train(args, kwargs: dict, config, targets: list, species: dict, out: Path, gamma: float,
           batch: int, t0: float):
    """Train PPO and save ``model.zip`` (and checkpoints) in ``out``; returns (model, the
    design callback)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor

    venv = _make_venv(args, kwargs)
    try:
        venv = VecMonitor(venv)
        model = PPO("MlpPolicy", venv, learning_rate=args.learning_rate, n_steps=args.n_steps,
                    batch_size=batch, n_epochs=args.n_epochs, gamma=gamma,
                    gae_lambda=args.gae_lambda, clip_range=args.clip_range,
                    ent_coef=args.ent_coef, vf_coef=args.vf_coef, seed=args.seed,
                    device=args.device, verbose=0)
        model.design_meta = {"targets": targets, "species": species,
                             "symbols": list(config.symbols), "max_bond": args.max_bond,
                             "iterations": args.iterations, "decisions": args.decisions,
                             "reward": args.reward, "early_stop": args.early_stop,
                             "seed": args.seed}
        model.set_logger(configure(str(out / "tb"), ["tensorboard"]))
        freq = args.checkpoint_freq or max(1, -(-args.total_timesteps // 4))
        design_cb = _design_callback_cls()(out / "progress.csv", config.n_robots, args.window,
                                           len(targets) > 1, t0)
        ckpt = CheckpointCallback(save_freq=max(1, freq // args.n_envs),
                                  save_path=str(out / "checkpoints"),
                                  name_prefix="ppo_bond_design")
        model.learn(total_timesteps=args.total_timesteps, callback=CallbackList([design_cb, ckpt]),
                    log_interval=1, progress_bar=False)
        model.save(str(out / "model.zip"))
    finally:
        venv.close()
    return model, design_cb


def _final_policy(model, kwargs: dict, targets: list, seed: int, n_episodes: int) -> dict:
    """The final deterministic policy on ``n_episodes`` seeds per target: its most frequent
    setting and mean scores, overall and per target."""
    env = build_env(kwargs, seed)
    seeds = [seed + EVAL_SEED_OFFSET + k for k in range(n_episodes)]
    per_target, all_eps = {}, []
    try:
        for t in targets:
            eps = [rollout(model, env, seed=s, target=t, deterministic=True) for s in seeds]
            all_eps += eps
            per_target[t] = {**{k: v for k, v in most_frequent(eps).items() if k != "count"},
                             "mean_graded": sum(e["graded"] for e in eps) / len(eps),
                             "mean_exact": sum(e["exact"] for e in eps) / len(eps)}
    finally:
        env.close()
    top = {k: v for k, v in most_frequent(all_eps).items() if k != "count"}
    return {**top, "mean_graded": sum(e["graded"] for e in all_eps) / len(all_eps),
            "mean_exact": sum(e["exact"] for e in all_eps) / len(all_eps),
            "eval_seeds": seeds, "per_target": per_target}


def main(argv=None) -> dict:
    """Train; returns the summary (also printed as the last stdout line, JSON)."""
    args, parser = parse_args(Args, argv, description=__doc__.split("\n\n")[0],
                              prog="ppo_bond_design.py")
    t0 = time.perf_counter()
    try:
        kwargs = env_kwargs(args)
        probe = build_env(kwargs, None)  # checks every option in this process, clear errors
    except ValueError as exc:
        parser.error(str(exc))
    try:
        import stable_baselines3  # noqa: F401
        import torch
    except ImportError as exc:  # pragma: no cover - the rl extra is missing
        parser.error(f"{exc}; install the rl extra: pip install 'swarm_chem_env[rl]'")

    u = probe.unwrapped
    config = u.config
    species = {s.name: int(s.count) for s in config.species}
    targets = [t.spec for t in u.targets]
    probe.close()
    torch.set_num_threads(args.torch_threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "checkpoints").mkdir(exist_ok=True)

    gamma = args.gamma if args.gamma is not None else (0.0 if args.decisions == 1 else 0.99)
    batch = min(args.batch_size, args.n_steps * args.n_envs)
    if batch < 2:
        parser.error("--n-steps * --n-envs: expected at least 2 (one PPO mini-batch needs two "
                     "samples)")
    model, design_cb = _train(args, kwargs, config, targets, species, out, gamma, batch, t0)
    final_policy = _final_policy(model, kwargs, targets, args.seed, args.eval_episodes)
    summary = json_ready({
        "target": targets[0], "targets": targets, "species": species,
        "iterations_per_decision": args.iterations, "decisions": args.decisions,
        "seed": args.seed, "out": str(out), "requested_timesteps": args.total_timesteps,
        "total_timesteps": int(model.num_timesteps), "episodes": design_cb.episodes,
        "iterations": design_cb.iterations, "best": design_cb.best,
        "final_policy": final_policy, "wall_time_s": round(time.perf_counter() - t0, 3)})
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary), flush=True)
    return summary


