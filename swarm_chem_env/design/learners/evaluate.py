"""Evaluate a saved bond-design policy (``train/ppo_bond_design.py``'s ``model.zip`` or a
checkpoint) on a target — one it was trained on or not.

Usage (from the repository root)::

    .venv/bin/python train/evaluate.py --model runs/ppo_h2o/model.zip --target H2O2 \\
        --episodes 10 --seed 0 --deterministic
    .venv/bin/python -m train.evaluate --help

The policy is goal-conditioned through the target descriptor of the observation, so any target
works as long as the swarm has the **same species** as the training swarm (the observation and
action layouts are per species; the counts may differ): ``--species`` defaults to the training
swarm (recorded in the model's ``design_meta``), and a swarm with another species set is one
clear error. ``--iterations``, ``--decisions``, ``--reward`` and ``--early-stop`` default to the
training run's.

Episode k is reset with seed ``seed + k``. Output: a table (episode, proposed canonical
constraints — with several decisions, the last decision's —, exact, graded, census), then, as the
last stdout line, one JSON object::

    {"target": "H2O2", "species": {"hydrogen": 8, "oxygen": 4}, "episodes": 10,
     "deterministic": true, "mean_graded": 0.61, "mean_exact": 0.33,
     "constraints": {"bound": [1, 2], "orbitals": [[1, 1], [1, 1]], "class_id": 631,
                     "count": 10}}

``constraints`` is the most frequent proposed canonical setting (``count``: in how many
episodes).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..._io import json_ready
from .options import census_text, constraints_text, env_kwargs, parse_args
from .ppo import build_env, most_frequent, rollout

__all__ = ["EvalArgs", "main"]


@dataclass
class EvalArgs:
    """Command-line arguments of ``train/evaluate.py``."""

    model: str = field(metadata={"help": "model.zip (or a checkpoint) of ppo_bond_design.py"})
    target: str = field(metadata={"help": "the target, trained on or not (e.g. H2O2)"})
    species: str | None = field(default=None, metadata={
        "help": "the swarm, same species as the training swarm (default: the training swarm)"})
    episodes: int = field(default=10, metadata={"help": "episodes", "min": 1})
    seed: int = field(default=0, metadata={"help": "episode k resets with seed + k", "min": 0})
    deterministic: bool = field(default=False, metadata={
        "help": "take the policy's most likely action (default: sample)"})
    iterations: int | None = field(default=None, metadata={
        "help": "iterations per decision (default: the training run's)", "min": 1})
    decisions: int | None = field(default=None, metadata={
        "help": "decisions per episode (default: the training run's)", "min": 1})
    reward: str | None = field(default=None, metadata={
        "help": "graded or exact (default: the training run's)", "choices": ("graded", "exact")})
    early_stop: int | None = field(default=None, metadata={
        "help": "early-stop window (default: the training run's)", "min": 1})
    device: str = field(default="cpu", metadata={"help": "torch device of the policy"})


def _species_text(species: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in species.items())


def main(argv=None) -> dict:
    """Evaluate; returns the summary (also printed as the last stdout line, JSON)."""
    args, parser = parse_args(EvalArgs, argv, description=__doc__.split("\n\n")[0],
                              prog="evaluate.py")
    try:
        from stable_baselines3 import PPO
    except ImportError as exc:  # pragma: no cover - the rl extra is missing
        parser.error(f"{exc}; install the rl extra: pip install 'swarm_chem_env[rl]'")
    from swarm_chem_env.design.swarm import parse_species

    path = Path(args.model)
    if not path.is_file() and path.with_suffix(".zip").is_file():
        path = path.with_suffix(".zip")
    if not path.is_file():
        parser.error(f"--model: no such file {args.model!r}; expected the model.zip of "
                     "train/ppo_bond_design.py")
    try:
        model = PPO.load(str(path), device=args.device)
    except Exception as exc:  # noqa: BLE001 - any unreadable file gets one message
        parser.error(f"--model: cannot load {str(path)!r} as an SB3 PPO model ({exc})")
    meta = getattr(model, "design_meta", None) or {}

    species = args.species if args.species is not None else (
        _species_text(meta["species"]) if "species" in meta else None)
    try:
        if args.species is not None and "species" in meta:
            have, want = list(parse_species(args.species)), list(meta["species"])
            if have != want:
                raise ValueError(
                    f"--species: the model was trained on a swarm of {want}, --species "
                    f"{args.species!r} has {have}; the policy's observation and action are laid "
                    f"out per species, so evaluate on a swarm with exactly the species {want} "
                    f"(counts may differ), e.g. --species "
                    f"{_species_text(meta['species'])}")
        opts = {"target": args.target, "targets": None, "species": species,
                "iterations": args.iterations or meta.get("iterations", 1000),
                "decisions": args.decisions or meta.get("decisions", 1),
                "max_bond": meta.get("max_bond", 4),
                "reward": args.reward or meta.get("reward", "graded"),
                "early_stop": args.early_stop if args.early_stop is not None
                else meta.get("early_stop")}
        env = build_env(env_kwargs(_Namespace(opts)), None)
    except ValueError as exc:
        parser.error(str(exc))
    u = env.unwrapped
    if (env.observation_space.shape != model.observation_space.shape
            or list(env.action_space.nvec) != list(model.action_space.nvec)):
        env.close()
        parser.error(f"the model's spaces (observation {model.observation_space.shape}, action "
                     f"{model.action_space}) do not fit the swarm "
                     f"{_species_text({s.name: s.count for s in u.config.species})} (observation "
                     f"{env.observation_space.shape}, action {env.action_space}); pass --species "
                     "with the training swarm's species")

    from stable_baselines3.common.utils import set_random_seed

    set_random_seed(args.seed)
    symbols = u.symbols
    eps = []
    try:
        print(f"{'episode':>7}  {'constraints':<40} {'exact':>6} {'graded':>6}  census")
        for k in range(args.episodes):
            e = rollout(model, env, seed=args.seed + k, deterministic=args.deterministic)
            eps.append(e)
            print(f"{k:>7}  {constraints_text(e['bound'], e['orbitals'], symbols):<40} "
                  f"{e['exact']:>6.3f} {e['graded']:>6.3f}  {census_text(e['census'])}")
    finally:
        env.close()
    summary = json_ready({
        "target": u.targets[0].spec, "species": {s.name: s.count for s in u.config.species},
        "model": str(path), "trained_on": meta.get("targets"), "episodes": len(eps),
        "deterministic": bool(args.deterministic), "seed": args.seed,
        "mean_graded": sum(e["graded"] for e in eps) / len(eps),
        "mean_exact": sum(e["exact"] for e in eps) / len(eps),
        "constraints": most_frequent(eps)})
    print(json.dumps(summary), flush=True)
    return summary


class _Namespace:
    def __init__(self, d: dict):
        self.__dict__.update(d)

