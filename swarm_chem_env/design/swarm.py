"""The swarm a design episode runs: species, counts, charges, arena — and one episode itself.

:func:`design_swarm` builds the :class:`~swarm_chem_env.configs.SwarmConfig` of a design problem:

* **species** are a subset of the paper's four (hydrogen, oxygen, nitrogen, carbon), kept in that
  type order, each with its robot count. Without ``species``, a formula target (or a labelled
  shape) gets m copies of its composition with m = max(2, round(36 / size)) (H₂O: 24 H + 12 O;
  C₂H₈N₂: 24 H + 6 N + 6 C); unlabelled shapes and mixtures need ``species``.
* **masses and charges** are the authors' for that set of species: the paper experiment whose
  species are exactly these ({H, O} water, {H, C} methane, {H, N, C} polyamines, {O, C}
  oxocarbon); any other set takes each species' charge from the first of water, methane,
  polyamines, oxocarbon that has it (H 5, O 15, N 11, C 15). ``preset=`` picks another table.
* **the arena** has the paper's density: W = 5·√(N / 180) (W = 5 m for 180 robots).
* **the hydrogen rule** (non-bonded pairs involving hydrogen attract, spec §2.4) follows the
  hydrogen species, wherever it sits in the table, and is off in a swarm without hydrogen.
* **the bond constraints** of the config are placeholders (every capacity 1, bound 1): a design
  episode sets its own with ``Simulator.set_constraints`` before the first step, so the config's
  own validation ("every species can bond with something") does not constrain the design space.

:func:`run_episode` runs one swarm under given constraints and scores it on a target; it is the
unit of work of the design env, the search baselines and their cache.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping

from .._checks import check_int
from ..configs import ConfigError, SwarmConfig, load_config
from ..configs.presets import PRESETS, half_width_3d
from ..configs.schema import ControllerConfig, WorldConfig
from ..physics.constraints import Constraints
from .canonical import action_id
from .episodes import EpisodeResult, advance_batch, advance_episode, canonical_tasks
from .targets import BRIDGE_SYMBOLS, Objective, objective_class, parse_target, score

__all__ = ["DESIGN_SPECIES", "EpisodeResult", "design_swarm", "parse_species", "run_episode",
           "run_episodes", "advance_episode", "DEFAULT_ITERATIONS", "CHECK_EVERY", "swarm_key"]

DESIGN_SPECIES = ("hydrogen", "oxygen", "nitrogen", "carbon")
_CHARGE_TABLES = {frozenset({"hydrogen", "oxygen"}): "water",
                  frozenset({"hydrogen", "carbon"}): "methane",
                  frozenset({"hydrogen", "nitrogen", "carbon"}): "polyamines",
                  frozenset({"oxygen", "carbon"}): "oxocarbon"}
_FALLBACK_ORDER = ("water", "methane", "polyamines", "oxocarbon")
#: iterations per decision: the ranking of settings after 1000 iterations equals the one after
#: 2000 (measured on H2O with 24 H + 12 O), at half the cost
DEFAULT_ITERATIONS = 1000
#: iterations between two early-stop checks (``run_episode(check_every=)``)
CHECK_EVERY = 50


def parse_species(spec) -> dict[str, int]:
    """``{"hydrogen": 24, "oxygen": 12}`` from a mapping or ``"hydrogen=24,oxygen=12"``."""
    if isinstance(spec, str):
        out = {}
        for item in filter(None, (p.strip() for p in spec.split(","))):
            name, eq, count = item.partition("=")
            if not eq:
                raise ValueError(f"species: expected name=count items like 'hydrogen=24', found "
                                 f"{item!r} in {spec!r}")
            try:
                out[name.strip()] = int(count)
            except ValueError:
                raise ValueError(f"species: the count of {name.strip()!r} must be an integer, "
                                 f"found {count!r}") from None
        spec = out
    if not isinstance(spec, Mapping) or not spec:
        raise ValueError(f"species: expected a non-empty mapping name -> count or "
                         f"'hydrogen=24,oxygen=12', found {spec!r}")
    unknown = sorted(set(spec) - set(DESIGN_SPECIES))
    if unknown:
        raise ValueError(f"species: unknown species {unknown}; design swarms use "
                         f"{list(DESIGN_SPECIES)}")
    counts = {}
    for name in DESIGN_SPECIES:
        if name in spec:
            c = spec[name]
            counts[name] = check_int(f"species: the count of {name!r}", c, min=1,
                                     fix="leave a species out instead of giving it 0")
    return counts


def _default_counts(target: Objective) -> dict[str, int]:
    comp = target.fixed_composition
    if comp is None:
        raise ValueError(f"species: target {target.spec!r} does not fix a composition "
                         "(unlabelled shape or mixture); pass species=, e.g. "
                         "'oxygen=12,carbon=6'")
    size = sum(comp)
    m = max(2, round(36 / size))
    return {DESIGN_SPECIES[k]: m * c for k, c in enumerate(comp) if c > 0}


def design_swarm(target=None, species=None, *, preset: str | None = None, max_bond: int = 4,
                 seed: int = 1, dim: int = 2) -> SwarmConfig:
    """The swarm of a design problem (see the module docstring for every choice); ``dim`` 3
    puts it in the cube of :func:`~swarm_chem_env.configs.presets.half_width_3d` (the 3-D
    presets' density)."""
    if target is not None and objective_class(target).scored_on == "run":
        from .bridge import bridge_swarm  # the one objective scored on a run: a bridge

        if species is not None or preset is not None or dim != 2:
            raise ValueError("design_swarm: a bridge target fixes its swarm (the 2-D bridge "
                             "preset its spec names); drop species=, preset= and dim=")
        return bridge_swarm(parse_target(target, BRIDGE_SYMBOLS), max_bond=max_bond)
    if species is None:
        if target is None:
            raise ValueError("design_swarm: pass species= or a target that fixes a composition")
        tgt = parse_target(target, ("H", "O", "N", "C"))
        counts = _default_counts(tgt)
    else:
        counts = parse_species(species)
    names = tuple(counts)
    if preset is None:
        table = _CHARGE_TABLES.get(frozenset(names))
    else:
        if preset not in PRESETS:
            raise ValueError(f"preset: expected one of {sorted(PRESETS)}, found {preset!r}")
        table = preset
    base = {}
    for name in names:
        for p in ((table,) if table else ()) + _FALLBACK_ORDER:
            sp = {s.name: s for s in load_config(p).species}
            if name in sp:
                base[name] = sp[name]
                break
    S = len(names)
    species_t = tuple(
        dataclasses.replace(base[name], count=counts[name], bound=1, orbitals=(1,) * S)
        for name in names)
    n = sum(counts.values())
    h = names.index("hydrogen") if "hydrogen" in names else None
    if dim not in (2, 3):
        raise ValueError(f"design_swarm: dim: expected 2 or 3, found {dim!r}")
    hw = 5.0 * math.sqrt(n / 180.0) if dim == 2 else half_width_3d(n)
    try:
        return SwarmConfig(
            species=species_t,
            world=WorldConfig(half_width=hw, dim=dim),
            controller=ControllerConfig(hydrogen_type=h),
            seed=seed, name="design:" + ",".join(f"{k}={v}" for k, v in counts.items()),
            max_bond=max_bond)
    except ConfigError as exc:
        raise ValueError(f"design_swarm: {exc}") from None


def swarm_key(config: SwarmConfig) -> str:
    """A short stable identifier of a design swarm (species counts, arena, charges)."""
    sp = ",".join(f"{s.symbol}{s.count}q{s.charge:g}" for s in config.species)
    key = f"{sp};W{config.world.half_width:.6g};M{config.max_bond}"
    return key if config.world.dim == 2 else f"{key};D{config.world.dim}"


def run_episode(config: SwarmConfig, target, bound, orbitals=None, *, seed: int,
                iterations: int = DEFAULT_ITERATIONS, early_stop: int | None = None,
                check_every: int = CHECK_EVERY) -> EpisodeResult:
    """Run ``config`` under the canonical form of (bound, orbitals) — or of one
    :class:`~swarm_chem_env.Constraints` passed as ``bound`` — for ``iterations`` steps of the
    paper's controller from seed ``seed`` and score the final state on ``target``.

    ``early_stop=w`` ends the run once every robot has been saturated and the census unchanged
    for w iterations (checked every ``check_every``); ``None`` runs every iteration.
    """
    task = (bound, seed) if isinstance(bound, Constraints) else (bound, orbitals, seed)
    return run_episodes(config, target, [task], iterations=iterations,
                        early_stop=early_stop, check_every=check_every)[0]


def run_episodes(config: SwarmConfig, target, tasks, *, iterations: int = DEFAULT_ITERATIONS,
                 early_stop: int | None = None, check_every: int = CHECK_EVERY
                 ) -> list[EpisodeResult]:
    """:func:`run_episode` for every ``(bound, orbitals, seed)`` (or ``(Constraints, seed)``)
    of ``tasks``, all swarms
    advanced together in compiled calls (:class:`~swarm_chem_env.SwarmBatch`); each result is
    bit-identical to its :func:`run_episode` alone. ``wall_time`` is the batch's share."""
    from ..swarm_batch import SwarmBatch

    counts = [s.count for s in config.species]
    tgt = parse_target(target, config.symbols)
    if tgt.scored_on == "run":  # a bridge: scored on the checks made while it runs
        from .bridge import run_bridge_episodes

        return run_bridge_episodes(config, tgt, tasks, iterations=iterations,
                                   early_stop=early_stop)
    settings = canonical_tasks(tasks, counts)
    t0 = time.perf_counter()
    batch = SwarmBatch(config, [s for _, s in settings], [c for c, _ in settings])
    done = advance_batch(batch, int(iterations), early_stop, check_every)
    sp = batch.state(0).species
    wall = (time.perf_counter() - t0) / len(tasks)
    out = []
    for b, (c, seed) in enumerate(settings):
        sc = score(tgt, sp, batch.bonds[b], batch.bond_counts[b], batch.bounded[b],
                   config.symbols)
        out.append(EpisodeResult(*c.key, action_id(c, config.max_bond), seed, int(done[b]),
                                 float(sc.exact), float(sc.graded), dict(sc.census), wall))
    return out
