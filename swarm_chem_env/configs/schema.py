"""Configuration: species, world and controller, as frozen dataclasses that validate themselves.

A swarm is described by a tuple of :class:`Species` (index ``k`` in the tuple is the species'
*type index*, the index its ``orbitals`` and everyone else's ``orbitals[k]`` refer to), a
:class:`WorldConfig` (arena, sensing, time step) and a :class:`ControllerConfig` (the Gibbs
random field potential and the Metropolis–Hastings sampler of the paper, Sec. III-B/III-C, with
every constant the paper leaves out set as the authors' code sets it; see
``shared/spec/reference-model.md`` §2.4–§2.6).

Where the paper's text and the authors' code differ (spec §7), a switch selects the variant; the
default is always the code's behaviour, because that is what produced the paper's numbers:

====================  ==========================  ==========================================
switch                default (code)              alternative (paper text)
====================  ==========================  ==========================================
``velocity_bound``    ``"linf"`` per-axis clip     ``"l2"``: Euclidean norm clip ‖v‖ ≤ v_max
``precedence``        ``"index"``: type index,     ``"charge"``: partner types by decreasing
                      highest first                charge (ties: higher index first)
``kinetic``           ``"band"``: consensus only   ``"bonded"``: consensus over the robot's
                      for safezone < d < λ         bond partition (Eq. of E_k in Sec. III-B)
``interaction``       ``"code"``: H rule, −0.5,    ``"paper"``: non-bonded +|c_i c_j| repel,
                      ×5/3 bonded rule             bonded −|c_i c_j| attract
====================  ==========================  ==========================================

Configs load from our own YAML (``to_dict`` / ``from_dict`` round-trip), from the authors' YAML
format unchanged (:mod:`.authors`), or by preset name (:mod:`.presets`):
:func:`swarm_chem_env.configs.load_config` accepts all three.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

__all__ = [
    "ConfigError",
    "Species",
    "WorldConfig",
    "ControllerConfig",
    "SwarmConfig",
    "AUTHORS_RADIUS_TO_METRES",
    "AnchorMove",
    # the checks the authors' YAML reader (configs.authors) shares
    "fail", "number", "check_keys",
]

# Chemical symbols for the species names the paper uses; others default to a capitalised prefix.
_KNOWN_SYMBOLS = {"hydrogen": "H", "oxygen": "O", "nitrogen": "N", "carbon": "C", "anchor": "X"}

# The authors' viewer draws a robot of YAML radius r as a disc of r * 0.0018 metres.
AUTHORS_RADIUS_TO_METRES = 0.0018


KINEMATICS_NAMES = ("holonomic", "unicycle-gazebo", "unicycle-real")


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field, expectation and finding."""


def fail(where: str, expected: str, found: Any, fix: str | None = None) -> ConfigError:
    msg = f"{where}: expected {expected}, found {found!r}"
    if fix:
        msg += f"; {fix}"
    return ConfigError(msg)


def number(where: str, value: Any, *, positive=False, nonneg=False, integer=False) -> Any:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        kind = "an integer" if integer else "a number"
        raise fail(where, kind, value, "write a plain numeric value")
    if integer:
        if isinstance(value, float) and not value.is_integer():
            raise fail(where, "an integer", value)
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise fail(where, "a finite number", value)
    if positive and not value > 0:
        raise fail(where, "a value > 0", value)
    if nonneg and value < 0:
        raise fail(where, "a value >= 0", value)
    return value


def check_keys(where: str, given: Mapping, allowed: Sequence[str]) -> None:
    unknown = [k for k in given if k not in allowed]
    if unknown:
        raise ConfigError(
            f"{where}: unknown key(s) {sorted(map(str, unknown))}; valid keys are {sorted(allowed)}"
        )


@dataclass(frozen=True)
class Species:
    """One robot species ("atom"), in the authors' YAML shape.

    ``orbitals[k]`` is the most bonds one robot of this species may hold with robots of type
    ``k``; ``bound`` is its total capacity B^max (its valence). ``radius`` (metres) is for drawing
    only. ``anchor`` robots never move (the paper's bridge experiment, Sec. IV-C).
    """

    name: str
    mass: float
    charge: float
    count: int
    bound: int
    orbitals: tuple[int, ...]
    radius: float = 0.1
    anchor: bool = False
    symbol: str = ""
    kinematics: str | None = None  # None: the world's

    def __post_init__(self) -> None:
        where = f"species {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise fail("species name", "a non-empty string", self.name)
        set_ = object.__setattr__
        set_(self, "mass", number(f"{where}: mass", self.mass, positive=True))
        set_(self, "charge", number(f"{where}: charge", self.charge))
        set_(self, "radius", number(f"{where}: radius", self.radius, positive=True))
        set_(self, "count", number(f"{where}: count", self.count, integer=True))
        if self.count < 0:
            raise fail(f"{where}: count", "a count >= 0", self.count, "use 0 for an unused type")
        set_(self, "bound", number(f"{where}: bound", self.bound, integer=True))
        if self.bound < 1:
            raise fail(f"{where}: bound", "a total bond capacity >= 1", self.bound)
        if isinstance(self.orbitals, (str, bytes)) or not isinstance(self.orbitals, Sequence):
            raise fail(f"{where}: orbitals", "a list of integers", self.orbitals)
        orbs = tuple(
            number(f"{where}: orbitals[{k}]", o, integer=True) for k, o in enumerate(self.orbitals)
        )
        if any(o < 0 for o in orbs):
            raise fail(f"{where}: orbitals", "non-negative capacities", list(orbs))
        set_(self, "orbitals", orbs)
        if self.bound > sum(orbs):
            raise ConfigError(
                f"{where}: bound={self.bound} exceeds the sum of its orbitals ({sum(orbs)}); "
                "lower bound or raise an orbital"
            )
        if self.kinematics is not None and self.kinematics not in KINEMATICS_NAMES:
            raise fail(f"{where}: kinematics", f"one of {list(KINEMATICS_NAMES)} or null",
                        self.kinematics)
        if not isinstance(self.anchor, bool):
            raise fail(f"{where}: anchor", "true or false", self.anchor)
        if not self.symbol:
            set_(self, "symbol", _KNOWN_SYMBOLS.get(self.name.lower(), self.name[:2].capitalize()))


@dataclass(frozen=True)
class WorldConfig:
    """Arena, sensing and kinematics.

    ``arena="square"`` (default): the square [−W, W]² of the numerical model (spec §2.1: W = 5),
    walls sensed as four offsets. ``arena="polygon"``: ``walls`` as closed polygons (default the
    square of W), sensed by ``n_rays`` rays every ``ray_step`` rad of range ``ray_range``
    (default λ), wall points counted within ``wall_cutoff`` (default 2·safezone), neighbours
    behind a wall edge hidden when ``line_of_sight`` (the authors' Gazebo node, spec §5; see
    :mod:`swarm_chem_env.physics.arena`). ``kinematics``: ``"holonomic"`` (default),
    ``"unicycle-gazebo"`` or ``"unicycle-real"`` for every species without its own
    (:mod:`swarm_chem_env.physics.kinematics`).
    """

    half_width: float = 5.0  # metres; walls at x = ±W, y = ±W (act only through the potential)
    sensing: float = 0.8  # λ, metres: neighbourhood radius (sim.yaml `sensing`)
    safezone: float = 0.8  # metres (sim.yaml `safezone`); sets the wall radius and kinetic band
    v_max: float = 1.0  # m/s (sim.yaml `velocity`)
    dt: float = 0.02  # s, explicit Euler step
    init_spread: float = 0.9  # initial positions uniform in ±init_spread·W (spec §2.1)
    init_velocity_spread: float | None = None  # velocities uniform in ±this·W; None: = init_spread
    dim: int = 2
    arena: str = "square"
    walls: tuple[tuple[tuple[float, float], ...], ...] = ()
    n_rays: int = 32
    ray_step: float = 0.2
    ray_range: float | None = None
    wall_cutoff: float | None = None
    line_of_sight: bool = True
    kinematics: str = "holonomic"

    def __post_init__(self) -> None:
        if self.arena not in ("square", "polygon"):
            raise fail("world.arena", "'square' or 'polygon'", self.arena)
        if self.kinematics not in KINEMATICS_NAMES:
            raise fail("world.kinematics", f"one of {list(KINEMATICS_NAMES)}", self.kinematics)
        polys = []
        for i, poly in enumerate(self.walls):
            if isinstance(poly, (str, bytes)) or not isinstance(poly, Sequence) or len(poly) < 2:
                raise fail(f"world.walls[{i}]", "a polygon: a list of >= 2 (x, y) vertices",
                            poly)
            pts = []
            for j, p in enumerate(poly):
                if isinstance(p, (str, bytes)) or not isinstance(p, Sequence) or len(p) != 2:
                    raise fail(f"world.walls[{i}][{j}]", "an (x, y) pair", p)
                pts.append(tuple(number(f"world.walls[{i}][{j}]", c) for c in p))
            polys.append(tuple(pts))
        object.__setattr__(self, "walls", tuple(polys))
        if polys and self.arena != "polygon":
            raise fail("world.walls", "no walls for arena 'square'", "polygons",
                        "set arena: polygon to use them")
        object.__setattr__(self, "n_rays", number("world.n_rays", self.n_rays, integer=True))
        if self.n_rays < 1:
            raise fail("world.n_rays", "an integer >= 1", self.n_rays)
        object.__setattr__(self, "ray_step", number("world.ray_step", self.ray_step,
                                                     positive=True))
        for f in ("ray_range", "wall_cutoff"):
            if getattr(self, f) is not None:
                object.__setattr__(self, f, number(f"world.{f}", getattr(self, f),
                                                    positive=True))
        if not isinstance(self.line_of_sight, bool):
            raise fail("world.line_of_sight", "true or false", self.line_of_sight)
        for f in ("half_width", "sensing", "safezone", "v_max", "dt", "init_spread"):
            object.__setattr__(self, f, number(f"world.{f}", getattr(self, f), positive=True))
        if self.init_velocity_spread is not None:
            object.__setattr__(self, "init_velocity_spread", number(
                "world.init_velocity_spread", self.init_velocity_spread, nonneg=True))
        object.__setattr__(self, "dim", number("world.dim", self.dim, integer=True))
        if self.dim not in (2, 3):
            raise fail("world.dim", "2 (the plane) or 3 (a cubic arena)", self.dim)
        if self.dim == 3 and self.arena != "square":
            raise fail("world.arena", "'square' in 3-D (the cube [-W, W]^3)", self.arena,
                        "polygon arenas are 2-D only: set dim: 2, or arena: square")
        if self.dim == 3 and self.kinematics != "holonomic":
            raise fail("world.kinematics", "'holonomic' in 3-D", self.kinematics,
                        "differential drive is 2-D only: set dim: 2, or kinematics: holonomic")

    @property
    def velocity_spread(self) -> float:
        """Initial velocities are uniform in ±velocity_spread·W per axis (default: init_spread)."""
        return self.init_spread if self.init_velocity_spread is None else \
            self.init_velocity_spread


@dataclass(frozen=True)
class ControllerConfig:
    """The GRF potential and MH sampler (paper Sec. III-B, III-C; constants from spec §2.6)."""

    mh_iterations: int = 100  # proposals per step (chain has mh_iterations + 1 states)
    burn_in: float = 0.6  # fraction of chain states discarded: floor(0.6 * 101) = 60
    proposal_sigma: float = 0.2  # m/s per axis, proposals centred on the current velocity
    temperature: float = 1.0
    epsilon: float = 0.04  # Buckingham ε
    epsilon0: float = 0.04  # Coulomb ε0
    r0: float = 0.8  # Buckingham r0
    alpha: float = 1.0  # Buckingham α (the "exponential" is e^α (1 - r/r0), linear in r)
    pair_scale: float = 0.7  # pair distances are multiplied by this
    wall_scale: float = 0.5  # wall distances are multiplied by this
    wall_radius_factor: float = 0.8  # walls sampled on a circle of radius factor * safezone
    wall_step: float = 0.1  # metres between sampled wall points
    wall_charge: float = 16.0  # charge product of a wall point (repulsive)
    nonbonded_strength: float = -0.5  # I for non-bonded pairs (negative: repulsive)
    hydrogen_strength: float = 7.0  # I for non-bonded pairs involving hydrogen
    hydrogen_type: int | None = 0  # type index of the H-like species; None disables the rule
    bonded_factor: float = 5.0 / 3.0  # I = c_i c_j * factor when both bounded flags agree
    out_of_range_penalty: float = 1.0e4
    # the Gazebo/real-robot model of the bridge experiment (spec §5), as options of this one
    # model; None/1.0 keep the numerical model's behaviour
    pair_scale_bonded: float | None = None  # scale for partners in the bond partition
    pair_scale_anchor: float | None = None  # scale for bonded partners that are anchors
    phi_scale: float = 1.0  # Φ is evaluated at phi_scale·d (d: the scaled distance λ is tested on)
    anchor_penalty: float | None = None  # out-of-range penalty towards an anchor
    anchor_bonded_factor: float | None = None  # I = c_i c_anchor · this when bonded to an anchor
    velocity_bound: str = "linf"
    precedence: str = "index"
    kinetic: str = "band"
    interaction: str = "code"
    # pair-energy arithmetic: float32 (default) runs the SIMD pair loop at twice the lanes of
    # float64 and reaches the same metrics (tests/test_simulator.py); "float64" for reference
    precision: str = "float32"

    _CHOICES = {
        "velocity_bound": ("linf", "l2"),
        "precedence": ("index", "charge"),
        "kinetic": ("band", "bonded"),
        "interaction": ("code", "paper"),
        "precision": ("float64", "float32"),
    }

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "mh_iterations", number("controller.mh_iterations", self.mh_iterations,
                                            integer=True))
        if self.mh_iterations < 1:
            raise fail("controller.mh_iterations", "an integer >= 1", self.mh_iterations)
        b = number("controller.burn_in", self.burn_in, nonneg=True)
        if not b < 1.0:
            raise fail("controller.burn_in", "a fraction in [0, 1)", b)
        set_(self, "burn_in", b)
        for f in ("proposal_sigma", "temperature", "epsilon0", "r0", "pair_scale", "wall_scale",
                  "wall_radius_factor", "wall_step"):
            set_(self, f, number(f"controller.{f}", getattr(self, f), positive=True))
        for f in ("epsilon", "alpha", "wall_charge", "nonbonded_strength", "hydrogen_strength",
                  "bonded_factor", "out_of_range_penalty"):
            set_(self, f, number(f"controller.{f}", getattr(self, f)))
        set_(self, "phi_scale", number("controller.phi_scale", self.phi_scale, positive=True))
        for f in ("pair_scale_bonded", "pair_scale_anchor", "anchor_penalty"):
            if getattr(self, f) is not None:
                set_(self, f, number(f"controller.{f}", getattr(self, f), positive=True))
        if self.anchor_bonded_factor is not None:
            set_(self, "anchor_bonded_factor", number("controller.anchor_bonded_factor",
                                                       self.anchor_bonded_factor))
        if self.alpha == 6.0:
            raise fail("controller.alpha", "a value other than 6 (Φ divides by α − 6)", 6.0)
        if self.hydrogen_type is not None:
            set_(self, "hydrogen_type", number("controller.hydrogen_type", self.hydrogen_type,
                                                integer=True))
        for f, choices in self._CHOICES.items():
            if getattr(self, f) not in choices:
                raise fail(f"controller.{f}", f"one of {list(choices)}", getattr(self, f))

    @property
    def burn_in_index(self) -> int:
        """First chain state averaged: ⌊burn_in · (mh_iterations + 1)⌋ (60 of 101)."""
        return int(self.burn_in * (self.mh_iterations + 1))


DEFAULT_MAX_BOND = 4  # the octet rule's largest valence (carbon): capacities 0..4 always fit

@dataclass(frozen=True)
class AnchorMove:
    """One scheduled move of an anchor robot (the paper's experimenters moved them by hand).

    ``anchor`` is the anchor's index among the anchors (id order). At simulated time ``t``
    (seconds, = iteration·dt) it jumps to ``position``; or, with ``velocity`` and ``until``, it
    moves at that velocity (m/s) from ``t`` to ``until``.
    """

    t: float
    anchor: int
    position: tuple[float, float] | None = None
    velocity: tuple[float, float] | None = None
    until: float | None = None

    def __post_init__(self) -> None:
        w = "anchor_schedule"
        set_ = object.__setattr__
        set_(self, "t", number(f"{w}: t", self.t, nonneg=True))
        set_(self, "anchor", number(f"{w}: anchor", self.anchor, integer=True))
        if self.anchor < 0:
            raise fail(f"{w}: anchor", "an anchor index >= 0", self.anchor)
        if (self.position is None) == (self.velocity is None):
            raise fail(w, "each move with either position: [x, y] or velocity: [vx, vy] and "
                           "until", {"position": self.position, "velocity": self.velocity})
        for f in ("position", "velocity"):
            v = getattr(self, f)
            if v is not None:
                if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) != 2:
                    raise fail(f"{w}: {f}", "an (x, y) pair", v)
                set_(self, f, tuple(number(f"{w}: {f}", c) for c in v))
        if self.velocity is not None:
            if self.until is None:
                raise fail(f"{w}: until", "the end time of a velocity move", None)
            set_(self, "until", number(f"{w}: until", self.until))
            if not self.until > self.t:
                raise fail(f"{w}: until", f"a time after t = {self.t}", self.until)
        elif self.until is not None:
            raise fail(f"{w}: until", "no end time for a position move", self.until)


_SWARM_KEYS = ("name", "species", "world", "controller", "seed", "spawn_order", "max_bond",
               "anchor_schedule",
               "anchor_positions")


@dataclass(frozen=True)
class SwarmConfig:
    """A whole experiment: species table, world, controller and seed.

    ``spawn_order="name"`` creates robots species block by species block in alphabetical order
    of the species names, as the authors' node does (spec §2.1: carbon, hydrogen, nitrogen,
    oxygen); ``"index"`` creates them in type-index order.
    """

    species: tuple[Species, ...]
    world: WorldConfig = field(default_factory=WorldConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    seed: int = 1
    name: str = "custom"
    spawn_order: str = "name"
    anchor_positions: tuple[tuple[float, float], ...] = ()  # metres, anchors in id order
    # bond-slot width M of the state's bond lists (n, S, M): the largest capacity any
    # constraints may set during a run; None: max(4, the largest orbital)
    max_bond: int | None = None
    anchor_schedule: tuple[AnchorMove, ...] = ()  # anchors moved during the run

    def __post_init__(self) -> None:
        if isinstance(self.species, Mapping) or not isinstance(self.species, Sequence):
            raise fail("species", "a sequence of Species", type(self.species).__name__)
        sp = tuple(self.species)
        if not sp:
            raise fail("species", "at least one species", [], "add a species with count > 0")
        for s in sp:
            if not isinstance(s, Species):
                raise fail("species", "Species instances", type(s).__name__)
        object.__setattr__(self, "species", sp)
        names = [s.name for s in sp]
        if len(set(names)) != len(names):
            raise fail("species", "unique names", names)
        if not isinstance(self.world, WorldConfig):
            raise fail("world", "a WorldConfig", type(self.world).__name__)
        if not isinstance(self.controller, ControllerConfig):
            raise fail("controller", "a ControllerConfig", type(self.controller).__name__)
        object.__setattr__(self, "seed", number("seed", self.seed, integer=True))
        if not 0 <= self.seed < 2**63:
            raise fail("seed", "an integer in [0, 2**63)", self.seed)
        if self.spawn_order not in ("name", "index"):
            raise fail("spawn_order", "'name' or 'index'", self.spawn_order)
        S = len(sp)
        for s in sp:
            if len(s.orbitals) != S:
                raise ConfigError(
                    f"species {s.name!r}: orbitals has length {len(s.orbitals)}, expected {S} "
                    f"(one capacity per species type, in the order {names})"
                )
        if sum(s.count for s in sp) == 0:
            raise fail("species", "a swarm with at least one robot", "all counts 0",
                        "set count > 0 for some species")
        for i, s in enumerate(sp):
            if s.count == 0:
                continue
            partners = [
                k for k, t in enumerate(sp)
                if s.orbitals[k] > 0 and t.orbitals[i] > 0
                and (t.count >= 2 if k == i else t.count >= 1)
            ]
            if not partners:
                raise ConfigError(
                    f"species {s.name!r}: can bond with nothing (orbitals {list(s.orbitals)}; "
                    "a bond needs a present partner type with capacity towards it as well); "
                    "give it an orbital towards a present species that has one back"
                )
        n_anchor = sum(s.count for s in sp if s.anchor)
        self._check_anchor_positions(n_anchor)
        if self.world.dim == 3:
            self._check_3d()
        moves = []
        for i, m in enumerate(self.anchor_schedule):
            if isinstance(m, Mapping):
                check_keys(f"anchor_schedule[{i}]", m, [f.name for f in fields(AnchorMove)])
                m = AnchorMove(**m)
            if not isinstance(m, AnchorMove):
                raise fail(f"anchor_schedule[{i}]", "an AnchorMove or a mapping", m)
            if m.anchor >= n_anchor:
                raise fail(f"anchor_schedule[{i}]: anchor", f"an index below {n_anchor} (the "
                            "number of anchor robots)", m.anchor)
            moves.append(m)
        object.__setattr__(self, "anchor_schedule", tuple(sorted(moves, key=lambda m: m.t)))
        largest = max(max(s.orbitals) for s in sp)
        if self.max_bond is None:
            object.__setattr__(self, "max_bond", max(DEFAULT_MAX_BOND, largest))
        else:
            mb = number("max_bond", self.max_bond, integer=True)
            if mb < max(1, largest):
                raise fail("max_bond", f"an integer >= {max(1, largest)} (the largest orbital)",
                            self.max_bond, "raise max_bond or lower the orbitals")
            object.__setattr__(self, "max_bond", mb)
        h = self.controller.hydrogen_type
        if h is not None and not 0 <= h < S:
            raise fail("controller.hydrogen_type", f"a type index in [0, {S}) or null", h)

    def _check_anchor_positions(self, n_anchor: int) -> None:
        """``anchor_positions``: empty, or one point of ``world.dim`` coordinates per anchor."""
        ap = tuple(tuple(number(f"anchor_positions[{i}]", c) for c in p)
                   for i, p in enumerate(self.anchor_positions))
        D = self.world.dim
        if ap and (len(ap) != n_anchor or any(len(p) != D for p in ap)):
            what = "(x, y) pairs" if D == 2 else "(x, y, z) triples"
            raise fail("anchor_positions", f"{n_anchor} {what}, one per anchor robot",
                        self.anchor_positions, "or leave it empty for random anchor positions")
        object.__setattr__(self, "anchor_positions", ap)

    def _check_3d(self) -> None:
        """What a 3-D swarm cannot have: differential drive, anchor moves (they are (x, y))."""
        for s in self.species:
            if s.kinematics not in (None, "holonomic"):
                raise fail(f"species {s.name!r}: kinematics", "'holonomic' or null in 3-D",
                            s.kinematics, "differential drive is 2-D only: set world.dim: 2, "
                            "or drop the species' kinematics")
        if self.anchor_schedule:
            raise fail("anchor_schedule", "no anchor moves in 3-D (moves are (x, y))",
                        "a schedule", "set world.dim: 2, or drop anchor_schedule")

    # ---- derived values -------------------------------------------------------------------
    @property
    def n_species(self) -> int:
        return len(self.species)

    @property
    def n_robots(self) -> int:
        return sum(s.count for s in self.species)

    @property
    def species_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.species)

    @property
    def robot_names(self) -> tuple[str, ...]:
        """Robot names in robot-id order: ``"<species name>_<k>"``, k counting within the
        species (the PettingZoo env's agent names)."""
        return tuple(f"{self.species[t].name}_{k}" for t in self.spawn_blocks
                     for k in range(self.species[t].count))

    @property
    def symbols(self) -> tuple[str, ...]:
        return tuple(s.symbol for s in self.species)

    @property
    def radii(self) -> tuple[float, ...]:
        """Each species type's robot radius (m): what every renderer draws."""
        return tuple(float(s.radius) for s in self.species)

    @property
    def max_orbital(self) -> int:
        return max(1, max(max(s.orbitals) for s in self.species))

    @property
    def spawn_blocks(self) -> tuple[int, ...]:
        """Type indices in robot-creation order (ids are assigned block by block)."""
        idx = range(self.n_species)
        if self.spawn_order == "name":
            return tuple(sorted(idx, key=lambda k: self.species[k].name))
        return tuple(idx)

    @property
    def precedence_order(self) -> tuple[int, ...]:
        """Partner types from highest to lowest bond precedence (spec §2.3, §7.5)."""
        idx = range(self.n_species)
        if self.controller.precedence == "charge":
            return tuple(sorted(idx, key=lambda k: (self.species[k].charge, k), reverse=True))
        return tuple(reversed(idx))

    def replace(self, **changes: Any) -> SwarmConfig:
        """A copy with fields changed; world/controller fields may be given flat."""
        top, world, ctrl = {}, {}, {}
        wf = {f.name for f in fields(WorldConfig)}
        cf = {f.name for f in fields(ControllerConfig)}
        for k, v in changes.items():
            if k in _SWARM_KEYS:
                top[k] = v
            elif k in wf:
                world[k] = v
            elif k in cf:
                ctrl[k] = v
            else:
                raise ConfigError(
                    f"replace(): unknown field {k!r}; valid fields are "
                    f"{sorted(set(_SWARM_KEYS) | wf | cf)}"
                )
        if world:
            top["world"] = dataclasses.replace(top.get("world", self.world), **world)
        if ctrl:
            top["controller"] = dataclasses.replace(top.get("controller", self.controller), **ctrl)
        return dataclasses.replace(self, **top)

    def with_counts(self, **counts: int) -> SwarmConfig:
        """A copy with species counts changed by name, e.g. ``with_counts(hydrogen=12)``."""
        names = self.species_names
        for k in counts:
            if k not in names:
                raise ConfigError(f"with_counts(): unknown species {k!r}; species are {names}")
        sp = tuple(dataclasses.replace(s, count=counts.get(s.name, s.count)) for s in self.species)
        return dataclasses.replace(self, species=sp)

    # ---- serialisation --------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (our YAML format); ``SwarmConfig.from_dict(c.to_dict()) == c``."""
        return {
            "name": self.name,
            "seed": self.seed,
            "spawn_order": self.spawn_order,
            "anchor_positions": [list(p) for p in self.anchor_positions],
            "max_bond": self.max_bond,
            "anchor_schedule": [
                {k: (list(v) if isinstance(v, tuple) else v)
                 for k, v in dataclasses.asdict(m).items() if v is not None}
                for m in self.anchor_schedule],
            "species": [
                {**dataclasses.asdict(s), "orbitals": list(s.orbitals)} for s in self.species
            ],
            "world": {**dataclasses.asdict(self.world),
                      "walls": [[list(p) for p in poly] for poly in self.world.walls]},
            "controller": dataclasses.asdict(self.controller),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "config") -> SwarmConfig:
        if not isinstance(data, Mapping):
            raise fail(where, "a mapping", type(data).__name__)
        if "robots" in data:
            raise ConfigError(
                f"{where}: this is the authors' format (a 'robots' table); load it with "
                "load_config(...) or configs.from_reference_yaml(...)")
        check_keys(where, data, _SWARM_KEYS)
        if "species" not in data:
            raise fail(where, "a 'species' list", "no 'species' key")
        raw_species = data["species"]
        if isinstance(raw_species, Mapping):  # {name: {...}} is accepted too
            raw_species = [{"name": k, **v} for k, v in raw_species.items()]
        if isinstance(raw_species, (str, bytes)) or not isinstance(raw_species, Sequence):
            raise fail(f"{where}.species", "a list of species mappings", raw_species)
        sf = [f.name for f in fields(Species)]
        species = []
        for i, s in enumerate(raw_species):
            if not isinstance(s, Mapping):
                raise fail(f"{where}.species[{i}]", "a mapping", s)
            check_keys(f"{where}.species[{i}]", s, sf)
            species.append(Species(**s))
        kw: dict[str, Any] = {"species": tuple(species)}
        for part, klass in (("world", WorldConfig), ("controller", ControllerConfig)):
            sub = data.get(part, {}) or {}
            if not isinstance(sub, Mapping):
                raise fail(f"{where}.{part}", "a mapping", sub)
            check_keys(f"{where}.{part}", sub, [f.name for f in fields(klass)])
            kw[part] = klass(**sub)
        for k in ("seed", "name", "spawn_order", "max_bond"):
            if k in data:
                kw[k] = data[k]
        if data.get("anchor_schedule"):
            kw["anchor_schedule"] = tuple(data["anchor_schedule"])
        if data.get("anchor_positions"):
            kw["anchor_positions"] = tuple(tuple(p) for p in data["anchor_positions"])
        return cls(**kw)

    def to_yaml(self, path: str | Path | None = None) -> str:
        import yaml

        text = yaml.safe_dump(self.to_dict(), sort_keys=False)
        if path is not None:
            Path(path).write_text(text)
        return text
