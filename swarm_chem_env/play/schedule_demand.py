"""A learned constraint schedule, applied live: ``schedule FILE`` typed in the play window, or
``swarm-chem play PRESET --schedule FILE``.

A schedule is a list of phases, each one bond-constraint setting (a bound per species and the
capacities row > column) for the schedule's species, held for a number of iterations. It starts
at the live simulator's iteration when it is asked for: phase 0 is applied then, phase k once
the iterations of the phases before it have run (applied between two steps, exactly at that
iteration), and the last phase stays in force after the end. A phase's length is the number of
iterations of the design episode it was learned in, run as as many iterations of the live
simulator. The schedule's target becomes the window's target, so the panel shows its live score.

Two file formats are read:

* a job file of ``benchmarks/design_schedules.py``
  (``docs/results/design_schedules/ring6/closed_2.json``)::

      {"job": {"target": "ring:6", "species": "oxygen=24,carbon=12", "total": 2000,
               "decisions": 2, ...},
       "proposal": {"schedule": [{"bound": [2, 3], "orbitals": [[1, 1], [1, 3]], ...},
                                 {"bound": [2, 2], "orbitals": [[2, 2], [2, 2]], ...}], ...}}

  the ``decisions`` settings of ``proposal.schedule``, each held for ``total / decisions``
  iterations. Their species are the job's, in the design swarm's type order (hydrogen, oxygen,
  nitrogen, carbon: :func:`~swarm_chem_env.design.swarm.parse_species`), the order the design
  env read the bound and orbitals in.
* a plain schedule::

      {"target": "ring:6", "species": ["oxygen", "carbon"],
       "phases": [{"iterations": 1000, "bound": [2, 3], "orbitals": [[1, 1], [1, 3]]},
                  {"iterations": 1000, "bound": [2, 2], "orbitals": [[2, 2], [2, 2]]}]}

  ``species`` names (K of them, distinct) give the order of each phase's ``bound`` (K
  integers) and ``orbitals`` (K rows of K integers). A bridge target (``"bridge-real:moves"``,
  the learned per-move schedules ``benchmarks/bridge_design.py`` writes as
  ``docs/results/bridge_design/schedule_<preset>.json``) scores the bridge live instead.

The phases are mapped onto the swarm on screen by species name, as a typed target's design
result is (:func:`~.ondemand.map_by_name`): the rows and columns of species the schedule does
not name keep the values in force when the schedule starts. Every species of the schedule must
have robots on screen. A file that cannot be used raises one ``ValueError`` line saying what
was expected, what was found and the fix.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NoReturn

import numpy as np

from ..physics.constraints import Constraints
from .ondemand import map_by_name, swarm_misfit

__all__ = ["Phase", "ScheduleDemand", "schedule_request"]

_FORMATS = ('a design_schedules job JSON ({"job": {...}, "proposal": {"schedule": [...]}}) or a '
            'schedule JSON ({"target": ..., "species": [...], "phases": [...]})')


def schedule_request(text: str) -> str | None:
    """The file a typed ``schedule FILE`` names (``""`` for ``schedule`` alone), or None when
    ``text`` is no schedule request."""
    t = text.strip()
    word, _, rest = t.partition(" ")
    if word.lower() != "schedule":
        return None
    return rest.strip()


class Phase:
    """One setting of a schedule: ``bound`` (K,) and ``orbitals`` (K, K) in the schedule's
    species order, held for ``iterations``."""

    def __init__(self, iterations: int, bound, orbitals):
        self.iterations = int(iterations)
        self.bound = np.asarray(bound, np.int64)
        self.orbitals = np.asarray(orbitals, np.int64)


class _Text(str):
    """A found value that is already words (shown without quotes)."""


def _fail(where: str, expected: str, found, fix: str) -> NoReturn:
    shown = found if isinstance(found, _Text) else repr(found)
    raise ValueError(f"{where}: expected {expected}, found {shown}; fix: {fix}")


def _int(where: str, v, lo: int, fix: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        _fail(where, f"an integer >= {lo}", v, fix)
    return v


def _phase(where: str, p, K: int, iterations) -> Phase:
    """A phase's object checked: ``bound`` K integers, ``orbitals`` K rows of K."""
    fix = f"give each phase 'bound': {K} integers and 'orbitals': {K} rows of {K} integers"
    if not isinstance(p, dict):
        _fail(where, "an object with 'bound' and 'orbitals'", p, fix)
    missing = [k for k in ("bound", "orbitals") if k not in p]
    if missing:
        _fail(where, "the keys 'bound' and 'orbitals'", sorted(p), f"add {missing[0]!r}")
    b, o = p["bound"], p["orbitals"]

    def ints(v):
        return isinstance(v, list) and len(v) == K and all(
            isinstance(x, int) and not isinstance(x, bool) for x in v)

    if not ints(b):
        _fail(f"{where} bound", f"a list of {K} integers (one per species)", b, fix)
    if not (isinstance(o, list) and len(o) == K and all(ints(r) for r in o)):
        _fail(f"{where} orbitals", f"{K} rows of {K} integers (row > column capacities)", o,
              fix)
    if iterations is None:
        iterations = _int(f"{where} iterations", p.get("iterations"), 1,
                          "give each phase 'iterations': how long it holds")
    return Phase(iterations, b, o)


def _from_job(data: dict, src: str) -> tuple[str, list[str], list[Phase]]:
    from ..design.swarm import parse_species

    job, prop = data.get("job"), data.get("proposal")
    if not isinstance(job, dict) or not isinstance(prop, dict) or "schedule" not in prop:
        _fail(src, _FORMATS, {k: type(v).__name__ for k, v in data.items()},
              "pass a job file of benchmarks/design_schedules.py")
    for k in ("target", "species", "total", "decisions"):
        if k not in job:
            _fail(f"{src} job", f"the key {k!r}", sorted(job),
                  "pass a job file of benchmarks/design_schedules.py")
    try:
        names = list(parse_species(job["species"]))
    except ValueError as exc:
        raise ValueError(f"{src} job {exc}; fix: pass a job file of "
                         "benchmarks/design_schedules.py") from None
    total = _int(f"{src} job total", job["total"], 1, "the episode's iterations in all")
    n = _int(f"{src} job decisions", job["decisions"], 1, "the settings of the schedule")
    if total % n:
        _fail(f"{src} job total", f"a multiple of decisions ({n})", total,
              "the job's total iterations are split evenly among its decisions")
    sched = prop["schedule"]
    if not isinstance(sched, list) or len(sched) != n:
        _fail(f"{src} proposal schedule", f"a list of {n} settings (decisions)",
              sched if not isinstance(sched, list) else _Text(f"{len(sched)}"),
              "pass the job file as design_schedules.py wrote it")
    phases = [_phase(f"{src} proposal schedule[{k}]", p, len(names), total // n)
              for k, p in enumerate(sched)]
    return job["target"], names, phases


def _from_plain(data: dict, src: str) -> tuple[str, list[str], list[Phase]]:
    for k in ("target", "species", "phases"):
        if k not in data:
            _fail(src, f"the key {k!r} ({_FORMATS})", sorted(data), f"add {k!r}")
    names = data["species"]
    if not (isinstance(names, list) and names and all(isinstance(n, str) for n in names)
            and len(set(names)) == len(names)):
        _fail(f"{src} species", "a list of distinct species names like "
              '["oxygen", "carbon"]', names, "name each species once, in the phases' order")
    phases = data["phases"]
    if not isinstance(phases, list) or not phases:
        _fail(f"{src} phases", "a non-empty list of phases", phases,
              'give phases like [{"iterations": 1000, "bound": [...], "orbitals": [...]}]')
    return data["target"], names, [_phase(f"{src} phases[{k}]", p, len(names), None)
                                   for k, p in enumerate(phases)]


class ScheduleDemand:
    """A learned schedule (see the module docstring) and, once :meth:`start` ed on a swarm, its
    phases mapped onto that swarm and the iteration it started at.

    Parameters
    ----------
    target : the schedule's target spec (``"ring:6"``).
    species : the schedule's species names, the order of the phases' rows.
    phases : the :class:`Phase` settings, in order.
    source : what error messages and the panel call it (the file's name).
    """

    def __init__(self, target: str, species, phases, source: str = "schedule"):
        self.target_spec = str(target)
        self.species = list(species)
        self.phases = list(phases)
        self.source = str(source)
        self.target = None  # parsed for the swarm on screen by start()
        self.start_step = 0
        self.applied: int | None = None  # the phase in force (None: none yet)
        self._mapped: list[Constraints] = []
        self._starts = np.cumsum([0] + [p.iterations for p in self.phases[:-1]])

    @classmethod
    def load(cls, path: str | Path) -> ScheduleDemand:
        """The schedule of a JSON file in either format."""
        p = Path(path).expanduser()
        src = f"schedule {p.name}"
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ValueError(f"{src}: expected a readable JSON file, found {str(p)!r} "
                             f"({exc.strerror or exc}); fix: check the path") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"{src}: expected JSON, found a parse error ({exc}); fix: pass "
                             f"{_FORMATS}") from None
        return cls.from_dict(data, src, p.name)

    @classmethod
    def from_dict(cls, data, src: str = "schedule", source: str = "schedule"
                  ) -> ScheduleDemand:
        """The schedule of a loaded JSON object (``src`` starts the error messages)."""
        if isinstance(data, dict) and ("job" in data or "proposal" in data):
            target, names, phases = _from_job(data, src)
        elif isinstance(data, dict):
            target, names, phases = _from_plain(data, src)
        else:
            _fail(src, _FORMATS, _Text(type(data).__name__),
                  "pass a job file of benchmarks/design_schedules.py or a plain schedule")
        if not isinstance(target, str) or not target.strip():
            _fail(f"{src} target", "a target spec like 'ring:6' or 'CO2'", target,
                  "name the shape or molecule the schedule makes")
        return cls(target, names, phases, source)

    # ---- on the swarm on screen -------------------------------------------------------------
    def start(self, sim) -> ScheduleDemand:
        """Check the schedule against ``sim``'s swarm, map its phases onto it (the constraints
        in force kept for the other species) and start it at ``sim``'s iteration now."""
        from ..design.targets import parse_target

        c = sim.config
        src = f"schedule {self.source}"
        have = [s.name for s in c.species if s.count > 0]
        missing = [n for n in self.species if n not in have]
        if missing:
            _fail(src, f"robots of its species {self.species} on screen",
                  _Text(f"no {', '.join(missing)} (this swarm has "
                        f"{', '.join(have) or 'none'})"),
                  "play a preset with them (oxocarbon has oxygen and carbon) or add robots "
                  "(press the species' digit, then right-click)")
        try:
            self.target = parse_target(self.target_spec, c.symbols)
        except ValueError as exc:
            raise ValueError(f"{src} target: {str(exc).splitlines()[0]}") from None
        if self.target.scored_on == "run":  # a bridge schedule: its two anchors
            misfit = (None if sim.anchor_ids.size == 2 else
                      f"{sim.anchor_ids.size} anchors on screen where a bridge has 2")
        else:
            misfit = swarm_misfit(self.target, c)
        if misfit is not None:
            raise ValueError(f"{src} target: expected one this swarm can make, found {misfit}; "
                             "fix: add robots (a species' digit, then right-click) or play a "
                             "larger swarm")
        self._mapped = []
        for k, p in enumerate(self.phases):
            try:  # checked against the swarm, nothing applied
                mapped = map_by_name(c.species_names, sim.bond_constraints, self.species,
                                     p.bound, p.orbitals, max_bond=c.max_bond)
            except ValueError as exc:
                raise ValueError(f"{src} phase {k}: {str(exc).splitlines()[0]}") from None
            self._mapped.append(mapped)
        self.restart(sim.state.step)
        return self

    def restart(self, step: int) -> None:
        """Start the schedule again at iteration ``step`` (phase 0 due now)."""
        self.start_step = int(step)
        self.applied = None

    def due(self, step: int) -> int:
        """The phase in force at iteration ``step``."""
        t = int(step) - self.start_step
        return max(0, int(np.searchsorted(self._starts, t, side="right")) - 1)

    def update(self, step: int) -> tuple[int, Constraints] | None:
        """``(phase, constraints)`` to apply when another phase is due at iteration ``step``
        than the one in force (None: keep it); the phase's
        :class:`~swarm_chem_env.Constraints` on the swarm's species table."""
        k = self.due(step)
        if k == self.applied:
            return None
        self.applied = k
        return k, self._mapped[k]

    def status(self, step: int) -> str:
        """``"phase k/K, next change in N it"`` (or ``"phase K/K, last phase"``)."""
        k = self.due(step)
        K = len(self.phases)
        if k + 1 >= K:
            return f"phase {k + 1}/{K}, last phase"
        left = self.start_step + int(self._starts[k + 1]) - int(step)
        return f"phase {k + 1}/{K}, next change in {left} it"
