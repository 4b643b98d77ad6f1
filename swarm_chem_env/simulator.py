"""The numerical simulator: the authors' GRF swarm, synchronous, deterministic, compiled.

One iteration (spec §2.2), for every robot at once (Jacobi update):

1. neighbourhoods within λ from the snapshot positions, sorted by distance;
2. new bond partitions from the neighbours' *previous* partitions (:mod:`.bonds`);
3. observation rows from the snapshot (:mod:`.observation`);
4. new velocities by the Gibbs/MH controller on those rows (:mod:`.physics.sampler`) — or
   velocities given by the caller (the PettingZoo env passes its agents' actions);
5. explicit Euler q ← q + v·dt (anchors keep their velocity and position);
6. metrics (velocity error, remaining bonds, molecules) on the updated state.

Example
-------
>>> from swarm_chem_env import Simulator, load_config
>>> sim = Simulator(load_config("water"), seed=3)
>>> for _ in range(100):
...     m = sim.step()
>>> m.molecules, sim.census()  # doctest: +SKIP
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ._checks import check_int
from .configs import SwarmConfig, load_config
from .metrics import METRICS, MetricColumn, swarm_metrics_kernel
from .metrics import census as _census
from .physics.arena import arena_for, visible_neighbours
from .physics.bonds import bond_partition_kernel, empty_bonds
from .physics.constraints import Constraints
from .physics.kinematics import (
    HOLONOMIC,
    KINEMATICS,
    kinematics_params,
    move_native,
    saturate_rows,
)
from .physics.neighbours import neighbour_lists
from .physics.observation import ObsLayout, build_observations
from .physics.records import Motion, Partition, Sampler, Sensed, Walls
from .physics.rng import STREAM_HEADING, STREAM_INIT, uniforms
from .physics.sampler import controller_params, gibbs_velocities
from .physics.step import (
    StepArena,
    StepControl,
    StepState,
    StepTables,
    advance,
    advance_many,
    integrate,
)
from .physics.tables import SpeciesTables
from .protocol import PAPER_ITERATIONS
from .state import StateFileError, SwarmState, load_constraints, load_state, save_state

__all__ = ["Simulator", "StepMetrics", "RunResult", "Sensing", "run_swarm", "initial_state"]

#: iterations per compiled call of :meth:`Simulator.run` / :meth:`Simulator.advance` (between two
#: calls: progress bars, Ctrl-C, anchor schedules — which cut a chunk where a move is due)
CHUNK = 1000


@dataclass(frozen=True)
class StepMetrics:
    """The metrics of one iteration: the paper's three, and ``extra`` = the values of the
    columns added with :func:`~swarm_chem_env.metrics.register_metric`, by name."""

    iteration: int
    velocity_error: float
    remaining_bonds: int
    molecules: int
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """``{name: value}``: the paper's metrics, then the others of the swarm's columns."""
        return {"iteration": self.iteration, "velocity_error": self.velocity_error,
                "remaining_bonds": self.remaining_bonds, "molecules": self.molecules,
                **self.extra}

    def row(self, columns=None) -> tuple:
        """The values in the order of ``columns`` (names; default: as :meth:`as_dict`)."""
        d = self.as_dict()
        return tuple(d.values()) if columns is None else tuple(d.get(c, np.nan)
                                                                  for c in columns)


@dataclass
class RunResult:
    metrics: np.ndarray  # (steps, len(columns)) float64: the swarm's metric columns
    census: dict  # formula (Hill order) -> count, final state
    state: SwarmState  # final state
    config: SwarmConfig
    wall_time: float = 0.0  # seconds
    columns: tuple = field(default_factory=lambda: METRICS.names)
    specs: tuple = ()  # the columns' MetricColumn declarations (the simulator's own)

    @property
    def final(self) -> dict:
        """The last iteration's metrics, ``{name: value}`` with each column's type."""
        own = {c.name: c for c in self.specs}
        return {c: own[c].cast(v) if c in own else METRICS[c].cast(v) if c in METRICS
                else float(v) for c, v in zip(self.columns, self.metrics[-1], strict=True)}


@dataclass
class Sensing:
    """What every robot senses at the current step (cached until the step is taken)."""

    step: int
    nbr_start: np.ndarray  # (n+1,) int64 CSR offsets
    nbr_index: np.ndarray  # (m,) int64 neighbour ids, each list sorted by distance
    bonds: np.ndarray  # (n, S, M) int32 new partition
    bond_counts: np.ndarray  # (n, S) int32
    bounded: np.ndarray  # (n,) bool new saturation flags
    obs: np.ndarray | None = None  # (n, layout(K_max).size) float32, built lazily
    _obs_k: dict = field(default_factory=dict)

    @property
    def max_neighbours(self) -> int:
        return int(np.max(np.diff(self.nbr_start))) if self.nbr_start.size > 1 else 0


def initial_state(config: SwarmConfig, seed: int) -> SwarmState:
    """The authors' initial conditions (spec §2.1) from a seeded counter-based generator.

    Robots are created species block by species block (``config.spawn_blocks``); robot r takes
    four uniforms u: q = 2·s·W·(u − 0.5) per axis with s = ``init_spread`` (0.9), and
    v likewise with ``init_velocity_spread`` (default: the same spread, so up to ±4.5 m/s,
    unclipped). Anchors go to ``config.anchor_positions`` at rest, when given. Differential-drive
    robots take a heading uniform in [−π, π) from a stream of their own (so that the positions
    and velocities are those of holonomic robots with the same seed); others have heading 0.
    """
    w = config.world
    species = np.concatenate([np.full(config.species[k].count, k, np.int32)
                              for k in config.spawn_blocks])
    n = species.size
    D = w.dim
    u = uniforms(np.uint64(seed), STREAM_INIT, 0, np.arange(n, dtype=np.int64), 2 * D)
    vs = w.velocity_spread
    pos = 2.0 * w.init_spread * w.half_width * (u[:, 0:D] - 0.5)
    vel = 2.0 * vs * w.half_width * (u[:, D:2 * D] - 0.5)
    bonds, counts = empty_bonds(n, config.n_species, config.max_bond)
    anchor = np.array([config.species[t].anchor for t in species], bool)
    if config.anchor_positions:
        pos[anchor] = np.array(config.anchor_positions, float)
        vel[anchor] = 0.0
    heading = np.zeros(n)
    uni = robot_kinds(config, species) != HOLONOMIC
    if uni.any():
        h = uniforms(np.uint64(seed), STREAM_HEADING, 0, np.arange(n, dtype=np.int64), 1)[:, 0]
        heading[uni] = 2.0 * np.pi * (h[uni] - 0.5)
    return SwarmState(positions=np.ascontiguousarray(pos), velocities=np.ascontiguousarray(vel),
                      species=species, bonds=bonds, bond_counts=counts,
                      bounded=np.zeros(n, bool), anchor=anchor, step=0, seed=int(seed),
                      heading=heading)


def robot_kinds(config: SwarmConfig, species: np.ndarray) -> np.ndarray:
    """Each robot's kinematics kind (its species', else the world's), ``(n,)`` int64."""
    per_type = np.array([KINEMATICS[s.kinematics or config.world.kinematics]
                         for s in config.species], np.int64)
    return per_type[species]


class KernelInputs(NamedTuple):
    """What the compiled step takes besides the state and the species tables, for callers
    that run the kernels themselves (:class:`~swarm_chem_env.SwarmBatch`,
    ``benchmarks/profile_step.py``): the controller's float and int parameters, the arena's
    parameters, each robot's kinematics kind, the kinematics parameters, the robot ids (the
    counter-based draws' streams) and each robot's bound (int32). Read-only by convention."""

    f_params: np.ndarray
    i_params: np.ndarray
    arena_params: tuple
    kinds: np.ndarray
    kinematics_params: np.ndarray
    ids: np.ndarray
    bound: np.ndarray


class Simulator:
    """A swarm under the authors' rules. ``step()`` runs the built-in GRF–MH controller;
    ``step(velocities)`` applies given velocity commands instead.

    Parameters
    ----------
    config : SwarmConfig, preset name or YAML path.
    seed : run seed (default ``config.seed``). Same config + seed → the same trajectory, bit for
        bit.
    initial_state : optional ``callable(config, seed) -> SwarmState`` (default
        :func:`initial_state`), e.g. to place anchors for the bridge experiment.
    metrics : the added metric columns (:class:`~swarm_chem_env.metrics.MetricColumn` with a
        ``compute``) this simulator computes after every step, after the built-in ones; the
        default is those registered in this process (:func:`~swarm_chem_env.register_metric`).
        The columns are the simulator's own (:attr:`metric_columns`): a worker process given
        them needs nothing registered.
    """

    def __init__(self, config, seed: int | None = None, *,
                 initial_state: Callable[[SwarmConfig, int], SwarmState] | None = None,
                 metrics: Sequence[MetricColumn] | None = None):
        self.config = load_config(config)
        self._init_fn = initial_state or globals()["initial_state"]
        c = self.config
        self.tables = SpeciesTables.from_config(c)
        self._params = controller_params(c)
        self.arena = arena_for(c)
        self._arena_params = self.arena.params
        self._kparams = kinematics_params()
        self._schedule = self._compile_schedule()
        self.metric_columns = METRICS.for_config(c, metrics)
        self._computed = tuple(m for m in self.metric_columns if m.compute is not None)
        self.reset(seed)

    # ---- state ----------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> SwarmState:
        seed = self.config.seed if seed is None else seed
        seed = check_int("seed", seed, min=0, max=2**63 - 1)
        self.set_state(self._init_fn(self.config, seed))
        self._apply_schedule()
        return self.state

    def set_state(self, state: SwarmState) -> None:
        """Replace the state (e.g. a hand-built one); validated against the config."""
        c = self.config
        n = state.positions.shape[0]
        M = c.max_bond
        D = c.world.dim
        expect = {"positions": (n, D), "velocities": (n, D), "species": (n,),
                  "bonds": (n, c.n_species, M), "bond_counts": (n, c.n_species),
                  "bounded": (n,), "anchor": (n,), "heading": (n,)}
        bonds = np.asarray(state.bonds)
        if bonds.ndim == 3 and bonds.shape[:2] == (n, c.n_species) and bonds.shape[2] < M:
            # a narrower bond-slot width (e.g. a state saved with another max_bond): pad
            bonds = np.concatenate(
                [bonds, np.full((n, c.n_species, M - bonds.shape[2]), -1, bonds.dtype)], axis=2)
        for f, shp in expect.items():
            a = bonds if f == "bonds" else np.asarray(getattr(state, f))
            if a.shape != shp:
                raise ValueError(f"state.{f}: expected shape {shp}, found {a.shape}")
        if n and int(np.max(state.bond_counts, initial=0)) > M:
            raise ValueError(f"state.bond_counts: expected counts <= max_bond = {M}, found "
                             f"{int(np.max(state.bond_counts))}")
        if not (np.all(np.isfinite(state.positions)) and np.all(np.isfinite(state.velocities))):
            raise ValueError("state: positions/velocities contain NaN or inf")
        if n and (state.species.min() < 0 or state.species.max() >= c.n_species):
            raise ValueError(f"state.species: expected type indices in [0, {c.n_species})")
        self.state = SwarmState(
            positions=np.ascontiguousarray(state.positions, np.float64),
            velocities=np.ascontiguousarray(state.velocities, np.float64),
            species=np.ascontiguousarray(state.species, np.int32),
            bonds=np.ascontiguousarray(bonds, np.int32),
            bond_counts=np.ascontiguousarray(state.bond_counts, np.int32),
            bounded=np.ascontiguousarray(state.bounded, bool),
            anchor=np.ascontiguousarray(state.anchor, bool), step=int(state.step),
            seed=int(state.seed), heading=np.ascontiguousarray(
                np.zeros(n) if state.heading is None else state.heading, np.float64))
        self._bound = self.tables.bound[self.state.species].astype(np.int32)
        self._ids = np.arange(n, dtype=np.int64)
        self._kinds = robot_kinds(c, self.state.species)
        self._anchor_ids = np.flatnonzero(self.state.anchor)
        self._sensing: Sensing | None = None

    @property
    def kernel_inputs(self) -> KernelInputs:
        """The compiled step's other inputs (:class:`KernelInputs`) for the current state and
        constraints."""
        f, i = self._params
        return KernelInputs(f, i, self._arena_params, self._kinds, self._kparams, self._ids,
                            self._bound)

    def step_records(self) -> tuple[StepState, StepTables, StepControl, StepArena]:
        """The compiled step's inputs as its four records (:mod:`.physics.step`): the state
        now, the species tables and bound in force, the controller with this run's seed, the
        arena and kinematics."""
        st, t = self.state, self.tables
        f, i = self._params
        return (self._state_record(),
                StepTables(self._bound, t.orbitals, t.bound, t.precedence, t.mass, t.pair),
                StepControl(self.config.world.sensing, f, i, self._ids, np.uint64(st.seed)),
                StepArena(self._arena_params, self._kinds, self._kparams))

    def _state_record(self) -> StepState:
        """The state now as the kernels' :data:`~.physics.records.StepState` (views)."""
        st = self.state
        return StepState(st.positions, st.velocities, st.heading, st.species, st.anchor,
                         st.bonds, st.bond_counts, st.bounded)

    # ---- anchors --------------------------------------------------------------------------
    @property
    def anchor_ids(self) -> np.ndarray:
        """Robot ids of the anchors, in order (anchor k is ``anchor_ids[k]``)."""
        return self._anchor_ids

    def move_anchor(self, k: int, position, velocity=None) -> None:
        """Put anchor ``k`` (index among the anchors) at ``position`` (x, y) metres ((x, y, z)
        in 3-D), with the velocity its neighbours will sense (default at rest), as the paper's
        experimenters did by hand; takes effect at the next step (its sensing is redone)."""
        na = self._anchor_ids.size
        k = check_int("anchor", k, min=0, max=na - 1) if na else None
        if k is None:
            raise ValueError("move_anchor: this swarm has no anchor robots")
        D = self.config.world.dim
        p = np.asarray(position, np.float64)
        v = np.zeros(D) if velocity is None else np.asarray(velocity, np.float64)
        if p.shape != (D,) or not np.all(np.isfinite(p)) or v.shape != (D,) or not np.all(
                np.isfinite(v)):
            what = "(x, y)" if D == 2 else "(x, y, z)"
            raise ValueError(f"move_anchor: expected finite {what} position and velocity, found "
                             f"{position!r}, {velocity!r}")
        i = self._anchor_ids[k]
        self.state.positions[i] = p
        self.state.velocities[i] = v
        self._sensing = None

    def _compile_schedule(self) -> list:
        """The anchor schedule as (first step, last step or None, anchor, kind, x, y)."""
        dt = self.config.world.dt
        out = []
        for m in self.config.anchor_schedule:
            s0 = int(np.ceil(m.t / dt - 1e-9))
            if m.position is not None:
                out.append((s0, None, m.anchor, "position", *m.position))
            else:
                s1 = int(np.ceil(m.until / dt - 1e-9))
                out.append((s0, s1, m.anchor, "velocity", *m.velocity))
        return out

    def _apply_schedule(self) -> None:
        """Scheduled anchor moves due before the step ``state.step`` runs."""
        if not self._schedule:
            return
        s = self.state.step
        dt = self.config.world.dt
        for s0, s1, k, kind, x, y in self._schedule:
            if kind == "position":
                if s == s0:
                    self.move_anchor(k, (x, y))
            elif s0 <= s < s1:
                i = self._anchor_ids[k]
                p = self.state.positions[i]
                self.move_anchor(k, (p[0] + x * dt, p[1] + y * dt), (x, y))
            elif s == s1:
                i = self._anchor_ids[k]
                self.move_anchor(k, self.state.positions[i])

    # ---- bond constraints -----------------------------------------------------------------
    @property
    def constraints(self) -> Constraints:
        """The bond constraints in force as one :class:`~swarm_chem_env.Constraints` value
        (``.bound`` (S,), ``.orbitals`` (S, S), read-only int64 arrays): what
        :meth:`set_constraints` takes back."""
        return self.tables.bond_constraints

    @property
    def bond_constraints(self) -> Constraints:
        """The same value as :attr:`constraints` (its earlier name)."""
        return self.tables.bond_constraints

    def set_constraints(self, constraints=None, *, bound=None, orbitals=None) -> None:
        """Swap the bond constraints between two steps (the other species tables are kept).

        Either one :class:`~swarm_chem_env.Constraints` (``sim.set_constraints(c)``: checked
        when it was built, here only against ``config.max_bond``), or, by name, ``bound`` (S,)
        totals >= 1 and ``orbitals`` (S, S) capacities in [0, ``config.max_bond``], either
        omitted (kept as is). Nothing is rebuilt or recompiled and the state keeps its shape.
        Bonds the new constraints no longer allow are dropped by the next step's partition, as
        the rule does (existing bonds persist only within the new capacities); robots'
        saturation flags are those of the last partition until then.
        """
        self.tables = self.tables.with_constraints(constraints, bound=bound, orbitals=orbitals)
        self._bound = self.tables.bound[self.state.species].astype(np.int32)
        self._sensing = None

    def save(self, path: str | Path) -> Path:
        """Write the state, the config and the bond constraints in force (``.npz``): a run
        resumed from it continues exactly, across :meth:`set_constraints` changes too."""
        return save_state(self.state, path, self.config, constraints=self.bond_constraints)

    @classmethod
    def load(cls, path: str | Path, config=None, *,
             metrics: Sequence[MetricColumn] | None = None) -> Simulator:
        """A simulator resumed from a state file (config from the file unless given;
        ``metrics`` as in :class:`Simulator`)."""
        state, cfg = load_state(path)
        if config is None:
            if cfg is None:
                raise ValueError(f"state file {str(path)!r} holds no config; pass config=")
            config = SwarmConfig.from_dict(cfg)
        sim = cls(config, seed=state.seed, metrics=metrics)
        sim.set_state(state)
        cons = load_constraints(path)
        if cons is not None:
            try:
                sim.set_constraints(cons)
            except ValueError as exc:
                raise StateFileError(f"state file {path}: its bond constraints do not fit the "
                                     f"config ({exc}); pass the config it was saved with"
                                     ) from None
        return sim

    @property
    def n(self) -> int:
        return self.state.positions.shape[0]

    # ---- one iteration --------------------------------------------------------------------
    def sense(self) -> Sensing:
        """Neighbourhoods and new bond partitions for the current step (cached)."""
        s = self._sensing
        st = self.state
        if s is not None and s.step == st.step:
            return s
        t = self.tables
        start, index, _ = neighbour_lists(st.positions, self.config.world.sensing)
        start, index = visible_neighbours(self.arena.kind, self._arena_params, st.positions,
                                          start, index)
        bonds, counts, bounded = bond_partition_kernel(
            st.species, t.orbitals, t.bound, t.precedence, st.bonds, st.bond_counts, start,
            index)
        self._sensing = Sensing(st.step, start, index, bonds, counts, bounded)
        return self._sensing

    def obs_layout(self, k_neighbours: int) -> ObsLayout:
        """The layout of observation rows with ``k_neighbours`` neighbour slots."""
        return ObsLayout(self.config.n_species, int(k_neighbours), self.arena.n_features,
                         self.config.world.dim)

    def observations(self, k_neighbours: int | None = None) -> np.ndarray:
        """Observation rows (n, ObsLayout(S, K).size) float32 for the current step.

        ``k_neighbours=None`` uses the largest neighbourhood of this step (nothing truncated).
        """
        s = self.sense()
        k = s.max_neighbours if k_neighbours is None else int(k_neighbours)
        cached = s._obs_k.get(k)
        if cached is not None:
            return cached
        a = self.arena
        out = np.empty((self.n, self.obs_layout(k).size), np.float32)
        build_observations(self._state_record(), self.tables.orbitals,
                           Partition(s.bonds, s.bond_counts, s.bounded),
                           Sensed(s.nbr_start, s.nbr_index, k),
                           Walls(a.kind, self._arena_params, a.n_features), out)
        s._obs_k[k] = out
        return out

    def controller_velocities(self) -> np.ndarray:
        """The built-in controller's new velocities (n, D) for the current step."""
        f, i = self._params
        return gibbs_velocities(self.observations(None), self._ids, self.state.step,
                                np.uint64(self.state.seed),
                                Sampler(f, i, self.tables.mass, self.tables.pair,
                                        self._arena_params))

    def step(self, velocities: np.ndarray | None = None) -> StepMetrics:
        """Advance one iteration; ``velocities`` (n, D) replaces the built-in controller
        (D = ``world.dim``: 2, or 3 in 3-D).

        Velocities are holonomic commands for every robot (differential-drive robots follow
        them through their heading controller); :meth:`step_native` takes (linear, angular)
        for those instead."""
        if velocities is None and self._sensing is None:
            return self._advance()
        if velocities is None:
            v = self.controller_velocities()
        else:
            v = self._commands(velocities, "velocities")
        return self.apply_commands(v)

    def step_native(self, commands: np.ndarray) -> StepMetrics:
        """Advance one iteration with each robot's own commands (n, 2): a velocity for a
        holonomic robot, (linear m/s, angular rad/s) for a differential-drive one."""
        v = self._commands(commands, "commands")
        return self.apply_commands(v, native=True)

    def _commands(self, a, name: str) -> np.ndarray:
        v = np.array(a, dtype=np.float64)
        D = self.config.world.dim
        if v.shape != (self.n, D):
            raise ValueError(f"{name}: expected shape ({self.n}, {D}) (one {D}-D command per "
                             f"robot), found {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name}: contain NaN or inf")
        return v

    def apply_commands(self, v: np.ndarray, native: bool = False) -> StepMetrics:
        """Advance one iteration with commands ``v`` that the caller has already checked:
        (n, D) float64, C-contiguous, finite (:meth:`step` / :meth:`step_native` check and copy
        them; an adapter that validates its own actions, such as the PettingZoo env, calls this
        to avoid doing it twice). ``native``: (linear, angular) for differential-drive robots,
        as :meth:`step_native`. Steps 5–6: the velocity bound, the move (anchors fixed), the
        new partitions, the metrics."""
        s = self.sense()
        st = self.state
        st.bonds, st.bond_counts, st.bounded = s.bonds, s.bond_counts, s.bounded
        w = self.config.world
        l2 = self.config.controller.velocity_bound == "l2"
        state = self._state_record()
        arena = StepArena(self._arena_params, self._kinds, self._kparams)
        motion = Motion(float(w.dt), float(w.v_max), bool(l2))
        (move_native if native else integrate)(state, arena, v, motion)
        ve, rb, mo = swarm_metrics_kernel(st.velocities, st.bonds, st.bond_counts, st.bounded,
                                          self._bound)
        it = st.step
        st.step += 1
        self._sensing = None
        self._apply_schedule()
        return self._metrics(it, ve, rb, mo)

    def _advance(self) -> StepMetrics:
        st = self.state
        new, ve, rb, mo = advance(*self.step_records(), st.step)
        st.bonds, st.bond_counts, st.bounded = new.bonds, new.counts, new.bounded
        it = st.step
        st.step += 1
        self._apply_schedule()
        return self._metrics(it, ve, rb, mo)

    def _metrics(self, it, ve, rb, mo) -> StepMetrics:
        extra = self._computed
        if not extra:
            return StepMetrics(it, float(ve), int(rb), int(mo))
        cache: dict = {}  # this iteration's work shared between columns
        return StepMetrics(it, float(ve), int(rb), int(mo),
                           {c.name: c.evaluate(self, cache) for c in extra})

    def bound_velocities(self, v: np.ndarray) -> np.ndarray:
        """The robots' velocity bound (config ``velocity_bound``) applied to commands (n, D);
        the identity on commands already within it."""
        return saturate_rows(np.ascontiguousarray(v, np.float64), self.config.world.v_max,
                             self.config.controller.velocity_bound == "l2")

    def run(self, steps: int, *, progress: bool = False,
            callback: Callable[[Simulator, StepMetrics], None] | None = None) -> RunResult:
        """Run ``steps`` iterations of the built-in controller; metrics per iteration.

        Without a ``callback`` and without metric columns computed in Python (e.g. the
        bridge's), the iterations run in compiled chunks of up to :data:`CHUNK` that write the
        metric rows themselves; otherwise one step at a time. Both give the same bits."""
        steps = int(check_int("steps", steps, min=1))
        columns = tuple(c.name for c in self.metric_columns)
        out = np.empty((steps, len(columns)))
        plain = not self._computed
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=steps, unit="it", desc=self.config.name, leave=False)
        t0 = time.perf_counter()
        t = 0
        while t < steps:
            if plain and callback is None:
                k = self._chunk(out[t:], steps - t)
                m = self._row_metrics(out[t + k - 1])
            else:
                m, k = self.step(), 1
                out[t] = (m.iteration, m.velocity_error, m.remaining_bonds, m.molecules) \
                    if plain else m.row(columns)
                if callback is not None:
                    callback(self, m)
            t += k
            if bar is not None and (t - bar.n >= 50 or t == steps):
                bar.update(t - bar.n)
                bar.set_postfix(molecules=m.molecules, remaining=m.remaining_bonds)
        if bar is not None:
            bar.close()
        return RunResult(out, self.census(), self.state.copy(), self.config,
                         time.perf_counter() - t0, columns, self.metric_columns)

    def advance(self, steps: int, *, python_metrics: bool = True) -> StepMetrics:
        """Run ``steps`` iterations of the built-in controller in compiled chunks, keeping only
        the last metrics: the metric columns computed in Python (e.g. the bridge's) are
        computed for the last iteration only, or not at all with ``python_metrics=False``
        (then the returned metrics are the paper's three). The trajectory is the same bits
        either way, and as :meth:`step` one iteration at a time."""
        steps = int(check_int("steps", steps, min=1))
        last_in_python = bool(self._computed) and python_metrics
        chunked = steps - 1 if last_in_python else steps
        buf = np.empty((max(1, min(chunked, CHUNK)), 4))
        t, k = 0, 0
        while t < chunked:
            k = self._chunk(buf, chunked - t)
            t += k
        if last_in_python:
            return self.step()
        return self._row_metrics(buf[k - 1])

    def _chunk(self, out: np.ndarray, limit: int) -> int:
        """Run up to ``limit`` iterations in one compiled call (fewer where :data:`CHUNK` or an
        anchor move due in between cut it), metric rows (iteration, velocity error, remaining
        bonds, molecules) into ``out``; returns how many ran."""
        if self._sensing is not None:  # this step's sensing was asked for: the step-wise path
            m = self.step()
            out[0, :4] = (m.iteration, m.velocity_error, m.remaining_bonds, m.molecules)
            return 1
        k = self._free_steps(min(limit, CHUNK, out.shape[0]))
        st = self.state
        new = advance_many(k, *self.step_records(), st.step, out[:k, :4])
        st.bonds, st.bond_counts, st.bounded = new.bonds, new.counts, new.bounded
        st.step += k
        self._apply_schedule()
        return k

    def _free_steps(self, k: int) -> int:
        """How many of the next ``k`` iterations can run before an anchor move is due."""
        s = self.state.step
        for s0, s1, *_ in self._schedule:
            if s < s0:
                k = min(k, s0 - s)
            elif s1 is not None and s < s1:  # a velocity move: the anchor moves every step
                k = 1
        return max(k, 1)

    @staticmethod
    def _row_metrics(row) -> StepMetrics:
        return StepMetrics(int(row[0]), float(row[1]), int(row[2]), int(row[3]))

    # ---- diagnostics ----------------------------------------------------------------------
    def metrics(self) -> StepMetrics:
        """Metrics of the current state (as reported after the last step)."""
        st = self.state
        ve, rb, mo = swarm_metrics_kernel(st.velocities, st.bonds, st.bond_counts, st.bounded,
                                          self._bound)
        return self._metrics(st.step - 1, ve, rb, mo)

    def census(self) -> dict:
        st = self.state
        return _census(st.species, st.bonds, st.bond_counts, st.bounded, self.config.symbols)


def run_swarm(config, seed: int | None = None, steps: int = PAPER_ITERATIONS, *,
              progress: bool = False, load_state_path: str | Path | None = None,
              metrics: Sequence[MetricColumn] | None = None) -> RunResult:
    """Run one swarm with the built-in controller (``steps`` more iterations); ``metrics``: its
    added metric columns (as :class:`Simulator`'s)."""
    if load_state_path is not None:
        sim = Simulator.load(load_state_path, load_config(config), metrics=metrics)
    else:
        sim = Simulator(config, seed, metrics=metrics)
    return sim.run(steps, progress=progress)
