"""``swarm_chem_env/BondDesign-v0``: choose the bond constraints that make a target molecule or shape.

A single-agent Gymnasium env over one swarm run by the paper's controller (the inverse-design
problem of the paper's future work: "which compounds are required to generate a given shape …
define the binding constraints using reinforcement learning and dynamically change these
constraints during execution").

>>> import gymnasium as gym, swarm_chem_env
>>> env = gym.make("swarm_chem_env/BondDesign-v0", target="H2O")      # 24 H + 12 O
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

===================  ============================================================================
Option               Meaning
===================  ============================================================================
``target``           one target (``"H2O"``, ``"ring:6"``, ``"chain:4[C2O2]"``, a mixture
                     ``"H2O:0.5,H2O2:0.5"`` or ``{"H2O": 0.5, ...}``: :mod:`.targets`), or a list
                     of them: one is drawn per episode from the env's generator
                     (goal-conditioned); ``reset(options={"target": T})`` picks one
``species``          ``{"hydrogen": 24, "oxygen": 12}`` or ``"hydrogen=24,oxygen=12"``; default:
                     from the target (:func:`.swarm.design_swarm`); needed for unlabelled shapes,
                     mixtures and lists of targets
``iterations``       simulated iterations per decision (default 1000)
``decisions``        decisions per episode (default 1: choose once; > 1: change the constraints
                     during the run, from the state the previous ones left)
``max_bond``         largest capacity and bound (default 4)
``reward``           ``"graded"`` (default) or ``"exact"`` (:func:`.targets.score`)
``early_stop``       None (default: every iteration runs), or a window w: a decision ends once
                     every robot has been saturated with an unchanged census for w iterations
``composition``      None (default: the swarm of ``species``), or a robot budget N: the
                     designer also chooses how many robots of each species of ``species``
                     (its counts are then ignored) the swarm has, N in all, at least one each;
                     the action grows a composition part (below) and the swarm is built per
                     episode, in an arena of the paper's density for N robots
``dim``              2 (default), or 3: the swarm in the cube of the 3-D presets' density
                     (:func:`.swarm.design_swarm`); everything else is the same
===================  ============================================================================

**Composition part** (with ``composition=N``): S more entries *in front of* the constraints,
a weight w_i in 0..``COMPOSITION_LEVELS`` − 1 per species; the counts are 1 + the largest-
remainder apportionment of N − S robots by the weights (all weights 0: equal shares; ties to
the earlier species), :func:`composition_counts`. Read at the first decision only (the swarm
is built then); later decisions' composition entries are ignored. ``info["composition"]``:
name → count; ``info["action"]``: the raw action.

**Action** — ``MultiDiscrete(action_nvec(S, max_bond))``: per species i in type order,
``[bound_i − 1, orbitals_i,0, ..., orbitals_i,S−1]`` (bound 1..max_bond, capacities
0..max_bond). Every action is legal: the env applies its canonical form
(:mod:`.canonical`: an orbital above the bound acts as the bound, a capacity towards a species
with none back is inert, a bound above the usable capacity never saturates). A species left with
no usable partner simply never bonds. ``env.unwrapped.canonical(action)`` and
``env.unwrapped.class_id(action)`` expose the mapping.

**Observation** — float32 ``Box(0, 1)``, concatenated:

========================  =====  ====================================================================
field                     size   value
========================  =====  ====================================================================
target counts             S      the target formula's (or labelled shape's) count per species / size
target kind               5      one-hot: formula, ring, chain, star, mixture
target size               1      robots per target molecule / N (a mixture: 0)
swarm composition         S      robots per species / N
bound                     S      bound in force / max_bond (0 before the first decision)
orbitals                  S·S    capacities in force / max_bond (0 before the first decision)
molecules by size         12     fraction of robots in molecules of 2, 3, ..., 12, > 12 robots
saturated                 1      fraction of robots saturated
scores                    2      the target's exact and graded scores now
progress                  1      decisions made / decisions
========================  =====  ====================================================================

**Reward** — after each decision's iterations: the target's graded score of the state (or the
exact fraction with ``reward="exact"``), in [0, 1]. ``info``: ``exact``, ``graded``,
``census`` (formula → count of the molecules of :mod:`.targets`), ``bound``/``orbitals``
(canonical, as applied: ``env.unwrapped.applied`` holds them as one
:class:`~swarm_chem_env.Constraints`), ``class_id``, ``iterations`` (simulated, this
decision), ``target``.
The episode terminates after ``decisions`` decisions. The same seed gives the same episode.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .._checks import check_int
from ..physics.constraints import Constraints
from .canonical import action_constraints, action_id, action_nvec, canonical
from .swarm import CHECK_EVERY, DEFAULT_ITERATIONS, advance_episode, design_swarm, parse_species
from .targets import MixtureTarget, molecules, parse_target, score, target_counts

__all__ = ["BondDesignEnv", "COMPOSITION_LEVELS", "SIZE_BINS", "composition_counts"]

SIZE_BINS = 12  # molecules of 2, 3, ..., 12 robots, and > 12
#: weight levels of a composition entry (0..4)
COMPOSITION_LEVELS = 5


def check_action(space, action) -> np.ndarray:
    """``action`` as an array, if it is an element of the MultiDiscrete ``space``: whole
    numbers in range (one clear ``ValueError`` otherwise: the design envs never clip an
    action)."""
    a = np.asarray(action)
    whole = a.dtype.kind in "iub" or (a.dtype.kind == "f" and bool(np.all(a == np.round(a))))
    if not whole or not space.contains(a.astype(np.int64)) or a.shape != (space.shape[0],):
        raise ValueError(f"action: expected an element of {space} (per species [bound - 1, "
                         f"orbitals...]), found {a.tolist()}; fix: sample from "
                         f"env.action_space")
    return a


def composition_counts(weights, budget: int) -> tuple[int, ...]:
    """Robots per species for composition weights: 1 each, plus the largest-remainder
    apportionment of ``budget − S`` by ``weights`` (all 0: equal; ties to the earlier
    species)."""
    w = np.asarray(weights, np.int64)
    S = w.size
    rest = int(budget) - S
    if rest < 0:
        raise ValueError(f"composition: expected a robot budget >= {S} (one per species), "
                         f"found {budget}")
    if w.sum() == 0:
        w = np.ones(S, np.int64)
    quota = rest * w / w.sum()
    base = np.floor(quota).astype(np.int64)
    left = rest - int(base.sum())
    order = sorted(range(S), key=lambda i: (-(quota[i] - base[i]), i))
    for i in order[:left]:
        base[i] += 1
    return tuple(int(1 + b) for b in base)


class ConstraintActions:
    """What both design envs (``BondDesign-v0``, ``BridgeDesign-v0``) say about their actions,
    given their ``constraints_of(action)`` and the ``_applied`` setting of the last decision."""

    @property
    def applied(self) -> Constraints | None:
        """The canonical constraints the last decision applied (None before the first)."""
        return self._applied

    def canonical(self, action) -> tuple[np.ndarray, np.ndarray]:
        """``(bound (S,), orbitals (S, S))``: the canonical setting an action applies (new
        arrays; :meth:`constraints_of` gives it as one value)."""
        c = self.constraints_of(action)
        return c.bound.copy(), c.orbitals.copy()

    def class_id(self, action) -> int:
        """The class id (:func:`.canonical.class_id`) of an action's canonical setting."""
        return action_id(self.constraints_of(action), self.max_bond)


class BondDesignEnv(ConstraintActions, gym.Env):
    """Inverse design of bond constraints (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, target="H2O", species=None, *, iterations: int = DEFAULT_ITERATIONS,
                 decisions: int = 1, max_bond: int = 4, reward: str = "graded",
                 early_stop: int | None = None, preset: str | None = None,
                 composition: int | None = None, render_mode: str | None = None,
                 dim: int = 2):
        targets = list(target) if isinstance(target, (list, tuple)) else [target]
        if not targets:
            raise ValueError("target: expected a target or a non-empty list of targets")
        if len(targets) > 1 and species is None:
            raise ValueError("species: a list of targets needs one swarm for all of them; pass "
                             "species=, e.g. 'hydrogen=24,oxygen=12,carbon=6'")
        self.iterations = check_int("iterations", iterations, min=1)
        self.decisions = check_int("decisions", decisions, min=1)
        self.max_bond = check_int("max_bond", max_bond, min=1)
        if reward not in ("graded", "exact"):
            raise ValueError(f"reward: expected 'graded' or 'exact', found {reward!r}")
        self.reward_kind = reward
        self.early_stop = (None if early_stop is None
                           else check_int("early_stop", early_stop, min=1))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', found {render_mode!r}")
        self.render_mode = render_mode
        self.composition = None
        if composition is not None:
            if species is None:
                raise ValueError("composition: needs species= (the species the designer "
                                 "shares the robots among), e.g. 'oxygen=1,carbon=1'")
            names = list(parse_species(species))
            self.composition = check_int("composition", composition, min=len(names),
                                         fix=f"give at least one robot per species "
                                             f"({len(names)})")
            species = dict(zip(names, composition_counts([0] * len(names),
                                                         self.composition), strict=True))
        self._preset = preset
        self._dim = dim
        self.config = design_swarm(targets[0], species, preset=preset, max_bond=self.max_bond,
                                   dim=dim)
        self._configs = {tuple(s.count for s in self.config.species): self.config}
        c = self.config
        self.symbols = c.symbols
        self.S = c.n_species
        self.N = c.n_robots
        self.counts = np.array([s.count for s in c.species], np.int64)
        self.targets = [parse_target(t, self.symbols) for t in targets]
        for t in self.targets:
            size = 0 if isinstance(t, MixtureTarget) else t.size
            if size > self.N:
                raise ValueError(f"target {t.spec!r} has {size} robots, more than the swarm's "
                                 f"{self.N}; pass a larger species=")
        nvec = action_nvec(self.S, self.max_bond)
        self._nc = 0 if self.composition is None else self.S  # composition entries in front
        if self._nc:
            nvec = np.concatenate([np.full(self.S, COMPOSITION_LEVELS, np.int64), nvec])
        self.action_space = spaces.MultiDiscrete(nvec)
        S = self.S
        self._obs_size = S + 5 + 1 + S + S + S * S + SIZE_BINS + 1 + 2 + 1
        self.observation_space = spaces.Box(0.0, 1.0, (self._obs_size,), np.float32)
        self.sim = None
        self.target = self.targets[0]
        self._applied = None
        self._t = 0

    # ---- the action mapping ---------------------------------------------------------------
    def constraints_of(self, action, *, checked: bool = False) -> Constraints:
        """The canonical setting an action applies, as one :class:`~swarm_chem_env.Constraints`
        (decoded and canonicalised once; ``checked=True``: the action is already known to be
        an element of the action space)."""
        c = action_constraints(np.asarray(action)[self._nc:], self.S, self.max_bond,
                               checked=checked)
        return canonical(c, self.counts)


    def _compose(self, weights) -> None:
        """Build (or take from the cache) the swarm of the composition ``weights`` chose, from
        this episode's swarm seed."""
        from ..simulator import Simulator

        counts = composition_counts(weights, self.composition)
        if counts not in self._configs:
            names = [s.name for s in self.config.species]
            self._configs[counts] = design_swarm(self.targets[0], dict(zip(names, counts,
                                                                           strict=True)),
                                                 preset=self._preset, max_bond=self.max_bond,
                                                 dim=self._dim)
        cfg = self._configs[counts]
        if cfg is not self.sim.config:
            seed = self.sim.state.seed
            self.sim = Simulator(cfg, seed=seed)
        self.counts = np.array(counts, np.int64)

    # ---- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        from ..simulator import Simulator

        super().reset(seed=seed)
        opts = options or {}
        if "target" in opts:
            self.target = parse_target(opts["target"], self.symbols)
        elif len(self.targets) > 1:
            self.target = self.targets[int(self.np_random.integers(len(self.targets)))]
        else:
            self.target = self.targets[0]
        sim_seed = int(self.np_random.integers(0, 2**62))
        if self.composition is not None and self.sim is not None and \
                self.sim.config is not self.config:  # back to the equal shares until chosen
            self.sim = None
            self.counts = np.array([s.count for s in self.config.species], np.int64)
        if self.sim is None:  # (a vector env hands its sub-envs their swarm slots)
            self.sim = Simulator(self.config, seed=sim_seed)
        else:
            self.sim.reset(sim_seed)
        self._applied = None
        self._t = 0
        self._score = self._score_now()
        return self._obs(), self._info(0)

    def step(self, action):
        self._begin_decision(action)
        done = advance_episode(self.sim, self.iterations, self.early_stop, CHECK_EVERY)
        return self._end_decision(done)

    def _begin_decision(self, action) -> None:
        """Check the action and apply its constraints (the swarm has not moved yet)."""
        if self.sim is None:
            raise RuntimeError("step(): call reset() first")
        if self._t >= self.decisions:
            raise RuntimeError("step(): the episode has ended (terminated); call reset()")
        a = check_action(self.action_space, action)
        if self._nc and self._t == 0:
            self._compose(a[:self._nc])
        self._action = a.astype(np.int64).tolist()
        c = self.constraints_of(a, checked=True)
        self.sim.set_constraints(c)
        self._applied = c
        self._applied_id = action_id(c, self.max_bond)

    def _end_decision(self, done: int):
        """Score the swarm after a decision's ``done`` iterations: the step's return."""
        self._t += 1
        self._score = self._score_now()
        reward = self._score.graded if self.reward_kind == "graded" else self._score.exact
        terminated = self._t >= self.decisions
        return self._obs(), float(reward), terminated, False, self._info(done)

    def render(self):
        if self.render_mode != "rgb_array" or self.sim is None:
            return None
        from ..render import render_frame

        st, c = self.sim.state, self.sim.config
        return render_frame(st.positions, st.species, st.bonds, st.bond_counts,
                            half_width=c.world.half_width, radii=c.radii,
                            species_names=c.species_names, bounded=st.bounded)

    # ---- helpers --------------------------------------------------------------------------
    def _score_now(self):
        st = self.sim.state
        return score(self.target, st.species, st.bonds, st.bond_counts, st.bounded, self.symbols)

    def _obs(self) -> np.ndarray:
        S, N, mb = self.S, self.N, self.max_bond
        tc, code, size = target_counts(self.target, S)
        kind = np.zeros(5)
        kind[code] = 1.0
        parts = [tc / max(1, tc.sum()), kind, [min(1.0, size / N)], self.counts / N]
        if self._applied is None:
            parts += [np.zeros(S), np.zeros(S * S)]
        else:
            parts += [self._applied.bound / mb, self._applied.orbitals.ravel() / mb]
        st = self.sim.state
        hist = np.zeros(SIZE_BINS)
        for m in molecules(st.species, st.bonds, st.bond_counts, st.bounded):
            hist[min(m.size, SIZE_BINS + 1) - 2] += m.size / N
        parts += [hist, [st.bounded.mean() if N else 0.0],
                  [self._score.exact, self._score.graded], [self._t / self.decisions]]
        obs = np.concatenate([np.asarray(p, np.float64).ravel() for p in parts])
        return np.clip(obs, 0.0, 1.0).astype(np.float32)

    def _info(self, iterations: int) -> dict[str, Any]:
        sc = self._score
        info = {"exact": float(sc.exact), "graded": float(sc.graded), "census": dict(sc.census),
                "iterations": int(iterations), "target": self.target.spec,
                "decision": self._t}
        if self._applied is not None:
            info.update(self._applied.to_dict(), class_id=self._applied_id)
        if self.composition is not None:
            info["composition"] = {s.name: int(c) for s, c in zip(self.config.species,
                                                                   self.counts, strict=True)}
            if self._applied is not None:
                info["action"] = self._action
        return info
