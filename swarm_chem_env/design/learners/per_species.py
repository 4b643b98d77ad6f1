"""Independent risk-seeking learners, one per species, on the per-type PettingZoo env.

The multi-agent form of ``train/rspg_bond_design.py``: on
:class:`~swarm_chem_env.design.parallel.BondDesignParallelEnv` every species is an agent with
its **own** policy over its own row of the constraints (``[bound − 1, capacity per type]``, one
categorical per entry, logits linear in its observation), its own Adam optimiser and the team
reward (the target's graded score); each generation runs ``--batch`` episodes and every agent
takes the risk-seeking step (:func:`.rspg.risk_seeking_update`) on its own
choices. They never restart (``--restart-patience`` is not read here), and the
single-agent learner's ``--policy paired``, ``--credit class`` and ``--explore`` are refused.
The single-agent learner's default (flat) policy is the same factorisation with one
optimiser, one restart rule and one view of the whole joint action. Same accounting (every
episode simulated and charged), proposal rule (the best class sampled) and outputs as the
single-agent script.

Usage (from the repository root)::

    .venv/bin/python train/marl_bond_design.py --target C2H8N2 --budget 448 --seed 1 \\
        --out runs/marl_c2h8n2
"""

from __future__ import annotations

from ..tally import best_classes, record
from .rspg import TRAIN_SEED_BASE, Args, Policy, entropy_coef, risk_seeking_update, run

__all__ = ["IndependentLearners", "main"]


class IndependentLearners:
    """One flat risk-seeking policy per species of a :class:`BondDesignParallelEnv`."""

    def __init__(self, args: Args, kwargs: dict):
        import torch

        from swarm_chem_env.design.parallel import BondDesignParallelEnv

        if args.policy != "flat" or args.credit != "raw" or args.explore or \
                args.decisions != 1 or args.inputs != "closed" or args.relabel:
            raise ValueError("--policy paired, --credit class, --explore, --decisions, "
                             "--relabel and --inputs belong to the single-agent learner "
                             "(train/rspg_bond_design.py); each independent learner draws its "
                             "own row once per episode: leave them unset")
        self.args, self.torch = args, torch
        torch.manual_seed(args.seed)
        self.env = BondDesignParallelEnv(**kwargs)
        d = self.env.design
        self.agents = list(self.env.possible_agents)
        size = self.env.observation_space(self.agents[0]).shape[0]
        self.policies = {a: Policy(size, d.S, d.max_bond, args.hidden, "flat", torch, rows=1)
                         for a in self.agents}
        self.opts = {a: torch.optim.Adam(p.net.parameters(), lr=args.learning_rate)
                     for a, p in self.policies.items()}
        self.gen = torch.Generator().manual_seed(args.seed)
        self.classes: dict = {}
        self.episodes = 0
        self.iterations = 0
        self.config, self.targets = d.config, d.targets

    def state_dict(self) -> dict:
        return {a: p.net.state_dict() for a, p in self.policies.items()}

    def generation(self, g: int) -> dict:
        torch, a = self.torch, self.args
        base = TRAIN_SEED_BASE * (a.seed + 1) + g * a.batch
        obs = {ag: [] for ag in self.agents}
        lat = {ag: [] for ag in self.agents}
        rewards, targets = [], []
        for k in range(a.batch):
            o, _ = self.env.reset(seed=base if a.common_seed else base + k)
            acts = {}
            for ag in self.agents:
                x = torch.as_tensor(o[ag])[None]
                z = self.policies[ag].sample(x, self.gen)
                obs[ag].append(x)
                lat[ag].append(z)
                acts[ag] = self.policies[ag].actions(z)[0]
            _, rew, _, _, _ = self.env.step(acts)
            info = self.env.last_info
            record(self.classes, info)
            self.iterations += int(info["iterations"])
            rewards.append(rew[self.agents[0]])
            targets.append(info["target"])
        self.episodes += a.batch
        r = torch.tensor(rewards, dtype=torch.float32)
        for ag in self.agents:
            risk_seeking_update(self.policies[ag], self.opts[ag], torch.cat(obs[ag]),
                                torch.cat(lat[ag]), r, targets, a,
                                entropy_coef(a, self.episodes))
        return {"mean": float(r.mean()), "max": float(r.max())}

    def proposals(self) -> dict[str, dict]:
        return best_classes(self.classes)


def main(argv=None) -> dict:
    """Train; returns the summary (the last stdout line, JSON, as rspg_bond_design.py's)."""
    return run(IndependentLearners, "marl_bond_design.py", argv)

