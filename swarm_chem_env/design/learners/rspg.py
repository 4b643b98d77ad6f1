"""Risk-seeking policy gradient on ``swarm_chem_env/BondDesign-v0``: a learner that designs bond
constraints at the cost of a search.

The design problem with one decision per episode is a contextual bandit whose objective is the
*best* setting found, not the average episode. PPO (``train/ppo_bond_design.py``) maximises the
average and reports its deterministic mode, which on CH₄ and the polyamines collapsed onto a
setting one capacity short. This learner follows deep symbolic regression's **risk-seeking
policy gradient** (Petersen et al., ICLR 2021), built for exactly this best-of objective:

* the policy is one categorical per MultiDiscrete entry (per species ``[bound − 1,
  orbitals…]``), their logits a linear map (``--hidden 0``, the default) or a small tanh MLP of
  the env's observation — the target descriptor, so a list of targets makes it
  goal-conditioned;
* each generation samples ``--batch`` settings and runs them as one compiled swarm batch
  (:class:`~swarm_chem_env.design.vector.BondDesignVectorEnv`); the batch's episodes start
  from one swarm (``--common-seed``: common random numbers, so the batch ranks settings and
  not initial states), a new one every generation;
* only the episodes at or above the batch's ``1 − ε`` reward quantile (``--risk``, per target)
  are reinforced, with advantage ``r − q``: the gradient pushes the upper tail, the quantity
  a designer keeps; ``--update-steps`` Adam steps per generation with an entropy bonus that
  falls linearly from ``--ent-coef`` to ``--ent-final`` over the budget (explore, then settle);
* when ``--restart-patience`` generations in a row draw at most two distinct classes, the
  policy restarts from uniform (the tallies are kept): a converged learner spends the rest of
  its budget on a new basin instead of re-running its proposal;
* with ``--rescore N`` its last N generations (within the budget) re-run its current best
  ``--batch`` classes on new swarms instead of sampling, so that a class scored once by luck
  does not become the proposal; with ``--rescore-iterations M`` (a multiple of
  ``--iterations``) they run M iterations each and the proposal is ranked by them alone —
  search with short, cheap episodes, decide at full length (each counts M / iterations
  episodes of the budget);
* the **proposal** is the best class it has sampled, by mean graded score over every episode it
  ran in that class (then mean exact, then episodes) — the same rule the searches use. The
  sampler re-draws its good classes, so a proposal is usually averaged over several seeds.

**Hindsight relabeling** (``--relabel``, a list of targets, one decision): a swarm's end state
can be scored against any target, so every episode is an episode of every target (Andrychowicz et
al., *Hindsight Experience Replay*, NeurIPS 2017): it is tallied under each training target and
reinforced for each, with that target's observation and relabeled reward (the quantile per
target over the whole batch). The end states go to ``outcomes.npz``
(:func:`load_outcomes`), the learner's memory: :func:`relabeled_classes` scores them against a
target it never trained on — a goal-conditioned value per class, with no new simulation
(``benchmarks/design_amortised.py``).

**Changes during the run** (``--decisions D``, the paper's future work): an episode is D
decisions of ``--iterations`` iterations each on one swarm, and its reward is the score after
the last one. The policy draws every decision; ``--inputs closed`` (the default) feeds it the
env's observation at that moment (the census, the setting in force, the scores, the time: a
closed-loop schedule), ``--inputs open`` only which decision it is (an open-loop schedule, the
baseline). An episode's log-probability is the sum over its decisions. The proposal is then the
best *schedule* sampled (one class per decision), by the same rule.

Ablations kept as options (``docs/results/design_learners/``): ``--policy paired`` (a "may
bond" coin per species pair, then capacities), ``--credit class`` (equivalent values of an
entry share the reinforcement), ``--explore`` (a fraction of uniform draws per batch).

**As a designer** (:class:`~swarm_chem_env.design.designers.Designer`): ``ask(k)`` draws k
samples of the policy for its one target and returns the distinct canonical classes among them
not evaluated yet (the latent choices stay inside); ``tell(evaluations)`` tallies the
:class:`~swarm_chem_env.design.search.Evaluation` objects of those classes and takes the
risk-seeking update (and the restart rule) on every sample of the batch, each rewarded with its
class's mean score (a sample in a class evaluated before gets that value again, free). This is
how ``swarm-chem design search --method rspg`` drives it (:func:`search_designer`: the search's
cache, executor and budget evaluate). The learner's own training loop
(:meth:`Learner.generation`) is the same round with the evaluation done on its vector env: the
same sampling step (:meth:`Learner.sample_batch`) and the same learning step
(:meth:`Learner.learn`). Schedules (``--decisions`` > 1), hindsight relabeling and composition
designs only train through ``generation``: ``ask`` proposes one decision's classes of one
target and refuses them.

Every episode is simulated and charged (no cache); ``--budget`` counts episodes of
``--iterations`` iterations, so ``budget × iterations`` is the run's simulated cost, the same
unit as ``swarm-chem design search --budget``.

Usage (from the repository root)::

    .venv/bin/python train/rspg_bond_design.py --target C2H8N2 --budget 448 --seed 1 \\
        --out runs/rspg_c2h8n2

Outputs in ``--out``: ``progress.csv`` (one row per generation: episodes, simulated
iterations, batch mean and max graded, best class's mean graded and exact so far, wall time),
``policy.pt`` (the torch state dict with the options), ``summary.json``; the last stdout line is
the summary: ``{"target", "targets", "species", "budget", "episodes", "iterations",
"proposal": {"bound", "orbitals", "class_id", "graded", "exact", "episodes"}, "per_target":
{target: proposal}, "checkpoints": {episodes: {target: proposal}}, "wall_time_s"}`` —
``checkpoints`` holds the proposal the learner would have made had it stopped after each of
``--checkpoints`` episodes (a prefix of the same run).

Determinism: the sampler draws from a ``torch.Generator`` seeded with ``--seed``, the swarms
from ``reset(seed=...)``; the same command gives the same run.
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..._checks import check_int
from ...experiments.cache import portable
from ..canonical import action_id
from ..designers import Candidate, SampleLedger
from ..tally import TallyEntry, TallyKey, best_classes, ranked_keys, record, record_evaluation
from .options import DesignEnvArgs, env_kwargs, parse_args

__all__ = ["TRAIN_SEED_BASE", "Args", "Learner", "Policy", "entropy_coef", "greedy_episodes",
           "load_outcomes", "load_policy", "main", "policy_inputs", "relabeled_classes",
           "risk_seeking_update", "run", "save_outcomes", "search_designer"]

#: training episodes are seeded from here on (fresh-seed evaluations use 10 000 + k)
TRAIN_SEED_BASE = 1_000_000


@dataclass
class Args(DesignEnvArgs):
    """Command-line arguments (``--budget`` for ``budget``, ...); the env's options are
    :class:`~swarm_chem_env.design.learners.options.DesignEnvArgs`."""

    budget: int = field(default=448, metadata={"help": "episodes to train for", "min": 1})
    batch: int = field(default=8, metadata={
        "help": "episodes per generation (one compiled swarm batch)", "min": 2})
    learning_rate: float = field(default=0.05, metadata={"help": "Adam learning rate"})
    risk: float = field(default=0.25, metadata={
        "help": "epsilon: reinforce the episodes in the top epsilon quantile of a batch"})
    ent_coef: float = field(default=0.1, metadata={
        "help": "entropy bonus at the start; it falls linearly to --ent-final at the budget"})
    ent_final: float = field(default=0.01, metadata={"help": "entropy bonus at the budget"})
    update_steps: int = field(default=4, metadata={
        "help": "Adam steps per generation", "min": 1})
    hidden: int = field(default=0, metadata={
        "help": "0: logits linear in the observation; > 0: one tanh hidden layer", "min": 0})
    policy: str = field(default="flat", metadata={
        "help": "paired: a 'may bond' coin per species pair, then capacities; flat: one "
                "categorical per action entry", "choices": ("paired", "flat")})
    common_seed: bool = field(default=True, metadata={
        "help": "the episodes of a generation start from one swarm (common random numbers: "
                "the batch ranks settings, not initial states); a new swarm every generation"})
    explore: float = field(default=0.0, metadata={
        "help": "fraction of each batch drawn uniformly instead of from the policy"})
    credit: str = field(default="raw", metadata={
        "help": "class: reinforce a setting's canonical class (equivalent values share the "
                "credit; flat policy); raw: the values drawn", "choices": ("class", "raw")})
    inputs: str = field(default="closed", metadata={
        "help": "what the policy sees at each decision: closed: the env's observation (target, "
                "census, setting in force, scores, time); open: only which decision it is (a "
                "time-only schedule)", "choices": ("closed", "open")})
    episode_reward: str = field(default="last", metadata={
        "help": "with several decisions, an episode's reward (and its tally): last: the score "
                "after the last decision (a shape at the end); mean: the mean of the decisions' "
                "scores (every window counts alike: a bridge after each anchor move)",
        "choices": ("last", "mean")})
    rescore: int = field(default=0, metadata={
        "help": "after training, this many more generations (charged, within the budget) each "
                "re-run the current best --batch classes of each target on one new swarm, so "
                "that a proposal is not a single lucky episode (0: off)", "min": 0})
    rescore_iterations: int | None = field(default=None, metadata={
        "help": "iterations of each re-scoring episode (default: --iterations); a multiple of "
                "--iterations, each counting that many episodes of the budget; when longer, "
                "the proposal is ranked by the re-scoring episodes alone", "min": 1})
    relabel: bool = field(default=False, metadata={
        "help": "hindsight relabeling (one decision, several targets): every episode's end "
                "state is scored against every target, tallied under each and reinforced for "
                "each (its observation, its relabeled reward); the end states are kept in "
                "outcomes.npz, so a target not trained on can be scored on them later"})
    restart_patience: int = field(default=3, metadata={
        "help": "restart from the uniform policy after this many generations in a row with "
                "at most 2 distinct classes in the batch (0: never)", "min": 0})
    checkpoints: str = field(default="112", metadata={
        "help": "comma-separated episode counts at which to record the proposal"})
    seed: int = field(default=1, metadata={"help": "seed of everything", "min": 0})
    out: str = field(default="runs/rspg_bond_design", metadata={"help": "output directory"})
    torch_threads: int = field(default=1, metadata={"help": "torch threads", "min": 1})


class Policy:
    """Categoricals over a design action, logits linear in (or a tanh MLP of) the observation.

    ``paired`` (the default) samples the zero pattern first: per unordered species pair {i, k}
    one "may bond" coin, then, where it came up, the two capacities i→k and k→i in
    1..max_bond; with ``flat`` every MultiDiscrete entry is its own categorical. The
    canonical form zeroes a capacity whose reverse is zero (:mod:`swarm_chem_env.design.
    canonical`), so a flat policy must move two entries at once to open a bond type that a
    paired one opens with one coin — the step TPE's C₂H₆N₂ needs to become C₂H₈N₂.
    """

    def __init__(self, obs_size: int, S: int, max_bond: int, hidden: int, kind: str, torch,
                 rows: int | None = None, prefix: tuple[int, ...] = ()):
        self.torch, self.S, self.mb, self.kind = torch, S, max_bond, kind
        nn = torch.nn
        if prefix and kind != "flat":
            raise ValueError("--composition needs --policy flat (the composition entries are "
                             "categoricals in front of the constraints)")
        if kind == "flat":  # ``rows`` species rows of the action (default: all S), after the
            # ``prefix`` entries (a composition part) when the action has them
            self.sizes = list(prefix) + ([max_bond] + [max_bond + 1] * S) * (
                S if rows is None else rows)
        else:
            self.pairs = [(i, k) for i in range(S) for k in range(i, S)]
            # bounds (S), pair coins (P), capacities i->k in 1..max_bond (S*S)
            self.sizes = [max_bond] * S + [2] * len(self.pairs) + [max_bond] * (S * S)
        out = sum(self.sizes)
        if hidden:
            self.net = nn.Sequential(nn.Linear(obs_size, hidden), nn.Tanh(),
                                     nn.Linear(hidden, out))
        else:
            self.net = nn.Sequential(nn.Linear(obs_size, out))
        last = self.net[-1]
        nn.init.zeros_(last.weight)  # every choice equally likely at the start
        nn.init.zeros_(last.bias)

    def sample(self, obs, generator):
        """(B, heads) latent choices."""
        torch = self.torch
        with torch.no_grad():
            logits = torch.split(self.net(obs), self.sizes, dim=1)
            cols = [torch.multinomial(torch.softmax(lg, 1), 1, generator=generator)
                    for lg in logits]
        return torch.cat(cols, 1)

    def mode(self, obs):
        """(B, heads) latent choices: every categorical's most likely value (the policy's
        one-shot proposal for each observation; ties go to the smaller value)."""
        torch = self.torch
        with torch.no_grad():
            logits = torch.split(self.net(obs), self.sizes, dim=1)
            return torch.cat([lg.argmax(1, keepdim=True) for lg in logits], 1)

    def most_likely(self, obs_row, k: int):
        """(k, heads) latent choices: the k most probable joint choices for one observation
        ``obs_row`` (1, obs_size), most probable first. The heads are independent, so a beam of
        width k over them is exact: every prefix of a top-k choice is a top-k prefix."""
        torch = self.torch
        with torch.no_grad():
            logps = [torch.log_softmax(lg[0], 0)
                     for lg in torch.split(self.net(obs_row), self.sizes, dim=1)]
        beam = [(0.0, [])]
        for lp in logps:
            beam = sorted(((s + float(lp[v]), z + [v]) for s, z in beam
                           for v in range(len(lp))), key=lambda t: -t[0])[:k]
        return torch.tensor([z for _, z in beam], dtype=torch.long)

    def actions(self, latent) -> np.ndarray:
        """The env's MultiDiscrete actions of latent choices."""
        z = latent.numpy()
        if self.kind == "flat":
            return z.copy()
        S, P = self.S, len(self.pairs)
        act = np.zeros((len(z), S, S + 1), np.int64)
        act[:, :, 0] = z[:, :S]
        caps = z[:, S + P:].reshape(-1, S, S) + 1
        for p, (i, k) in enumerate(self.pairs):
            on = z[:, S + p]
            act[:, i, 1 + k] = on * caps[:, i, k]
            act[:, k, 1 + i] = on * caps[:, k, i]
        return act.reshape(len(z), -1)

    def logp_entropy(self, obs, latent, credit: str = "raw"):
        """Log-probability of the latent choices and the entropy. ``credit="class"`` (flat
        policy, every species row) scores the choice's canonical class instead: an entry
        whose value the canonical form ignores counts as the set of values it cannot tell
        apart (:meth:`class_sets`), so equivalent choices share the reinforcement."""
        torch = self.torch
        lp = torch.zeros(len(latent))
        ent = torch.zeros(len(latent))
        sets = self.class_sets(latent) if credit == "class" else None
        used = torch.ones(latent.shape, dtype=torch.bool)
        if self.kind == "paired":  # a capacity counts only where its pair's coin came up
            S, P = self.S, len(self.pairs)
            for p, (i, k) in enumerate(self.pairs):
                off = latent[:, S + p] == 0
                used[:, S + P + i * S + k] &= ~off
                used[:, S + P + k * S + i] &= ~off
        for j, lg in enumerate(torch.split(self.net(obs), self.sizes, dim=1)):
            ls = torch.log_softmax(lg, 1)
            if sets is None:
                term = ls.gather(1, latent[:, j:j + 1]).squeeze(1)
            else:
                term = torch.logsumexp(ls.masked_fill(~sets[j], -torch.inf), 1)
            lp = lp + torch.where(used[:, j], term, 0.0)
            ent = ent - (ls.exp() * ls).sum(1)
        return lp, ent

    def class_sets(self, latent) -> list:
        """Per action entry, a (B, n_j) mask of the values equivalent to the one chosen given
        the other entries (the canonical rules of :mod:`swarm_chem_env.design.canonical`):
        a capacity towards a type with none back: every value; a capacity at or above its
        bound: every value from the bound up; a bound above the usable capacity + 1: every
        bound from there up; otherwise the value itself."""
        torch = self.torch
        if self.kind != "flat" or len(self.sizes) != self.S * (self.S + 1):
            raise ValueError("class credit needs the flat policy over every species row")
        S, mb = self.S, self.mb
        z = latent.numpy().reshape(-1, S, S + 1)
        B = len(z)
        bound = z[:, :, 0] + 1
        caps = z[:, :, 1:]
        inert = caps.transpose(0, 2, 1) == 0  # [b, i, k]: k has no capacity towards i
        eff = np.where(inert, 0, np.minimum(caps, bound[:, :, None]))
        usable = eff.sum(2)
        sets = []
        for i in range(S):
            m = np.zeros((B, mb), bool)
            top = bound[:, i] >= usable[:, i] + 1
            for b in range(B):
                if top[b]:
                    m[b, usable[b, i]:] = True
                else:
                    m[b, bound[b, i] - 1] = True
            sets.append(m)
            for k in range(S):
                m = np.zeros((B, mb + 1), bool)
                for b in range(B):
                    c = caps[b, i, k]
                    if inert[b, i, k]:
                        m[b, :] = True
                    elif c >= bound[b, i]:
                        m[b, bound[b, i]:] = True
                    else:
                        m[b, c] = True
                sets.append(m)
        return [torch.as_tensor(m) for m in sets]


def entropy_coef(args, episodes: int) -> float:
    """The entropy bonus after ``episodes`` of the budget: linear from ``ent_coef`` to
    ``ent_final`` (explore early, settle late)."""
    f = min(1.0, episodes / max(1, args.budget))
    return args.ent_coef + f * (args.ent_final - args.ent_coef)


def risk_seeking_update(policy: Policy, opt, obs, latent, rewards, targets, args,
                        ent_coef: float) -> None:
    """The risk-seeking step: reinforce the episodes at or above their target's 1 − ε reward
    quantile in the batch with advantage r − q (the rest get 0); ``update_steps`` Adam steps
    on −Σ A·log π / (episodes reinforced) − ent_coef · entropy. ``obs`` and ``latent`` are one
    decision's tensors, or lists with one per decision (log π sums over them, the entropy is
    their mean)."""
    torch = policy.torch
    steps = list(zip(obs, latent, strict=True)) if isinstance(obs, (list, tuple)) else \
        [(obs, latent)]
    adv = torch.zeros_like(rewards)
    for t in set(targets):
        idx = torch.tensor([k for k, x in enumerate(targets) if x == t])
        r = rewards[idx]
        q = torch.quantile(r, 1.0 - args.risk)
        adv[idx] = torch.where(r >= q, r - q, torch.zeros_like(r))
    top = (adv > 0).sum().clamp(min=1)
    whole = policy.kind == "flat" and len(policy.sizes) == policy.S * (policy.S + 1)
    credit = args.credit if whole else "raw"  # class credit needs every species row
    for _ in range(args.update_steps):
        lp, ent = 0.0, 0.0
        for x, z in steps:
            lp_d, ent_d = policy.logp_entropy(x, z, credit)
            lp, ent = lp + lp_d, ent + ent_d
        ent = ent / len(steps)
        loss = -(adv * lp).sum() / top - ent_coef * ent.mean()
        opt.zero_grad()
        loss.backward()
        opt.step()


def policy_inputs(obs, d: int, decisions: int, inputs: str, torch):
    """What the policy sees at decision ``d``: the observations (``closed``) or, for an
    open-loop schedule, the one-hot of d (``open``), as a (B, ·) float tensor."""
    if inputs == "closed":
        return torch.as_tensor(obs)
    x = torch.zeros((len(obs), decisions))
    x[:, d] = 1.0
    return x


def greedy_episodes(policy, env, seeds, inputs: str) -> list[dict]:
    """Run the policy's most likely choice at every decision (:meth:`Policy.mode`: in closed
    loop it reacts to each swarm) on a :class:`~swarm_chem_env.design.vector.
    BondDesignVectorEnv` whose sub-envs start from ``seeds``; every sub-env's last info, with
    ``"schedule"``: the setting of each decision."""
    torch = policy.torch
    obs, _ = env.reset(seed=list(seeds))
    D = env.envs[0].decisions
    steps = []
    for d in range(D):
        res = env.decide(policy.actions(policy.mode(policy_inputs(obs, d, D, inputs, torch))))
        obs = np.stack([r[0] for r in res])
        steps.append([r[4] for r in res])
    return [{**steps[-1][k], "schedule": [{"bound": s[k]["bound"], "orbitals": s[k]["orbitals"],
                                           "class_id": s[k]["class_id"]} for s in steps]}
            for k in range(len(seeds))]


class Learner:
    """The risk-seeking policy-gradient learner over a :class:`BondDesignVectorEnv` (or, for
    bridge targets, a :class:`~swarm_chem_env.design.bridge_env.BridgeDesignVectorEnv`); a
    :class:`~swarm_chem_env.design.designers.Designer` (:meth:`ask`, :meth:`tell`, ``note``)
    whose budget is its :attr:`ledger`'s (none unless :func:`search_designer` built it)."""

    def __init__(self, args: Args, kwargs: dict):
        import torch

        from swarm_chem_env.design.make import design_vector_env

        self.args = args
        self.torch = torch
        torch.manual_seed(args.seed)
        self.env = design_vector_env(args.batch, **kwargs)
        first = self.env.envs[0]
        self.decisions = first.decisions
        obs_size = (self.env.single_observation_space.shape[0] if args.inputs == "closed"
                    else self.decisions)
        nvec = [int(x) for x in self.env.single_action_space.nvec]
        prefix = tuple(nvec[:len(nvec) - first.S * (first.S + 1)])  # a composition part
        self.policy = Policy(obs_size, first.S, first.max_bond, args.hidden, args.policy,
                              torch, prefix=prefix)
        self.opt = torch.optim.Adam(self.policy.net.parameters(), lr=args.learning_rate)
        self.gen = torch.Generator().manual_seed(args.seed)
        self.classes: dict[TallyKey, TallyEntry] = {}  # the tally (:mod:`..tally`)
        self.episodes = 0
        self.iterations = 0
        self.config, self.targets = first.config, first.targets
        self.prefix = prefix
        self._converged = 0
        self.restarts = 0
        self.ledger = SampleLedger("rspg")  # the Designer's bookkeeping (ask / tell)
        self._asked = None  # the last batch asked: (inputs, latent choices)
        self._decision_obs: dict[str, np.ndarray] = {}
        # re-scoring at another length: its own env, its own tallies (the proposal's ranking)
        self.rescore_env, self.rescored = self.env, None
        longer = args.rescore_iterations
        if args.rescore and longer is not None and longer != kwargs.get("iterations"):
            self.rescore_env = design_vector_env(args.batch, **{**kwargs, "iterations": longer})
            self.rescored = {}
        self.relabel: list[str] | None = None  # the targets every episode is scored against
        self.outcomes: list[dict] | None = None
        if args.relabel:
            self._init_relabel(first, prefix)

    def _init_relabel(self, first, prefix) -> None:
        """Check that hindsight relabeling applies; each target's decision observation."""
        if self.decisions != 1 or prefix or any(t.scored_on != "state" for t in self.targets):
            raise ValueError(
                f"relabel: expected one decision per episode, molecule targets and no "
                f"composition part, found decisions={self.decisions}, targets "
                f"{[t.spec for t in self.targets]}{', a composition' if prefix else ''}; fix: "
                f"drop --relabel (or --decisions/--composition)")
        if self.args.inputs != "closed":
            raise ValueError("relabel: the policy must see the target (--inputs closed); "
                             "fix: drop --inputs open")
        self.relabel = list(dict.fromkeys(t.spec for t in self.targets))
        # one decision: the observation is the target's descriptor and the swarm's counts
        # before any bond, the same for every swarm (checked at each generation)
        self.target_obs = {t: self.decision_obs(t) for t in self.relabel}
        self.outcomes = []

    def state_dict(self) -> dict:
        return self.policy.net.state_dict()

    def generation(self, g: int) -> dict:
        """One batch on the learner's own env: the Designer's round with the evaluation done
        here — :meth:`sample_batch` (the draw :meth:`ask` makes) at every decision, the episodes
        run on the vector env and tallied, then :meth:`learn` (what :meth:`tell` does: the
        risk-seeking update and the restart rule). Schedules (several decisions) and hindsight
        relabeling (its relabeled update, then the same restart rule) are this loop's own.
        Returns the batch's figures."""
        obs = self.reset(g)
        xs, zs, steps = [], [], []
        for d in range(self.decisions):
            x = policy_inputs(obs, d, self.decisions, self.args.inputs, self.torch)
            z, acts = self.sample_batch(x)
            res = self.env.decide(acts)
            obs = np.stack([r[0] for r in res])
            xs.append(x)
            zs.append(z)
            steps.append([r[4] for r in res])
        keys = self._record(steps)
        rewards = self.torch.tensor([self._score(s) for s in zip(*steps, strict=True)],
                                    dtype=self.torch.float32)
        if self.relabel is None:
            restart = self.learn(xs, zs, rewards, [i["target"] for i in steps[-1]], keys)
        else:
            self._relabeled_update(xs[0], zs[0], steps[-1])
            restart = self._restart_rule(keys)
        return {"mean": float(rewards.mean()), "max": float(rewards.max()),
                "restart": restart}

    def _relabeled_update(self, x, z, infos: list[dict]) -> None:
        """Hindsight: every episode (inputs ``x``, choices ``z``, last infos ``infos``) scored
        against every training target, tallied, and reinforced for each with that target's
        observation and relabeled reward."""
        self._check_obs(x, infos)
        R = self._hindsight(self.env, infos, self.classes)
        torch, B = self.torch, len(infos)
        xr = torch.cat([torch.as_tensor(np.repeat(self.target_obs[t][None], B, 0))
                        for t in self.relabel])
        self.update([xr], [z.repeat(len(self.relabel), 1)],
                    torch.as_tensor(R.ravel(), dtype=torch.float32),
                    [t for t in self.relabel for _ in range(B)])

    def sample_batch(self, x):
        """The policy's draw for the inputs ``x`` (one row per episode): ``(latent choices, env
        actions)``. The one sampling step, of :meth:`generation` and of :meth:`ask`."""
        z = self.draw(x)
        return z, self.policy.actions(z)

    def learn(self, xs, zs, rewards, targets, keys) -> bool:
        """The one learning step of a batch, of :meth:`generation` and of :meth:`tell`: the
        risk-seeking update on the inputs ``xs`` and latent choices ``zs`` (one tensor per
        decision) with ``rewards`` (per episode, ``targets`` its target), then the restart rule
        on the episodes' classes ``keys``. Returns whether the policy restarted."""
        self.update(xs, zs, rewards, targets)
        return self._restart_rule(keys)

    def _restart_rule(self, keys) -> bool:
        """Restart after ``restart_patience`` batches in a row with at most 2 distinct classes
        (``keys``: the batch's classes or schedules)."""
        self._converged = self._converged + 1 if len(set(keys)) <= 2 else 0
        restart = bool(self.args.restart_patience) and \
            self._converged >= self.args.restart_patience
        if restart:
            self.restart()
        return restart

    # ---- the Designer interface (swarm_chem_env.design.designers) -------------------------
    @property
    def note(self) -> str | None:
        """Why :meth:`ask` stopped before the ledger's budget, if it did."""
        return self.ledger.note

    def ask(self, k: int) -> list[Candidate] | None:
        """``k`` samples of the policy for its one target (:meth:`decision_obs`), each as
        ``(class id, canonical Constraints)``; returns the distinct classes among them not
        evaluated yet (:class:`~swarm_chem_env.design.designers.SampleLedger`; ``[]``: every
        sample fell in an evaluated class), None once the budget is spent. Needs one decision,
        one target, no composition part and no relabeling (one ``ValueError`` otherwise)."""
        k = check_int("k", k, min=1)
        if self.ledger.done():
            return None
        x = self._designer_inputs(k)
        z, acts = self.sample_batch(x)
        self._asked = (x, z)
        return self.ledger.offer([self.class_of(a) for a in acts])

    def tell(self, evaluations: Sequence) -> None:
        """The evaluations (:class:`~swarm_chem_env.design.search.Evaluation`) of the classes
        last asked for: tallied (:func:`~swarm_chem_env.design.tally.record_evaluation`, one
        episode per seed, charged to :attr:`episodes`), then :meth:`learn` on every sample of
        the batch whose class has a value, each rewarded with its class's mean score (the
        ``reward`` option: graded or exact)."""
        if self._asked is None:
            raise RuntimeError("tell(): expected a batch asked for, found none; fix: call "
                               "ask(k) first")
        x, z = self._asked
        self._asked = None
        fresh, samples = self.ledger.told(evaluations)
        spec = self.targets[0].spec
        for ev in fresh:
            self.episodes += record_evaluation(self.classes, spec, ev)
            self.iterations += sum(int(r.iterations) for r in ev.results)
        if not samples:
            return
        torch = self.torch
        idx = torch.tensor([i for i, _ in samples])
        rewards = torch.tensor([float(getattr(ev, self.args.reward)) for _, ev in samples],
                               dtype=torch.float32)
        self.learn([x[idx]], [z[idx]], rewards, [spec] * len(samples),
                   [ev.class_id for _, ev in samples])

    def _designer_inputs(self, k: int):
        """The policy's inputs for ``k`` samples of the one target (checked: a designer
        proposes one decision's classes of one target)."""
        if self.decisions != 1 or self.prefix or self.relabel is not None or \
                len(self.targets) != 1:
            raise ValueError(
                f"ask: expected one decision, one target, no composition part and no "
                f"relabeling, found decisions={self.decisions}, targets "
                f"{[t.spec for t in self.targets]}{', a composition' if self.prefix else ''}"
                f"{', relabel' if self.relabel is not None else ''}; fix: train it with "
                f"generation(g) instead")
        obs = self.decision_obs(self.targets[0].spec)
        return policy_inputs(np.repeat(obs[None], k, 0), 0, 1, self.args.inputs, self.torch)

    def decision_obs(self, target: str) -> np.ndarray:
        """The observation at an episode's one decision for ``target`` (sub-env 0 reset with
        seed 0): the target's descriptor and the swarm's counts before any bond, the same for
        every swarm."""
        if target not in self._decision_obs:
            first = self.env.envs[0]
            self._decision_obs[target] = first.reset(seed=0, options={"target": target})[0]
        return self._decision_obs[target]

    def class_of(self, action) -> Candidate:
        """``(class id, canonical Constraints)`` of an env action, as the env applies it."""
        first = self.env.envs[0]
        c = first.constraints_of(action, checked=True)
        return action_id(c, first.max_bond), c

    def restart(self) -> None:
        """Back to the uniform policy and a fresh optimiser; the tallies (and with them the
        proposal) are kept."""
        last = self.policy.net[-1]
        self.torch.nn.init.zeros_(last.weight)
        self.torch.nn.init.zeros_(last.bias)
        self.opt = self.torch.optim.Adam(self.policy.net.parameters(),
                                         lr=self.args.learning_rate)
        self._converged = 0
        self.restarts += 1

    def reset(self, g: int):
        """Generation ``g``'s fresh swarms: their observations (B, obs_size)."""
        a = self.args
        base = TRAIN_SEED_BASE * (a.seed + 1) + g * a.batch
        seeds = [base] * a.batch if a.common_seed else [base + k for k in range(a.batch)]
        return self.env.reset(seed=seeds)[0]

    def sample(self, g: int):
        """Generation ``g``'s fresh swarms and the policy's first decision for them: (inputs,
        latent choices)."""
        x = policy_inputs(self.reset(g), 0, self.decisions, self.args.inputs, self.torch)
        return x, self.draw(x)

    def draw(self, x):
        """The policy's latent choices for inputs ``x`` (with ``--explore``, some uniform)."""
        a = self.args
        z = self.policy.sample(x, self.gen)
        n = int(round(a.explore * len(x)))
        if n:  # off-policy exploration: uniform draws (reinforced like any other episode)
            hi = self.torch.tensor(self.policy.sizes)
            u = self.torch.rand((n, len(hi)), generator=self.gen)
            z[:n] = (u * hi).long().clamp(max=hi - 1)
        return z

    def _score(self, sched: tuple[dict, ...]) -> float:
        """An episode's reward from its decisions' infos: the last decision's score, or with
        ``--episode-reward mean`` the mean of them all."""
        key = self.args.reward
        if self.args.episode_reward == "mean":
            return float(np.mean([i[key] for i in sched]))
        return float(sched[-1][key])

    def _tallied(self, sched: list[dict]) -> dict:
        """The info an episode is tallied by: its last decision's, with ``--episode-reward
        mean`` its scores replaced by the decisions' means."""
        if self.args.episode_reward != "mean":
            return sched[-1]
        return {**sched[-1], "graded": float(np.mean([i["graded"] for i in sched])),
                "exact": float(np.mean([i["exact"] for i in sched]))}

    def _record(self, steps: list[list[dict]], into: dict | None = None) -> list:
        """Tally every episode of a batch (``steps[d][k]``: episode k's info after decision d)
        into ``into`` (default: the training tallies) and charge its iterations; returns each
        episode's class (D = 1) or schedule."""
        keys = []
        tally = self.classes if into is None else into
        for k in range(len(steps[0])):
            sched = [s[k] for s in steps]
            record(tally, self._tallied(sched), sched if self.decisions > 1 else None)
            self.iterations += sum(int(i["iterations"]) for i in sched)
            keys.append(tuple(int(i["class_id"]) for i in sched))
        self.episodes += len(steps[0])
        return keys

    def _check_obs(self, x, infos) -> None:
        """Relabeling assumes each episode's observation is its target's (see
        :meth:`_init_relabel`); say so if the env ever breaks that."""
        for k, info in enumerate(infos):
            if not np.array_equal(x[k].numpy(), self.target_obs[info["target"]]):
                raise RuntimeError(f"relabel: episode {k}'s observation is not its target "
                                   f"{info['target']!r}'s decision observation")

    def _hindsight(self, env, infos: list[dict], into: dict) -> np.ndarray:
        """Score every episode's end state (``env``'s sub-envs, infos ``infos``) against every
        training target: tallied into ``into`` under the targets other than its own (its own
        was tallied from the env), kept in :attr:`outcomes`. Returns the (targets, episodes)
        rewards."""
        from swarm_chem_env.design.targets import score_many

        syms, key = self.config.symbols, self.args.reward
        R = np.zeros((len(self.relabel), len(infos)))
        for k, info in enumerate(infos):
            st = env.envs[k].sim.state
            scs = score_many(self.relabel, st.species, st.bonds, st.bond_counts, st.bounded,
                             syms)
            for j, (t, sc) in enumerate(zip(self.relabel, scs, strict=True)):
                R[j, k] = sc.graded if key == "graded" else sc.exact
                if t != info["target"]:
                    record(into, {**info, "target": t, "graded": sc.graded, "exact": sc.exact})
            self.outcomes.append({
                "class_id": int(info["class_id"]), "bound": list(info["bound"]),
                "orbitals": [list(r) for r in info["orbitals"]],
                "iterations": int(info["iterations"]), "target": info["target"],
                "species": st.species.copy(), "bonds": st.bonds.copy(),
                "bond_counts": st.bond_counts.copy(), "bounded": st.bounded.copy()})
        return R

    def update(self, obs, acts, rewards, targets) -> None:
        risk_seeking_update(self.policy, self.opt, obs, acts, rewards, targets, self.args,
                            entropy_coef(self.args, self.episodes))

    def rescore(self, g: int) -> None:
        """One re-scoring generation per target: the ``batch`` best classes (schedules) so far,
        in :func:`best_classes`' order, each run once more on one new common swarm; charged and
        tallied like any episode (with ``--rescore-iterations`` longer than the training
        episodes: run that long, tallied apart). Where fewer than ``batch`` classes were seen,
        the last one fills the batch."""
        from swarm_chem_env.design.canonical import encode_action

        a = self.args
        env = self.rescore_env
        for t in dict.fromkeys(x.spec for x in self.targets):
            keys = ranked_keys(self.classes, t, a.reward)[:a.batch]
            if not keys:
                continue
            keys += [keys[-1]] * (a.batch - len(keys))
            base = TRAIN_SEED_BASE * (a.seed + 1) + g * a.batch
            env.reset(seed=[base] * a.batch, options={"target": t})
            steps = []
            for d in range(self.decisions):
                acts = []
                for k in keys:
                    entry = self.classes[k]
                    b, o = entry.bound, entry.orbitals
                    if entry.design is not None:  # a composition design: its action again
                        acts.append(np.array(entry.design["action"], np.int64))
                        continue
                    bd, od = (b, o) if self.decisions == 1 else (b[d], o[d])
                    acts.append(encode_action(bd, od, env.envs[0].max_bond))
                res = env.decide(np.array(acts))
                steps.append([r[4] for r in res])
            into = self.classes if self.rescored is None else self.rescored
            self._record(steps, into)
            if self.relabel is not None:
                self._hindsight(env, steps[-1], into)

    def proposals(self) -> dict[str, dict]:
        """Per target: the best class (or schedule) sampled so far, ranked by the reward's
        score first (:func:`best_classes`); where longer re-scoring episodes ran, the best of
        those by their scores alone."""
        best = best_classes(self.classes, self.args.reward)
        if self.rescored:
            best.update(best_classes(self.rescored, self.args.reward))
        return best


def search_designer(config, target: str, *, n_classes: int, total: int | None, batch: int,
                    seed: int, budget: int, iterations: int, early_stop: int | None = None,
                    preset: str | None = None, learner=None, name: str = "rspg"):
    """The risk-seeking learner as a search's designer (``search(method="rspg")``): a
    :class:`Learner` (or ``learner``, the class of another one with its signature, e.g. the
    per-species :class:`~.per_species.IndependentLearners`, method ``name``) with the default
    options on the search's swarm ``config`` and ``target`` (a spec), ``batch`` samples per
    ask, seeded with ``seed``, its entropy schedule over the search's ``budget`` (episodes) and
    its ledger sized for ``n_classes`` of the ``total`` classes. Its env is only asked for the
    decision observation and the classes of the actions; the search evaluates. Needs torch."""
    from ..swarm import swarm_key
    from ..targets import objective_class

    learner = Learner if learner is None else learner
    bridge = objective_class(target).scored_on == "run"  # a bridge fixes its swarm
    species = None if bridge else ",".join(f"{s.name}={s.count}" for s in config.species)
    args = Args(target=target, species=species, iterations=iterations, batch=batch, seed=seed,
                budget=budget, max_bond=config.max_bond, early_stop=early_stop)
    kwargs = env_kwargs(args)
    if preset is not None and not bridge:
        kwargs["preset"] = preset
    designer = learner(args, kwargs)
    if swarm_key(designer.config) != swarm_key(config):
        raise ValueError(f"{name}: expected the learner's swarm to be the search's "
                         f"{swarm_key(config)}, found {swarm_key(designer.config)}; fix: pass "
                         f"the search's preset")
    designer.ledger = SampleLedger(name, n_classes, total)
    return designer


def save_outcomes(path, outcomes: list[dict]) -> None:
    """The relabeling learner's memory (:attr:`Learner.outcomes`, one entry per episode) as a
    compressed ``.npz``: ``class_id``, ``bound``, ``orbitals``, ``iterations``, ``target``
    per episode and the end states ``species``, ``bonds``, ``bond_counts``, ``bounded``
    stacked (episodes first)."""
    def stack(key, dtype=None):
        return np.stack([np.asarray(o[key], dtype) for o in outcomes])

    np.savez_compressed(path, class_id=stack("class_id", np.int64), bound=stack("bound", np.int16),
                        orbitals=stack("orbitals", np.int16),
                        iterations=stack("iterations", np.int64),
                        target=np.array([o["target"] for o in outcomes]),
                        species=stack("species", np.int16), bonds=stack("bonds", np.int32),
                        bond_counts=stack("bond_counts", np.int16),
                        bounded=stack("bounded", bool))


def load_outcomes(path) -> dict[str, np.ndarray]:
    """The arrays :func:`save_outcomes` wrote."""
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def relabeled_classes(outcomes: dict, target: str, symbols, iterations: int | None = None
                      ) -> dict:
    """Hindsight: the remembered end states scored against ``target`` (any molecule target,
    trained on or not), tallied per class as :func:`record` does — ``{(target spec, class id):
    [n, Σ graded, Σ exact, bound, orbitals]}``, ready for :func:`best_classes`. With
    ``iterations``, only the episodes of that length."""
    from swarm_chem_env.design.targets import parse_target, score_many

    spec = parse_target(target, tuple(symbols)).spec
    classes: dict = {}
    for e in range(len(outcomes["class_id"])):
        if iterations is not None and int(outcomes["iterations"][e]) != iterations:
            continue
        sc = score_many([spec], outcomes["species"][e], outcomes["bonds"][e],
                        outcomes["bond_counts"][e], outcomes["bounded"][e], symbols)[0]
        record(classes, {"target": spec, "class_id": int(outcomes["class_id"][e]),
                         "bound": outcomes["bound"][e].tolist(),
                         "orbitals": outcomes["orbitals"][e].tolist(),
                         "graded": sc.graded, "exact": sc.exact})
    return classes


def load_policy(path, obs_size: int, S: int, max_bond: int):
    """The trained policy saved in ``policy.pt`` by :func:`run` (one learner's, not the
    per-species learners'), ready for :meth:`Policy.mode` / :meth:`Policy.sample`."""
    import torch

    saved = torch.load(path, weights_only=False)
    a = saved["args"]
    if a.get("inputs") == "open":
        obs_size = a["decisions"]
    policy = Policy(obs_size, S, max_bond, a["hidden"], a["policy"], torch)
    policy.net.load_state_dict(saved["state_dict"])
    return policy


def _rescore_factor(args, parser) -> int:
    """Training episodes' worth of one re-scoring episode (``--rescore-iterations`` /
    ``--iterations``), checked."""
    m = getattr(args, "rescore_iterations", None)
    if m is not None and not getattr(args, "rescore", 0):
        parser.error(f"--rescore-iterations {m}: there is no re-scoring stage; add --rescore N")
    if m is None or m == args.iterations:
        return 1
    if getattr(args, "decide_at_moves", False):
        parser.error("--rescore-iterations: with --decide-at-moves every episode is a whole "
                     "moves run; drop --rescore-iterations")
    if m % args.iterations:
        parser.error(f"--rescore-iterations: expected a multiple of --iterations "
                     f"({args.iterations}), found {m}")
    return m // args.iterations


def main(argv=None) -> dict:
    """Train; returns the summary (also printed as the last stdout line, JSON)."""
    return run(Learner, "rspg_bond_design.py", argv)


def run(make_learner, prog: str, argv=None) -> dict:
    """Parse :class:`Args`, build ``make_learner(args, env kwargs)``, train it to the budget
    writing ``progress.csv``, save its policies and the summary (printed, returned)."""
    args, parser = parse_args(Args, argv, description=__doc__.split("\n\n")[0], prog=prog)
    if not 0.0 < args.risk <= 1.0:
        parser.error(f"--risk: expected a quantile in (0, 1], found {args.risk}")
    factor = _rescore_factor(args, parser)
    try:
        marks = sorted({int(x) for x in args.checkpoints.split(",") if x.strip()})
    except ValueError:
        parser.error(f"--checkpoints: expected comma-separated integers, found "
                     f"{args.checkpoints!r}")
    t0 = time.perf_counter()
    try:
        kwargs = env_kwargs(args)
        import torch

        torch.set_num_threads(args.torch_threads)
        learner = make_learner(args, kwargs)
    except ValueError as exc:
        parser.error(str(exc))
    except ImportError as exc:  # pragma: no cover - the rl extra is missing
        parser.error(f"{exc}; install the rl extra: pip install 'swarm_chem_env[rl]'")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "progress.csv", "w", newline="") as fh:
        checkpoints = _train_to_budget(learner, args, parser, factor, marks, csv.writer(fh),
                                       fh, t0)
    return _save_run(learner, args, out, checkpoints, t0, torch)


def _best_means(props: dict) -> tuple[float, float]:
    """The proposals' mean graded and mean exact scores, averaged over the targets."""
    return (sum(p["graded"] for p in props.values()) / len(props),
            sum(p["exact"] for p in props.values()) / len(props))


def _train_to_budget(learner, args, parser, factor: int, marks, w, fh, t0: float
                     ) -> dict[int, dict]:
    """The generations that fit the budget, then the re-scoring ones, one ``progress.csv``
    row each (writer ``w`` on ``fh``); returns the proposals at the checkpoint marks."""
    checkpoints: dict[int, dict] = {}
    w.writerow(["generation", "episodes", "iterations", "batch_mean_graded",
                "batch_max_graded", "best_graded", "best_exact", "wall_time_s"])
    g = 0
    spare = args.rescore * args.batch * len(dict.fromkeys(t.spec for t in learner.targets))
    spare *= factor
    if spare and not hasattr(learner, "rescore"):
        parser.error("--rescore: this learner has no re-scoring stage; leave it 0")
    if learner.episodes + args.batch + spare > args.budget:
        parser.error(f"--budget: expected at least {args.batch + spare} episodes (one "
                     f"generation of --batch {args.batch}, plus --rescore {args.rescore} x "
                     f"batch x {spare // max(1, args.rescore * args.batch)} target(s)), "
                     f"found {args.budget}")
    while learner.episodes + args.batch + spare <= args.budget:
        figs = learner.generation(g)
        g += 1
        props = learner.proposals()
        bg, bx = _best_means(props)
        wall = time.perf_counter() - t0
        w.writerow([g, learner.episodes, learner.iterations, f"{figs['mean']:.6g}",
                    f"{figs['max']:.6g}", f"{bg:.6g}", f"{bx:.6g}", f"{wall:.3f}"])
        fh.flush()
        for m in marks:
            if learner.episodes <= m < learner.episodes + args.batch:
                checkpoints[m] = props  # the last proposal within m episodes
        print(f"generation {g}  episodes {learner.episodes}  batch mean {figs['mean']:.3f}"
              f"  max {figs['max']:.3f}  best {bg:.3f}  ({wall:.0f} s)", flush=True)
    for _ in range(args.rescore):  # the charged re-scoring generations (budget kept)
        learner.rescore(g)
        g += 1
        bg, bx = _best_means(learner.proposals())
        wall = time.perf_counter() - t0
        w.writerow([g, learner.episodes, learner.iterations, "", "", f"{bg:.6g}",
                    f"{bx:.6g}", f"{wall:.3f}"])
        fh.flush()
        print(f"re-scoring {g}  episodes {learner.episodes}  best {bg:.3f}  ({wall:.0f} s)",
              flush=True)
    return checkpoints


def _save_run(learner, args, out: Path, checkpoints: dict, t0: float, torch) -> dict:
    """``policy.pt``, ``outcomes.npz`` (a relabeling learner's) and ``summary.json``; the
    summary, also printed as the last stdout line."""
    config, targets = learner.config, [t.spec for t in learner.targets]
    species = {s.name: int(s.count) for s in config.species}
    props = learner.proposals()
    # the output folder as a job stores it (repo-relative): no machine path in a checkpoint
    saved_args = {**vars(args), "out": portable(args.out)}
    torch.save({"state_dict": learner.state_dict(), "args": saved_args, "species": species,
                "targets": targets}, out / "policy.pt")
    if getattr(learner, "outcomes", None):
        save_outcomes(out / "outcomes.npz", learner.outcomes)
    summary = {"target": targets[0], "targets": targets, "species": species,
               "budget": args.budget, "episodes": learner.episodes,
               "iterations": learner.iterations, "seed": args.seed,
               "restarts": getattr(learner, "restarts", 0),
               "proposal": props.get(targets[0]), "per_target": props,
               "checkpoints": {str(k): v for k, v in checkpoints.items()},
               "wall_time_s": round(time.perf_counter() - t0, 3)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary), flush=True)
    return summary
