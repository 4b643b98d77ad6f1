"""B swarms of one task stepped by external velocity commands in one compiled call.

:class:`SwarmBatchEnv` is the batch-first multi-agent core the MARL trainers consume (through
:mod:`swarm_chem_env.marl.torchrl`): arrays ``(B, n, ...)`` in, arrays out, no dicts. One
:meth:`~SwarmBatchEnv.step` runs, for every swarm b, exactly what ``swarm_chem_v0``'s
``env.step`` runs through its :class:`~swarm_chem_env.Simulator` — the bond partition sensed
before the move becomes the state's, the commands move the robots (holonomic kinematics, the
velocity bound, anchors fixed), the paper's metrics and the census of the target molecule are
taken, then the new neighbourhoods, partitions and observation rows are built — so swarm b
follows ``parallel_env(task.config(), k_neighbours=K)`` reset with ``seeds[b]`` bit for bit under
the same actions (``tests/test_marl_env.py``).

====================  ==================  =====================================================
array                 shape               meaning
====================  ==================  =====================================================
``obs``               (B, n, D) float32   every robot's observation row (D = 23 + 11·K)
``actions``           (B, n, 2)           velocity commands in [−v_max, v_max] (m/s)
``reward``            (B, n) float64      the task's reward (:data:`~.tasks.REWARDS`)
``complete``          (B,) int64          complete target molecules (the census count)
``in_target``         (B, n) bool         robot is in a complete target molecule
``molecules``         (B,) int64          the paper's molecule metric (spec §4.3)
``remaining_bonds``   (B,) int64          bonds still missing
``velocity_error``    (B,) float64        the paper's velocity error
``t``                 (B,) int64          steps since the swarm's reset
====================  ==================  =====================================================

Episodes have the task's fixed horizon; :meth:`~SwarmBatchEnv.reset` takes a mask, so swarms can
restart independently (TorchRL's ``_reset``). Numpy/numba only: no torch, gymnasium or pettingzoo.
"""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Sequence

import numba
import numpy as np

from ..metrics import group_compositions, swarm_metrics_kernel
from ..physics.arena import visible_neighbours
from ..physics.bonds import bond_partition_kernel
from ..physics.kinematics import HOLONOMIC
from ..physics.neighbours import neighbour_lists
from ..physics.observation import build_observations
from ..physics.records import Motion, Partition, Sensed, StepArena, StepState, StepTables, Walls
from ..physics.step import integrate
from ..simulator import Simulator
from .tasks import REWARDS, Task, get_task, target_counts

__all__ = ["SwarmBatchEnv"]

_REWARD_CODE = {name: i for i, name in enumerate(REWARDS)}
_ACTION_TOL = 1.0e-6


@numba.njit(cache=True)
def _target_census(species, bonds, counts, bounded, target, in_target):
    """Complete copies of the molecule with per-type composition ``target`` (S,); marks their
    robots in ``in_target`` (n,). The groups are the census's (directed traversal, all
    saturated), so the count equals ``census()[formula]``."""
    n = species.shape[0]
    S = target.shape[0]
    labels, is_mol, comp = group_compositions(species, bonds, counts, bounded, S)
    g = is_mol.shape[0]
    match = np.zeros(g, np.bool_)
    found = 0
    for j in range(g):
        if is_mol[j]:
            ok = True
            for k in range(S):
                if comp[j, k] != target[k]:
                    ok = False
                    break
            match[j] = ok
            if ok:
                found += 1
    for i in range(n):
        in_target[i] = match[labels[i]]
    return found


#: What a batched step reads besides the state, the next partitions and the tables: the
#: sensing range λ, the arena as a row sees it (:data:`~..physics.records.Walls`), the
#: rows' K slots, the move's constants (:data:`~..physics.records.Motion`), the target's
#: per-type composition (S,) and the reward's code (:data:`_REWARD_CODE`).
Rules = namedtuple("Rules", "lam walls k_slots motion target reward_code")
#: What it writes: the rows (B, n, D), rewards (B, n), in-target flags (B, n), complete
#: targets (B,), metrics (B, 3: velocity error, remaining bonds, molecules), steps (B,).
Outputs = namedtuple("Outputs", "obs reward in_target complete mets t")


@numba.njit(cache=True)
def _swarm(state, b):
    """Swarm b's view of the batched state (every per-swarm array at index b)."""
    return StepState(state.pos[b], state.vel[b], state.heading[b], state.species, state.anchor,
                     state.bonds[b], state.counts[b], state.bounded[b])


@numba.njit(cache=True)
def _observe(b, state, nxt, tables, rules, obs):
    """Swarm b's sensing for its current step: neighbours, the new partition (kept in
    ``nxt``, :data:`~..physics.records.Partition` (B, ...)) and the observation rows —
    ``Simulator.sense`` + ``observations(K)``."""
    one = _swarm(state, b)
    w = rules.walls
    start, index, _ = neighbour_lists(one.pos, rules.lam)
    start, index = visible_neighbours(w.kind, w.params, one.pos, start, index)
    nb, nc, nd = bond_partition_kernel(one.species, tables.orbitals[b], tables.bound_t[b],
                                       tables.prec, one.bonds, one.counts, start, index)
    nxt.bonds[b] = nb
    nxt.counts[b] = nc
    nxt.bounded[b] = nd
    build_observations(one, tables.orbitals[b], Partition(nb, nc, nd),
                       Sensed(start, index, rules.k_slots), w, obs[b])


@numba.njit(cache=True)
def _rewards(b, code, counts, bound_r, out, prev_done, prev_mo):
    """Swarm b's per-robot rewards of the task's reward ``code`` (after its metrics)."""
    for i in range(out.reward.shape[1]):
        if code == 0:
            out.reward[b, i] = 1.0 if out.in_target[b, i] else 0.0
        elif code == 1:
            out.reward[b, i] = out.complete[b] - prev_done
        elif code == 2:
            out.reward[b, i] = out.mets[b, 2] - prev_mo
        else:
            held = 0
            for k in range(counts.shape[1]):
                held += counts[i, k]
            out.reward[b, i] = held / bound_r[i]


@numba.njit(cache=True)
def _step_batch(v, state, nxt, tables, arena, rules, out):
    """One env step of every swarm (see the module docstring): records ``state``
    (:data:`~..physics.records.StepState`, (B, ...)), ``nxt`` (the partitions sensed at the
    last step), ``tables`` (:data:`~..physics.records.StepTables`, (B, ...) where per swarm),
    ``arena`` (:data:`~..physics.records.StepArena`), ``rules`` (:data:`Rules`), ``out``
    (:data:`Outputs`; the previous metrics row is read for the delta rewards)."""
    for b in range(state.pos.shape[0]):
        state.bonds[b] = nxt.bonds[b]
        state.counts[b] = nxt.counts[b]
        state.bounded[b] = nxt.bounded[b]
        one = _swarm(state, b)
        integrate(one, arena, v[b], rules.motion)
        ve, rb, mo = swarm_metrics_kernel(one.vel, one.bonds, one.counts, one.bounded,
                                          tables.bound_r[b])
        prev_mo = out.mets[b, 2]
        prev_done = out.complete[b]
        out.complete[b] = _target_census(one.species, one.bonds, one.counts, one.bounded,
                                         rules.target, out.in_target[b])
        out.mets[b, 0] = ve
        out.mets[b, 1] = rb
        out.mets[b, 2] = mo
        _rewards(b, rules.reward_code, one.counts, tables.bound_r[b], out, prev_done, prev_mo)
        out.t[b] += 1
        _observe(b, state, nxt, tables, rules, out.obs)


class SwarmBatchEnv:
    """B swarms of one :class:`~swarm_chem_env.marl.Task` (see the module docstring).

    Parameters
    ----------
    task : a task name of :data:`~swarm_chem_env.marl.TASKS` or a :class:`Task`.
    num_envs : B, the number of swarms.
    seed : the swarms' episode seeds are ``seed``, ``seed + 1``, … at the first reset; later
        resets continue the count (each swarm's next episode takes the next unused seed), so a
        run's seeds are a function of ``seed`` alone.
    """

    def __init__(self, task, num_envs: int, seed: int = 0):
        self.task: Task = get_task(task)
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or \
                num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, found {num_envs!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, found {seed!r}")
        self.config = c = self.task.config()
        if c.anchor_schedule:
            raise ValueError(f"task {self.task.name!r}: its swarm has an anchor_schedule, which "
                             "the batched env does not run; use swarm_chem_v0")
        if c.world.dim != 2:
            raise ValueError(f"task {self.task.name!r}: expected a 2-D swarm, found world.dim "
                             f"{c.world.dim}; the batched MARL env, its models and its TorchRL "
                             "specs are planar: use swarm_chem_v0 (parallel_env) or SwarmBatch "
                             "for 3-D swarms")
        self._sim = sim = Simulator(c, seed=0)
        if np.any(sim.kernel_inputs.kinds != HOLONOMIC):
            raise ValueError(f"task {self.task.name!r}: the batched env takes holonomic robots "
                             "only (velocity commands); use swarm_chem_v0 for differential drive")
        self.num_envs = B = int(num_envs)
        self.n_agents = n = sim.n
        S, M = c.n_species, c.max_bond
        self.k_neighbours = K = self.task.k_neighbours
        self.obs_dim = sim.obs_layout(K).size
        self.v_max = c.world.v_max
        self.horizon = self.task.horizon
        self.species = sim.state.species.copy()
        self.agent_names = tuple(c.robot_names)
        self._target = np.asarray(target_counts(c, self.task.target), np.int64)
        self._reward_code = _REWARD_CODE[self.task.reward]
        self.pos = np.zeros((B, n, 2))
        self.vel = np.zeros((B, n, 2))
        self.heading = np.zeros((B, n))
        self.bonds = np.zeros((B, n, S, M), np.int32)
        self.counts = np.zeros((B, n, S), np.int32)
        self.bounded = np.zeros((B, n), bool)
        self._nxt = Partition(np.zeros((B, n, S, M), np.int32), np.zeros((B, n, S), np.int32),
                              np.zeros((B, n), bool))
        t = sim.tables
        self._orbitals = np.repeat(t.orbitals[None], B, axis=0)
        self._bound = np.repeat(t.bound[None], B, axis=0)
        self._bound_r = np.repeat(sim.kernel_inputs.bound[None], B, axis=0)
        self.obs = np.zeros((B, n, self.obs_dim), np.float32)
        self.reward = np.zeros((B, n))
        self.in_target = np.zeros((B, n), bool)
        self.complete = np.zeros(B, np.int64)
        self.metrics = np.zeros((B, 3))
        self.t = np.zeros(B, np.int64)
        self._records(sim)
        self.episode_seeds = np.zeros(B, np.int64)
        self._next_seed = int(seed)
        self._all = np.ones(B, bool)

    def _records(self, sim) -> None:
        """The compiled step's records over this env's arrays (views: they see every reset)."""
        c, a, k, t = self.config, sim.arena, sim.kernel_inputs, sim.tables
        w = c.world
        self._state = StepState(self.pos, self.vel, self.heading, self.species,
                                sim.state.anchor, self.bonds, self.counts, self.bounded)
        self._tables = StepTables(self._bound_r, self._orbitals, self._bound, t.precedence,
                                  t.mass, t.pair)
        self._arena = StepArena(a.params, k.kinds, k.kinematics_params)
        motion = Motion(float(w.dt), float(w.v_max), c.controller.velocity_bound == "l2")
        self._rules = Rules(float(w.sensing), Walls(a.kind, a.params, a.n_features),
                            self.k_neighbours, motion, self._target, self._reward_code)
        self._out = Outputs(self.obs, self.reward, self.in_target, self.complete, self.metrics,
                            self.t)

    # ---- reset ------------------------------------------------------------------------------
    def seed_episodes(self, first: int) -> None:
        """The next restarted swarms take episode seeds ``first``, ``first + 1``, …"""
        if isinstance(first, bool) or not isinstance(first, (int, np.integer)) or first < 0:
            raise ValueError(f"seed: expected an integer >= 0, found {first!r}")
        self._next_seed = int(first)

    def reset(self, mask=None, seeds: Sequence[int] | None = None) -> np.ndarray:
        """Restart the swarms where ``mask`` (B,) bool is true (default: all) from fresh
        episode seeds (or the given ``seeds``, one per restarted swarm); returns ``obs``."""
        mask = self._all if mask is None else np.asarray(mask, bool).reshape(self.num_envs)
        idx = np.flatnonzero(mask)
        if seeds is None:
            seeds = range(self._next_seed, self._next_seed + idx.size)
            self._next_seed += idx.size
        seeds = [int(s) for s in seeds]
        if len(seeds) != idx.size:
            raise ValueError(f"reset: expected one seed per restarted swarm ({idx.size}), "
                             f"found {len(seeds)}")
        sim = self._sim
        for b, s in zip(idx, seeds, strict=True):
            st = sim.reset(s)
            self.pos[b], self.vel[b], self.heading[b] = st.positions, st.velocities, st.heading
            self.bonds[b], self.counts[b], self.bounded[b] = st.bonds, st.bond_counts, st.bounded
            m = sim.metrics()
            self.metrics[b] = (m.velocity_error, m.remaining_bonds, m.molecules)
            self.episode_seeds[b] = s
        self.t[idx] = 0
        self.complete[idx] = 0
        self.in_target[idx] = False
        self.reward[idx] = 0.0
        self._observe(idx)
        return self.obs

    def _observe(self, idx: np.ndarray) -> None:
        for b in idx:
            _observe(int(b), self._state, self._nxt, self._tables, self._rules, self.obs)

    # ---- step -------------------------------------------------------------------------------
    def check_actions(self, actions) -> np.ndarray:
        """``actions`` as a C-contiguous float64 (B, n, 2) array, or one clear error."""
        v = np.ascontiguousarray(actions, np.float64)
        shape = (self.num_envs, self.n_agents, 2)
        if v.shape != shape:
            raise ValueError(f"actions: expected shape {shape} (swarms, robots, velocity), "
                             f"found {v.shape}")
        lim = self.v_max * (1.0 + _ACTION_TOL)
        if not np.abs(v).max(initial=0.0) <= lim:  # also NaN
            raise ValueError(f"actions: expected finite velocities within ±{self.v_max} m/s, "
                             f"found max |a| = {np.abs(v).max()}; actions are not clipped — "
                             "clip them in the policy")
        return v

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance every swarm one step with ``actions`` (B, n, 2); returns ``(obs, reward,
        done)`` (done (B,): the horizon reached; the swarm waits for :meth:`reset`)."""
        v = self.check_actions(actions)
        if np.any(self.t >= self.horizon):
            raise RuntimeError("step(): some swarms reached the horizon; reset them first "
                               "(reset(mask=env.done))")
        self.step_checked(v)
        return self.obs, self.reward, self.done

    def step_checked(self, v: np.ndarray) -> None:
        """:meth:`step` for commands the caller has checked (C-contiguous float64)."""
        _step_batch(v, self._state, self._nxt, self._tables, self._arena, self._rules,
                    self._out)

    @property
    def done(self) -> np.ndarray:
        """(B,) bool: the swarm has run the task's horizon."""
        return self.t >= self.horizon

    @property
    def molecules(self) -> np.ndarray:
        return self.metrics[:, 2].astype(np.int64)

    def __repr__(self) -> str:
        return (f"SwarmBatchEnv(task={self.task.name!r}, num_envs={self.num_envs}, "
                f"n_agents={self.n_agents}, obs_dim={self.obs_dim})")
