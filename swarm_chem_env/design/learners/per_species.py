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

They are one :class:`~swarm_chem_env.design.designers.Designer` together: ``ask(k)`` draws k
joint actions (each agent's row from its own policy, on the one target's decision observation)
and returns the distinct canonical classes among them not evaluated yet; ``tell(evaluations)``
tallies those :class:`~swarm_chem_env.design.search.Evaluation` objects and gives every agent
its risk-seeking step on the batch, each sample rewarded with its class's mean score. The
training loop (:meth:`IndependentLearners.generation`) uses the same draw
(:meth:`~IndependentLearners.sample_episode`) and the same step
(:meth:`~IndependentLearners.learn`), with each episode run on the env as soon as it is drawn.

Usage (from the repository root)::

    .venv/bin/python train/marl_bond_design.py --target C2H8N2 --budget 448 --seed 1 \\
        --out runs/marl_c2h8n2
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..._checks import check_int
from ..canonical import action_id
from ..designers import Candidate, SampleLedger
from ..tally import best_classes, record, record_evaluation
from .rspg import TRAIN_SEED_BASE, Args, Policy, entropy_coef, risk_seeking_update, run

__all__ = ["IndependentLearners", "main"]


class IndependentLearners:
    """One flat risk-seeking policy per species of a :class:`BondDesignParallelEnv`; together a
    :class:`~swarm_chem_env.design.designers.Designer` (:meth:`ask`, :meth:`tell`, ``note``;
    the budget is :attr:`ledger`'s, none by default)."""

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
        self.ledger = SampleLedger("per-species")  # the Designer's bookkeeping (ask / tell)
        self._asked: list | None = None  # the last batch asked: per sample (inputs, choices)

    def state_dict(self) -> dict:
        return {a: p.net.state_dict() for a, p in self.policies.items()}

    def generation(self, g: int) -> dict:
        """One batch on the env: per episode a fresh swarm, :meth:`sample_episode` (the draw
        :meth:`ask` makes) and the step; then :meth:`learn` (what :meth:`tell` does). Returns
        the batch's figures."""
        torch, a = self.torch, self.args
        base = TRAIN_SEED_BASE * (a.seed + 1) + g * a.batch
        drawn, rewards, targets = [], [], []
        for k in range(a.batch):
            o, _ = self.env.reset(seed=base if a.common_seed else base + k)
            xs, zs, acts = self.sample_episode(o)
            drawn.append((xs, zs))
            _, rew, _, _, _ = self.env.step(acts)
            info = self.env.last_info
            record(self.classes, info)
            self.iterations += int(info["iterations"])
            rewards.append(rew[self.agents[0]])
            targets.append(info["target"])
        self.episodes += a.batch
        r = torch.tensor(rewards, dtype=torch.float32)
        self.learn(drawn, r, targets)
        return {"mean": float(r.mean()), "max": float(r.max())}

    def sample_episode(self, obs: dict) -> tuple[dict, dict, dict]:
        """Every agent's draw for one episode's observations ``obs`` (agent -> observation),
        in agent order: ``(inputs, latent choices, actions)``, each by agent. The one sampling
        step, of :meth:`generation` and of :meth:`ask`."""
        xs, zs, acts = {}, {}, {}
        for ag in self.agents:
            x = self.torch.as_tensor(obs[ag])[None]
            z = self.policies[ag].sample(x, self.gen)
            xs[ag], zs[ag] = x, z
            acts[ag] = self.policies[ag].actions(z)[0]
        return xs, zs, acts

    def learn(self, drawn: list[tuple[dict, dict]], rewards, targets) -> None:
        """The one learning step, of :meth:`generation` and of :meth:`tell`: every agent's
        risk-seeking update on its own inputs and choices of the episodes ``drawn`` (per
        episode ``(inputs, choices)`` by agent) with the team ``rewards``."""
        torch, a = self.torch, self.args
        for ag in self.agents:
            risk_seeking_update(self.policies[ag], self.opts[ag],
                                torch.cat([xs[ag] for xs, _ in drawn]),
                                torch.cat([zs[ag] for _, zs in drawn]), rewards, targets, a,
                                entropy_coef(a, self.episodes))

    # ---- the Designer interface (swarm_chem_env.design.designers) -------------------------
    @property
    def note(self) -> str | None:
        """Why :meth:`ask` stopped before the ledger's budget, if it did."""
        return self.ledger.note

    def ask(self, k: int) -> list[Candidate] | None:
        """``k`` joint actions drawn for the one target, each as ``(class id, canonical
        Constraints)``; the distinct classes among them not evaluated yet (``[]``: none), None
        once the ledger's budget is spent. Needs one target (one ``ValueError`` otherwise)."""
        k = check_int("k", k, min=1)
        if self.ledger.done():
            return None
        if len(self.targets) != 1:
            raise ValueError(f"ask: expected one target (a designer proposes classes of one "
                             f"target), found {[t.spec for t in self.targets]}; fix: train "
                             f"them with generation(g) instead")
        obs, _ = self.env.reset(seed=0, options={"target": self.targets[0].spec})
        draws = [self.sample_episode(obs) for _ in range(k)]
        self._asked = [(xs, zs) for xs, zs, _ in draws]
        return self.ledger.offer([self.class_of(acts) for _, _, acts in draws])

    def tell(self, evaluations: Sequence) -> None:
        """The evaluations (:class:`~swarm_chem_env.design.search.Evaluation`) of the classes
        last asked for: tallied (one episode per seed, charged to :attr:`episodes`), then
        :meth:`learn` on every sample whose class has a value, rewarded with its class's mean
        score (the ``reward`` option)."""
        if self._asked is None:
            raise RuntimeError("tell(): expected a batch asked for, found none; fix: call "
                               "ask(k) first")
        drawn, self._asked = self._asked, None
        fresh, samples = self.ledger.told(evaluations)
        spec = self.targets[0].spec
        for ev in fresh:
            self.episodes += record_evaluation(self.classes, spec, ev)
            self.iterations += sum(int(r.iterations) for r in ev.results)
        if samples:
            r = self.torch.tensor([float(getattr(ev, self.args.reward)) for _, ev in samples],
                                  dtype=self.torch.float32)
            self.learn([drawn[i] for i, _ in samples], r, [spec] * len(samples))

    def class_of(self, actions: dict) -> Candidate:
        """``(class id, canonical Constraints)`` of the agents' rows ``actions`` joined."""
        d = self.env.design
        joint = np.concatenate([np.asarray(actions[ag], np.int64) for ag in self.agents])
        c = d.constraints_of(joint, checked=True)
        return action_id(c, d.max_bond), c

    def proposals(self) -> dict[str, dict]:
        return best_classes(self.classes)


def main(argv=None) -> dict:
    """Train; returns the summary (the last stdout line, JSON, as rspg_bond_design.py's)."""
    return run(IndependentLearners, "marl_bond_design.py", argv)

