"""``swarm_chem_v0``: the chemistry-inspired swarm as a PettingZoo ParallelEnv.

Every robot of Rezeck & Chaimowicz's swarm (paper Sec. III) is an agent. At each step every
robot senses its neighbourhood within λ, takes its new bond partition by the authors' rule (spec
§2.3), observes the local row of :mod:`swarm_chem_env.physics.observation`, and the agents'
actions — velocity commands (or, for differential-drive robots, linear and angular speeds) —
replace the paper's Gibbs/Metropolis–Hastings controller (Alg. 2) before the explicit Euler
step. ``agents.GibbsPolicy`` is that controller as a policy over these very observations: with
it the env follows the built-in controller's trajectory bit for bit.

===========================  ===================================================================
Import                       ``from swarm_chem_env import parallel_env`` (AEC: ``env``)
Actions                      Continuous
Parallel API                 Yes
Manual control               No
Agents                       ``n_robots`` (water: 180), fixed; all alive the whole episode
Agents names                 ``"<species>_<k>"``, k counting within the species, in robot-id
                             order: water ``carbon``/``nitrogen`` absent, then ``hydrogen_0`` …
                             ``hydrogen_119``, ``oxygen_0`` … ``oxygen_59``
Action shape                 ``(D,)``: D = ``world.dim``, 2 (the paper's plane) or 3 (the cube;
                             presets ``water-3d``, ``methane-3d``, ``polyamines-3d``)
Action values                ``Box(-v_max, v_max, (D,), float32)``: velocity command (m/s);
                             differential-drive robots under ``action_mode="native"``:
                             ``Box([0, -w_max], [lin_max, w_max])`` (linear m/s, angular
                             rad/s; see "Differential-drive robots" below)
Observation shape            ``(D + 1 + 3·S + F + K·(3 + 2D + S),)`` (F wall features: 4D in
                             the square/cube arena, ``n_rays`` in a polygon one), + 2 with
                             ``observe_heading``; S = 4 and the default K: 2-D (K = 48)
                             ``(551,)``, 3-D (K = 192) ``(2524,)``
Observation values           float32, finite bounds (see "Observation" below)
State shape                  ``(n·(2D + S + S·M),)``; water: ``(180·24,) = (4320,)``,
                             water-3d: ``(180·26,) = (4680,)``
===========================  ===================================================================

Action
------
Every live agent must act at every step (missing agent → ``KeyError``); an action is any array
of shape (2,) inside the Box (tolerance 1e-6·v_max), else ``ValueError`` — actions are never
clipped silently. The commands, stacked in robot order as float64, go to
``Simulator.step(velocities)``, which applies the config's velocity bound (the identity on
in-box commands under the default per-axis ``"linf"`` bound). Anchors ignore their command.

Differential-drive robots
-------------------------
Swarms whose robots have unicycle kinematics (``world.kinematics`` / a species'
``kinematics``: ``"unicycle-gazebo"``, ``"unicycle-real"``, e.g. the ``bridge`` presets) take
``action_mode``:

- ``"native"`` (their default): each differential-drive agent acts with (linear, angular) in
  ``Box([0, -w_max], [lin_max, w_max])``, applied as given by ``Simulator.step_native``;
  ``lin_max`` is the kinematics' linear limit (Gazebo 0.08 m/s, real robots 0.075 m/s, capped
  at the observation's velocity bound) and ``w_max`` the largest turn rate its heading
  controller commands, gain·π (Gazebo 4.5·π ≈ 14.14 rad/s, real robots π rad/s: the heading
  error is wrapped to [−π, π)). Holonomic agents of the same swarm keep their velocity Box.
  Their observations end with (cos θ, sin θ) of their own heading (``observe_heading``, default
  on in this mode: a robot at rest senses no velocity to tell its heading from), bounds ±1.
- ``"holonomic"`` (the default of swarms without such robots): every agent gives a velocity
  command (the Box above); differential-drive robots follow it through their heading controller,
  as the paper's controller path does, so that ``GibbsPolicy`` reproduces
  ``Simulator.step()`` bit for bit.

``env.action_mode`` says which is in force. An anchor's action is ignored (any in-box value).

Anchors
-------
In a swarm with anchor robots (``anchor: true`` species; ``env.anchor_agents`` names them in
anchor order) the config's ``anchor_schedule`` moves them during an episode as in the simulator;
``env.move_anchor(k, (x, y))`` puts anchor k (index among the anchors) there from the next step
on, and ``reset(options={"anchors": [[x, y], ...]})`` starts the episode with the anchors at
those places (one entry per anchor, ``None`` keeps an anchor's configured place).

Observation
-----------
Robot i's row of ``sim.observations(K)`` (layout:
:class:`swarm_chem_env.physics.observation.ObsLayout`):
own velocity (D), own species one-hot (S), own bonds used / free per partner species (S each),
own saturated flag (1), signed wall offsets + mask (2D + 2D: x=−W, x=+W, y=−W, y=+W[, z=−W,
z=+W], offsets within ``wall_range``), then K neighbour slots, nearest first, each [mask, Δx,
Δy[, Δz], Δvx, Δvy[, Δvz], species one-hot (S), in-my-partition, saturated] (the bracketed
entries in 3-D only). Bounds (one Box for all agents): velocities ±max(v_max,
init_velocity_spread·W) per axis (the initial velocities are not clipped), relative velocities
twice that, Δpos ±λ, wall offsets ±``wall_range(config)``, bond counts [0, M], flags [0, 1].

``k_neighbours`` (K, default 48 in 2-D, 192 in 3-D): the number of neighbour slots. A robot
senses every robot within λ = 0.8 m; in the paper's presets molecule blobs hold ≈ 17–30
neighbours on average and at most the mid-30s (measured over 20000-step runs of water, methane,
oxocarbon, polyamines), so 48 leaves margin and nothing is cut. A 3-D blob packs a ball instead
of a disc: ≈ 80 neighbours on average and up to 157–172 (measured at iterations 100 … 4000 of
water-3d, methane-3d, polyamines-3d, seed 3), hence 192. Beyond K a robot observes only its K
nearest neighbours (the built-in controller always sees them all, so a GibbsPolicy with a
too-small K diverges from it).

State
-----
``state()``: per robot, in id order, [x, y[, z], vx, vy[, vz], species one-hot (S), bond
partner ids by
partner type and slot (S·M, −1 padded)], flattened, float32. Positions are unbounded in the
``state_space`` (walls act only through the controller's potential, so another policy may drive
robots out of the arena).

Rewards, infos, episode end
---------------------------
``reward_fn(sim, metrics, prev_metrics)`` (:mod:`swarm_chem_env.envs.rewards`), default
``MoleculeCountReward("delta")``: every agent gets molecules_t − molecules_{t−1}. Every agent's
info holds the swarm metrics under the CLI's names, as numpy scalars of fixed dtype (the same
keys, dtypes and shapes at every step, so tensor-based libraries such as TorchRL's
``PettingZooWrapper`` can stack them; convert with ``int()``/``float()`` for JSON):

======================  ===============  =======================================================
``molecules``           ``np.int64``     saturated molecules (spec §4.3)
``remaining_bonds``     ``np.int64``     bonds still missing
``velocity_error``      ``np.float64``   the paper's velocity error
``iteration``           ``np.int64``     index of the iteration just run, as in
                                         ``swarm-chem simulate --csv``; −1 after ``reset``
each added metric       by its dtype     every column added with
                                         :func:`~swarm_chem_env.metrics.register_metric`
``census_counts``       int64 ``(L,)``   only with ``info_census=(f_1, …, f_L)``: the number of
                                         molecules of each formula f_j, in that order
======================  ===============  =======================================================

The full census (formula → count, Hill-order formulas, most frequent first) is
``env.census()``, computed on demand: its keys change from step to step, so it is not an info.
All agents share one info dict per step (read it, don't modify it), except at the last step,
where each agent gets its own copy (vector wrappers write a terminal observation into each).
Terminations are always False; every agent is truncated after ``max_cycles`` steps (default
20000, the paper's horizon).

Usage
-----
>>> import swarm_chem_env
>>> from agents import GibbsPolicy
>>> env = swarm_chem_env.parallel_env("water")
>>> obs, infos = env.reset(seed=7)
>>> policy = GibbsPolicy(env.config, seed=7)
>>> for _ in range(100):
...     obs, rewards, terminations, truncations, infos = env.step(policy(obs))
>>> infos["hydrogen_0"]["molecules"], env.census()  # doctest: +SKIP

Construction
------------
::

    parallel_env(config="water", *, k_neighbours=None, max_cycles=20000, reward_fn=None,
                 render_mode=None, render_size=(600, 600), initial_state=None,
                 info_census=None, action_mode=None, observe_heading=None)

``config`` is a preset name, a YAML path, a mapping or a
:class:`~swarm_chem_env.configs.SwarmConfig`; ``initial_state`` an optional
``callable(config, seed) -> SwarmState`` for the simulator;
``info_census`` an optional tuple of formulas, written in Hill order over the config's symbols
(e.g. ``("H2O", "H2")``), whose counts go into every info as ``census_counts``;
``action_mode`` ``"native"`` or ``"holonomic"`` (default: native for swarms with
differential-drive robots, else holonomic) and ``observe_heading`` (default: on in native mode
for such swarms) as "Differential-drive robots" says. ``reset(seed)``: the first
unseeded reset uses ``config.seed``; later unseeded resets draw a fresh episode seed from a
generator seeded by the last explicit seed. ``env.episode_seed`` is the seed of the running
episode (pass it to ``GibbsPolicy``). ``reset(options={"constraints": {"orbitals": (S, S),
"bound": (S,)}})`` (or a :class:`~swarm_chem_env.Constraints`) starts the episode under other
bond constraints (either key may be left out);
``env.set_constraints(bound=..., orbitals=...)`` (or ``env.set_constraints(c)`` with one
:class:`~swarm_chem_env.Constraints`) changes them mid-episode (from the next step's
bond partition on); a reset without that option returns to the config's constraints.
``reset(options={"anchors": [[x, y], ...]})`` places the anchors (see "Anchors").
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from .._checks import check_int
from ..batch import BatchedDict, batch_of
from ..chemistry import formula, parse_atoms
from ..configs import SwarmConfig, load_config
from ..physics.arena import arena_for
from ..physics.constraints import Constraints, constraints_arg
from ..physics.fixedmath import sincos_array
from ..physics.kinematics import (
    HOLONOMIC,
    K_ANG_GAIN,
    K_ANG_MAX,
    K_LIN_MAX,
    kinematics_params,
)
from ..physics.observation import ObsLayout
from ..protocol import PAPER_ITERATIONS
from ..simulator import Simulator, StepMetrics, robot_kinds
from ._census import CensusCounter
from .rewards import MoleculeCountReward

__all__ = ["SwarmChemParallelEnv", "parallel_env", "raw_env", "env", "agent_names",
           "observation_bounds", "native_action_bounds", "record_episode",
           "DEFAULT_K_NEIGHBOURS", "DEFAULT_K_NEIGHBOURS_3D", "ACTION_MODES"]

DEFAULT_K_NEIGHBOURS = 48
DEFAULT_K_NEIGHBOURS_3D = 192
DEFAULT_MAX_CYCLES = PAPER_ITERATIONS
_ACTION_TOL = 1.0e-6  # relative to v_max: float32 Box samples / float64 policy outputs at ±v_max
ACTION_MODES = ("native", "holonomic")


def agent_names(config) -> list[str]:
    """Agent names in robot-id order (= simulator row order): ``"<species name>_<k>"``
    (``config.robot_names``)."""
    return list(load_config(config).robot_names)


def _velocity_bound(config: SwarmConfig) -> float:
    """Largest |velocity component| a robot can have: actions within ±v_max, the initial
    velocities (unclipped) within ±init_velocity_spread·W."""
    w = config.world
    return max(w.v_max, w.velocity_spread * w.half_width)


def observation_bounds(config, k_neighbours: int) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` float64 of one observation row (see the module docstring)."""
    c = load_config(config)
    arena = arena_for(c)
    D = c.world.dim
    lay = ObsLayout(c.n_species, int(k_neighbours), arena.n_features, D)
    sl = lay.slices()
    vb = _velocity_bound(c)
    low = np.zeros(lay.size)
    high = np.ones(lay.size)
    low[sl["own_velocity"]], high[sl["own_velocity"]] = -vb, vb
    high[sl["bonds_used"]] = c.max_bond
    high[sl["bonds_free"]] = c.max_bond
    low[sl["walls"]], high[sl["walls"]] = arena.feature_bounds()
    nl, nh = lay.neighbours(low), lay.neighbours(high)  # views (K, 3 + 2D + S)
    lam = c.world.sensing
    slot = lay.slot_slices()
    nl[:, slot["offset"]], nh[:, slot["offset"]] = -lam, lam
    nl[:, slot["velocity"]], nh[:, slot["velocity"]] = -2.0 * vb, 2.0 * vb
    return low, high


def native_action_bounds(config, kinds=None) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` (n, 2) float64 of every robot's action under ``action_mode="native"``:
    (linear, angular) ``[0, lin_max] x [-w_max, w_max]`` for differential-drive robots (see the
    module docstring), the velocity box ``[-v_max, v_max]^2`` for holonomic ones. ``kinds``: the
    robots' kinematics kinds (default: those of the config's robots in id order)."""
    c = load_config(config)
    if kinds is None:
        species = np.concatenate([np.full(c.species[k].count, k, np.int32)
                                  for k in c.spawn_blocks])
        kinds = robot_kinds(c, species)
    kinds = np.asarray(kinds)
    kp = kinematics_params()
    vmax = c.world.v_max
    low = np.full((kinds.size, 2), -vmax)
    high = np.full((kinds.size, 2), vmax)
    for k in np.unique(kinds[kinds != HOLONOMIC]):
        p = kp[k]
        lin = min(p[K_LIN_MAX], _velocity_bound(c))
        w = min(p[K_ANG_MAX], p[K_ANG_GAIN] * math.pi)
        sel = kinds == k
        low[sel] = (0.0, -w)
        high[sel] = (lin, w)
    return low, high


class SwarmChemParallelEnv(ParallelEnv):
    """The swarm as a ParallelEnv (see the module docstring for spaces, rewards and infos)."""

    metadata = {"name": "swarm_chem_v0", "render_modes": ["human", "rgb_array"],
                "render_fps": 30, "is_parallelizable": True}

    def __init__(self, config="water", *, k_neighbours: int | None = None,
                 max_cycles: int = DEFAULT_MAX_CYCLES,
                 reward_fn: Callable | None = None, render_mode: str | None = None,
                 render_size: tuple[int, int] = (600, 600),
                 initial_state: Callable | None = None,
                 info_census: tuple[str, ...] | None = None,
                 action_mode: str | None = None, observe_heading: bool | None = None):
        self.config = load_config(config)
        if k_neighbours is None:
            k_neighbours = DEFAULT_K_NEIGHBOURS_3D if self.config.world.dim == 3 else \
                DEFAULT_K_NEIGHBOURS
        self.k_neighbours = check_int("k_neighbours", k_neighbours, min=0)
        self.max_cycles = check_int("max_cycles", max_cycles, min=1)
        if reward_fn is None:
            reward_fn = MoleculeCountReward("delta")
        if not callable(reward_fn):
            raise TypeError(f"reward_fn: expected a callable (sim, metrics, prev_metrics) -> "
                            f"reward, found {reward_fn!r}; see swarm_chem_env.envs.rewards")
        self.reward_fn = reward_fn
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or one of "
                             f"{self.metadata['render_modes']}, found {render_mode!r}")
        self.render_mode = render_mode
        self.render_size = render_size
        self.sim = Simulator(self.config, initial_state=initial_state)
        self._config_constraints = self.sim.bond_constraints

        c = self.config
        self.possible_agents = agent_names(c)
        self.agents: list[str] = []
        self._n = len(self.possible_agents)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        vmax = c.world.v_max
        self._action_limit = vmax * (1.0 + _ACTION_TOL)
        kinds = robot_kinds(c, self.sim.state.species)
        self._unicycle = kinds != HOLONOMIC
        if action_mode is None:
            action_mode = "native" if self._unicycle.any() else "holonomic"
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode: expected one of {list(ACTION_MODES)}, found "
                             f"{action_mode!r}")
        self.action_mode = action_mode
        self._native = action_mode == "native" and bool(self._unicycle.any())
        if self._native:
            self._act_low, self._act_high = native_action_bounds(c, kinds)
        else:
            self._act_low = np.full((self._n, c.world.dim), -vmax)
            self._act_high = np.full((self._n, c.world.dim), vmax)
        tol = _ACTION_TOL * np.maximum(np.abs(self._act_low), np.abs(self._act_high))
        self._act_lo_lim, self._act_hi_lim = self._act_low - tol, self._act_high + tol
        if observe_heading is None:
            observe_heading = self._native
        if not isinstance(observe_heading, (bool, np.bool_)):
            raise ValueError(f"observe_heading: expected None, True or False, found "
                             f"{observe_heading!r}")
        self.observe_heading = bool(observe_heading)
        # float32 bounds: rounding is monotonic, so float32(x) <= float32(high) for x <= high
        low, high = observation_bounds(c, self.k_neighbours)
        if self.observe_heading:
            low, high = np.concatenate([low, [-1.0, -1.0]]), np.concatenate([high, [1.0, 1.0]])
        self._obs_low, self._obs_high = low.astype(np.float32), high.astype(np.float32)
        self._vel_bound = _velocity_bound(c)
        self._obs_spaces: dict[str, spaces.Box] = {}
        self._act_spaces: dict[str, spaces.Box] = {}
        S, M, D = c.n_species, c.max_bond, c.world.dim
        self._dim = D
        self._state_width = 2 * D + S + S * M
        hi = np.concatenate([np.full(D, np.inf), np.full(D, self._vel_bound), np.ones(S),
                             np.full(S * M, self._n - 1.0)])
        lo = np.concatenate([np.full(D, -np.inf), np.full(D, -self._vel_bound),
                             np.zeros(S), np.full(S * M, -1.0)])
        self.state_space = spaces.Box(np.tile(lo, self._n).astype(np.float32),
                                      np.tile(hi, self._n).astype(np.float32), dtype=np.float32)
        self._census = CensusCounter(c.symbols, self._n)
        self.info_census = None if info_census is None else _census_formulas(c, info_census)
        self._seed_rng: np.random.Generator | None = None
        self._metrics: StepMetrics | None = None
        self._t = 0
        self._viewer = None

    # ---- spaces ---------------------------------------------------------------------------
    def _check_agent(self, agent) -> None:
        if agent not in self._index:
            raise KeyError(f"unknown agent {agent!r}; agents are named like "
                           f"{self.possible_agents[:2]} (see env.possible_agents)")

    def observation_space(self, agent: str) -> spaces.Box:
        sp = self._obs_spaces.get(agent)
        if sp is None:
            self._check_agent(agent)
            sp = self._obs_spaces[agent] = spaces.Box(self._obs_low, self._obs_high,
                                                      dtype=np.float32)
        return sp

    def action_space(self, agent: str) -> spaces.Box:
        sp = self._act_spaces.get(agent)
        if sp is None:
            self._check_agent(agent)
            i = self._index[agent]
            sp = self._act_spaces[agent] = spaces.Box(self._act_low[i].astype(np.float32),
                                                      self._act_high[i].astype(np.float32),
                                                      dtype=np.float32)
        return sp

    # ---- anchors --------------------------------------------------------------------------
    @property
    def anchor_agents(self) -> list[str]:
        """Names of the anchor robots, in anchor order (anchor k is ``anchor_agents[k]``)."""
        return [self.possible_agents[i] for i in self.sim.anchor_ids]

    def move_anchor(self, k: int, position) -> None:
        """Put anchor ``k`` (index among the anchors) at ``position`` (x, y) metres, at rest; its
        neighbours sense it there from the next ``step`` on (``Simulator.move_anchor``)."""
        self.sim.move_anchor(k, position)

    def _reset_anchors(self, options) -> list | None:
        """``options["anchors"]`` checked: one (x, y) or None per anchor."""
        if not isinstance(options, Mapping) or options.get("anchors") is None:
            return None
        a = options["anchors"]
        na = self.sim.anchor_ids.size
        try:
            places = [None if p is None else np.asarray(p, np.float64) for p in a]
        except (TypeError, ValueError):
            places = None
        if places is None or len(places) != na or not all(
                p is None or (p.shape == (self._dim,) and np.all(np.isfinite(p)))
                for p in places):
            what = "(x, y)" if self._dim == 2 else "(x, y, z)"
            raise ValueError(f"reset(options={{'anchors': ...}}): expected {na} entries (one per "
                             f"anchor, in anchor order), each a finite {what} or None, found "
                             f"{a!r}")
        return places

    def _observations(self) -> BatchedDict:
        rows = self.sim.observations(self.k_neighbours)
        if self.observe_heading:
            h = self.sim.state.heading
            sin, cos = sincos_array(np.ascontiguousarray(h, np.float64))
            rows = np.concatenate([rows, cos.astype(np.float32)[:, None],
                                   sin.astype(np.float32)[:, None]], axis=1)
        return BatchedDict(self.agents, rows)

    # ---- episode --------------------------------------------------------------------------
    @property
    def last_metrics(self) -> StepMetrics | None:
        """The metrics after the last ``reset`` or ``step`` (``None`` before the first reset):
        the row the infos report."""
        return self._metrics

    @property
    def episode_seed(self) -> int:
        """Seed of the running episode (keys the initial state; give it to GibbsPolicy)."""
        return self.sim.state.seed

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is None:
            if self._seed_rng is None:  # first reset: the config's seed
                seed = self.config.seed
                self._seed_rng = np.random.default_rng(seed)
            else:
                seed = int(self._seed_rng.integers(0, 2**63 - 1))
        else:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not (
                    0 <= seed < 2**63):
                raise ValueError(f"reset(seed=...): expected None or an integer in [0, 2**63), "
                                 f"found {seed!r}")
            seed = int(seed)
            self._seed_rng = np.random.default_rng(seed)
        constraints = self._reset_constraints(options)
        anchors = self._reset_anchors(options)
        st = self.sim.reset(seed)
        for k, p in enumerate(anchors or ()):
            if p is not None:
                self.sim.move_anchor(k, p)
        peak = float(np.abs(st.velocities).max()) if st.velocities.size else 0.0
        if peak > self._vel_bound:
            raise ValueError(
                f"initial state: expected velocity components within ±{self._vel_bound} "
                f"(max(v_max, init_velocity_spread·W), the observation bounds), found {peak}; "
                "make initial_state respect world.init_velocity_spread")
        self.sim.set_constraints(constraints)
        self._metrics = self.sim.metrics()
        self._t = 0
        if hasattr(self.reward_fn, "reset"):
            self.reward_fn.reset(self.sim)
        self.agents = self.possible_agents[:]
        self._all_false = dict.fromkeys(self.agents, False)
        getter = operator.itemgetter(*self.agents)
        self._gather = getter if self._n > 1 else (lambda d: (getter(d),))
        obs = self._observations()
        info = self._info(self._metrics)
        if self.render_mode == "human":
            self.render()
        return obs, dict.fromkeys(self.agents, info)

    def _reset_constraints(self, options) -> Constraints:
        """The constraints an episode starts with: the config's, or ``options`` ones."""
        if options is None:
            return self._config_constraints
        if not isinstance(options, Mapping):
            raise TypeError(f"reset(options=...): expected None or a mapping, found "
                            f"{type(options).__name__}")
        # only "constraints" (and "anchors", read by reset) are read; other keys are left to
        # wrappers (PettingZoo's API test passes arbitrary options), as Gymnasium envs do
        cons = options.get("constraints")
        if cons is None:
            return self._config_constraints
        if isinstance(cons, Constraints):
            return cons.check(self.config.n_species, self.config.max_bond)
        if not isinstance(cons, Mapping) or set(cons) - {"orbitals", "bound"}:
            raise ValueError("reset(options={'constraints': ...}): expected a mapping with keys "
                             f"'orbitals' and/or 'bound', found {cons!r}")
        # validated now, before the episode starts (same checks as set_constraints); a key
        # left out keeps the config's
        return constraints_arg(None, cons.get("bound"), cons.get("orbitals"),
                               self._config_constraints, self.config.max_bond)

    def set_constraints(self, constraints=None, *, bound=None, orbitals=None) -> None:
        """Change the bond constraints mid-episode (``Simulator.set_constraints``: one
        :class:`~swarm_chem_env.Constraints`, or the arrays by name): the next ``step``'s bond
        partition uses them. ``reset()`` goes back to the config's constraints unless
        ``options={"constraints": {...}}`` is given."""
        self.sim.set_constraints(constraints, bound=bound, orbitals=orbitals)

    @property
    def constraints(self) -> Constraints:
        """The bond constraints in force (one :class:`~swarm_chem_env.Constraints`:
        ``.bound`` (S,), ``.orbitals`` (S, S))."""
        return self.sim.constraints

    def _info(self, m: StepMetrics) -> dict[str, Any]:
        # every column of the metrics table, as fixed-type numpy scalars
        cols = self.sim.metric_columns
        info = {c.name: (np.int64 if c.dtype == "int" else np.float64)(v)
                for c, v in zip(cols, m.row([c.name for c in cols]), strict=True)}
        if self.info_census is not None:
            # the census counts sum to the molecule metric (same traversal): none -> no pass
            census = self._census(self.sim.state) if m.molecules else {}
            info["census_counts"] = np.array([census.get(f, 0) for f in self.info_census],
                                             np.int64)
        return info

    def census(self) -> dict[str, int]:
        """The molecules of the current state by formula: ``{formula: count}``, Hill-order
        formulas, most frequent first (ties by formula) — ``Simulator.census()``'s value, from
        one compiled pass. ``{}`` when no molecule is complete."""
        if self._metrics is None:
            raise RuntimeError("census(): call reset() first")
        return self._census(self.sim.state)

    def step(self, actions: Mapping[str, np.ndarray]):
        agents = self.agents
        if not agents:
            raise RuntimeError("step(): no live agents — call reset() first (the episode has "
                               "not started or has been truncated)")
        v = batch_of(actions, agents)  # a policy's BatchedDict: its array, no stacking
        if v is None:
            try:  # itemgetter + one np.array call: the cheapest strict (n, D) stacking
                v = np.array(self._gather(actions), dtype=np.float64)
            except KeyError:
                raise self._missing(actions) from None
            except (TypeError, ValueError):
                raise self._bad_action(actions) from None
        else:
            v = np.asarray(v, dtype=np.float64)
        if self._native:
            if v.shape != (self._n, 2) or not ((v >= self._act_lo_lim).all()
                                               and (v <= self._act_hi_lim).all()):
                raise self._bad_action(actions)  # also NaN (comparisons with NaN are False)
        elif v.shape != (self._n, self._dim) or not np.abs(v).max() <= self._action_limit:
            raise self._bad_action(actions)  # also NaN (comparisons with NaN are False)
        if len(actions) != self._n:
            raise self._missing(actions)
        prev = self._metrics
        # checked finite above
        m = self._metrics = self.sim.apply_commands(np.ascontiguousarray(v),
                                                    native=self._native)
        self._t += 1
        r = self.reward_fn(self.sim, m, prev)
        if np.ndim(r) == 0:
            r = float(r)
            if not math.isfinite(r):
                raise ValueError(f"reward_fn {self.reward_fn!r} returned {r}; expected a finite "
                                 "number")
            # fromkeys of a dict reuses its stored hashes: ~2x faster than from the list
            rewards = dict.fromkeys(self._all_false, r)
        else:
            r = np.asarray(r, dtype=np.float64)
            if r.shape != (self._n,) or not np.isfinite(r).all():
                raise ValueError(f"reward_fn {self.reward_fn!r}: expected a finite scalar or "
                                 f"shape ({self._n},), found shape {r.shape} "
                                 f"(finite: {bool(np.isfinite(r).all())})")
            rewards = dict(zip(agents, r.tolist(), strict=True))
        obs = self._observations()
        info = self._info(m)
        terminations = self._all_false.copy()  # copying a dict is ~10x cheaper than fromkeys
        if self._t >= self.max_cycles:
            truncations = dict.fromkeys(agents, True)
            infos = {a: dict(info) for a in agents}  # own dicts: wrappers add terminal obs
            self.agents = []
        else:
            truncations = self._all_false.copy()
            infos = dict.fromkeys(self._all_false, info)
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _missing(self, actions) -> KeyError:
        missing = [a for a in self.agents if a not in actions]
        if missing:
            return KeyError(f"actions: every live agent must act; missing {len(missing)} "
                            f"agent(s), first {missing[0]!r}")
        extra = [a for a in actions if a not in self._index]
        return KeyError(f"actions: unknown agent(s) {extra[:3]!r}; expected the keys of "
                        "env.agents")

    def _bad_action(self, actions) -> ValueError:
        vmax = self.config.world.v_max
        for a in self.agents:
            x = actions[a]
            i = self._index[a]
            try:
                arr = np.asarray(x, dtype=np.float64)
                ok = arr.shape == (self._dim,) and bool(
                    (arr >= self._act_lo_lim[i]).all() and (arr <= self._act_hi_lim[i]).all()
                    if self._native else np.abs(arr).max() <= self._action_limit)
            except (TypeError, ValueError):
                ok = False
            if not ok and self._native and self._unicycle[i]:
                lo, hi = self._act_low[i], self._act_high[i]
                return ValueError(
                    f"actions[{a!r}]: expected a finite (linear m/s, angular rad/s) command of "
                    f"shape (2,) inside the action box [{lo[0]:g}, {hi[0]:g}] x [{lo[1]:g}, "
                    f"{hi[1]:g}] (action_mode='native'), found {x!r}; actions are not clipped "
                    "— clip them in the policy (np.clip(a, space.low, space.high))")
            if not ok:
                D = self._dim
                return ValueError(
                    f"actions[{a!r}]: expected a finite velocity of shape ({D},) inside the "
                    f"action box [-{vmax}, {vmax}]^{D} (m/s), found {x!r}; actions are not "
                    "clipped — clip them in the policy (np.clip(a, -v_max, v_max))")
        return ValueError(f"actions: expected one velocity of shape ({self._dim},) per agent")

    def state(self) -> np.ndarray:
        st = self.sim.state
        n, S, M = self._n, self.config.n_species, self.config.max_bond
        D = self._dim
        out = np.empty((n, self._state_width), np.float32)
        out[:, 0:D] = st.positions
        out[:, D:2 * D] = st.velocities
        out[:, 2 * D:2 * D + S] = np.eye(S, dtype=np.float32)[st.species]
        valid = np.arange(M) < st.bond_counts[:, :, None]
        out[:, 2 * D + S:] = np.where(valid, st.bonds, -1).reshape(n, S * M)
        return out.reshape(-1)

    # ---- rendering ------------------------------------------------------------------------
    def _frame(self) -> np.ndarray:
        if self._metrics is None:
            raise RuntimeError("render(): call reset() first")
        if self._viewer is None:
            from ..render import Scene, Viewer

            self._viewer = Viewer.from_scene(Scene.from_config(self.config), self.render_size,
                                             fps=self.metadata["render_fps"], title=str(self),
                                             flag_anchors=True)
        m = self._metrics
        return self._viewer.frame_from_state(
            self.sim.state, text=f"molecules {m.molecules}  remaining {m.remaining_bonds}")

    def render(self):
        if self.render_mode is None:
            logger.warn("You are calling render method without specifying any render mode "
                        "(parallel_env(..., render_mode='rgb_array' or 'human')).")
            return None
        frame = self._frame()
        if self.render_mode == "rgb_array":
            return frame
        self._viewer.show(frame)
        return None

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __repr__(self) -> str:
        mode = f", action_mode={self.action_mode!r}" if self._unicycle.any() else ""
        return (f"SwarmChemParallelEnv(config={self.config.name!r}, n_robots={self._n}, "
                f"k_neighbours={self.k_neighbours}, max_cycles={self.max_cycles}, "
                f"reward_fn={self.reward_fn!r}, render_mode={self.render_mode!r}{mode})")


def _census_formulas(config: SwarmConfig, formulas) -> tuple[str, ...]:
    """``info_census`` checked: distinct formulas in Hill order over the config's symbols (a
    misspelt formula would silently count 0 forever)."""
    try:
        fs = None if isinstance(formulas, str) else tuple(formulas)
    except TypeError:
        fs = None
    if fs is None or not all(isinstance(f, str) for f in fs):
        raise ValueError(f"info_census: expected None or a tuple of formulas such as "
                         f"('H2O', 'H2'), found {formulas!r}")
    formulas = fs
    if len(set(formulas)) != len(formulas):
        raise ValueError(f"info_census: expected distinct formulas, found {formulas!r}")
    for f in formulas:
        atoms: dict[str, int] = {}
        try:
            for sym, c in parse_atoms(f, config.symbols):
                atoms[sym] = atoms.get(sym, 0) + c
        except ValueError:
            atoms = {}
        if not atoms or f != f.strip():
            raise ValueError(f"info_census: {f!r} is not a formula over this config's symbols "
                             f"{config.symbols}")
        if formula(atoms) != f:
            raise ValueError(f"info_census: write {f!r} in Hill order, as the census does: "
                             f"{formula(atoms)!r}")
    return formulas


_OPTIONS = ("k_neighbours", "max_cycles", "reward_fn", "render_mode", "render_size",
            "initial_state", "info_census", "action_mode", "observe_heading")


def parallel_env(config="water", **options) -> SwarmChemParallelEnv:
    """The ``swarm_chem_v0`` ParallelEnv for ``config`` (preset name, YAML path, SwarmConfig).

    Options: ``k_neighbours`` (None: 48, or 192 in 3-D), ``max_cycles`` (20000), ``reward_fn``
    (``MoleculeCountReward("delta")``), ``render_mode`` (None, "human", "rgb_array"),
    ``render_size`` ((600, 600)), ``initial_state`` (``callable(config, seed) -> SwarmState``),
    ``info_census`` (None; a tuple of formulas whose counts go into infos as ``census_counts``),
    ``action_mode`` (None: ``"native"`` for swarms with differential-drive robots, else
    ``"holonomic"``), ``observe_heading`` (None: on in native mode for such swarms).
    """
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise TypeError(f"parallel_env(): unknown option(s) {unknown}; valid options are "
                        f"{list(_OPTIONS)}")
    return SwarmChemParallelEnv(config, **options)


raw_env = SwarmChemParallelEnv


def env(config="water", **options):
    """The AEC version: ``parallel_to_aec(parallel_env(config, **options))`` (PettingZoo's
    converter, which adds its OrderEnforcingWrapper). PettingZoo's usual Box wrapper
    ``ClipOutOfBoundsWrapper`` is not applied: out-of-box actions raise instead of being
    clipped."""
    return parallel_to_aec(parallel_env(config, **options))


def record_episode(env, policy, path, steps: int = 1000, *, every: int = 10,
                   seed: int | None = None, fps: float | None = None) -> Path:
    """Run ``policy`` (``obs dict -> actions dict``) in ``env`` for up to ``steps`` steps and
    write every ``every``-th frame (and the first and last) to ``path`` (``.gif``/``.mp4``, via
    :func:`swarm_chem_env.render.animate`); returns the path.

    ``env`` is a ``swarm_chem_v0`` ParallelEnv in any render mode. It is reset with ``seed``;
    ``policy.reset(env.episode_seed)`` is called first if the policy has a ``reset`` method
    (so a GibbsPolicy replays the built-in controller). Frames are drawn like ``render()``
    (``render_size``, "molecules / remaining" text) and streamed to the file one at a time.
    """
    from ..render import Scene, Snapshot, animate, snapshot_frames

    base = env.unwrapped
    if not isinstance(base, SwarmChemParallelEnv):
        raise TypeError(f"record_episode: expected a swarm_chem_v0 ParallelEnv, found {env!r}")
    steps = check_int("steps", steps, min=1)
    every = check_int("every", every, min=1)
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset(base.episode_seed)

    def snapshot() -> Snapshot:
        m = base.last_metrics
        return Snapshot.from_state(
            base.sim.state, text=f"molecules {m.molecules}  remaining {m.remaining_bonds}",
            flag_anchors=True)

    def snapshots():
        nonlocal obs
        yield snapshot()
        for t in range(1, steps + 1):
            obs, *_ = env.step(policy(obs))
            if t % every == 0 or t == steps or not env.agents:
                yield snapshot()
            if not env.agents:
                break

    frames = snapshot_frames(snapshots(), scene=Scene.from_config(base.config),
                             size=base.render_size)
    return animate(frames, path, fps=fps or base.metadata["render_fps"])
