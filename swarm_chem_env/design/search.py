"""Search for inverse design: exhaustive, random, TPE or risk-seeking over the canonical classes.

The unit of work is one **episode**: the design swarm run under one canonical bond-constraint
setting (a *class*, :mod:`.canonical`) from one seed, scored on the target
(:func:`.swarm.run_episode`). A class is **evaluated** on k seeds (default k = 2, seeds
0..k − 1), costing k episodes; its value is the mean graded score over the seeds (the mean exact
score is reported beside it). The best class maximises (mean graded, mean exact) and, among
ties, has the smallest :func:`~.canonical.class_id` — so ties break the same way whatever the
order of evaluation (the one ranking rule of :mod:`.tally`, shared with the learners).

Methods
-------
Each method is a :class:`~.designers.Designer` (``ask(k)`` classes, ``tell(evaluations)``),
driven by one loop:

``exhaustive``
    every class of :func:`~.canonical.enumerate_classes` (S, max_bond, counts), in class-id
    order. Refused when there are more than ``max_classes`` (20 000) classes: use ``random`` or
    ``tpe``. The budget, if given, must cover classes × seeds.
``random``
    raw actions drawn uniformly from ``MultiDiscrete(action_nvec(S, max_bond))`` with
    ``numpy.random.default_rng(seed)``, canonicalised, skipping classes already drawn, until
    ``budget // seeds`` classes are chosen (or every class is). The classes are fixed before any
    episode runs, so the result does not depend on the number of workers.
``tpe``
    Optuna's ``TPESampler(seed=seed)``: one ``suggest_int`` per MultiDiscrete entry
    (``bound[<species>]`` in 1..max_bond, ``orbitals[<a>-><b>]`` in 0..max_bond); the suggestion
    is canonicalised, and a class already evaluated by this search is told its value at once
    without spending budget. Trials are asked ``batch`` (default: ``workers``) at a time,
    evaluated in parallel, then told; the result is deterministic for a given seed and batch.
    It stops early if the sampler proposes only evaluated classes 2000 times in a row.
``rspg``
    the risk-seeking policy-gradient learner (:func:`.learners.rspg.search_designer`, its
    default options, ``--reward graded``) as a designer: each round samples ``batch`` settings
    from its policy (default: max(8, ``workers``); at least 2, the top quantile of a batch is
    what it reinforces), the distinct new classes are evaluated here (cache, executor,
    budget), and every sample is rewarded with its class's mean graded score (a class
    evaluated before: its value again, free) for the policy's update; the entropy bonus falls
    over the budget. Deterministic for a given seed and batch. Needs torch (the ``rl`` extra).
``per-species``
    the independent per-species learners (:class:`.learners.per_species.IndependentLearners`:
    one policy per species over its own row of the constraints, the team's reward), driven as
    ``rspg`` is (the same batch rule, reward, budget and entropy schedule). Molecule targets.

Budget and cache
----------------
The **budget** counts the episodes of the distinct classes a search evaluates (classes ×
seeds). Every episode goes through a cache keyed by (target spec, :func:`.swarm.swarm_key`,
class id, seed, iterations, early-stop window, check interval), stored as JSON lines in
``DIR/cache.jsonl`` (append-only, flushed per episode, loaded at start; a truncated or
corrupt line is skipped). An episode found there is a **cache hit**: it costs no simulation.
``SearchResult.episodes`` and ``simulated_iterations`` count only what was actually simulated,
``cache_hits`` the rest. Hits still count against the budget, so a search run a second time
takes the same path and returns the same result at no cost (with an empty cache the two counts
coincide). The cache is only valid for one simulator version: delete ``cache.jsonl`` after
changing the physics.

Outputs (``out=DIR``): ``cache.jsonl``, ``result.json`` (the request, the best class with its
per-seed scores, the counts, and every evaluated class ranked) and ``history.csv`` (one row per
evaluated class: ``episode`` (budget used so far), ``class_id``, ``score``, ``exact``,
``best_score``, ``best_class_id``) for learning curves.

Episodes run, in batches of up to :data:`BATCH`, on one
:class:`~swarm_chem_env.executor.Executor`: in the calling process (``workers=1``), on a spawn
process pool of single-threaded workers (``workers > 1``) or as Ray tasks (``backend="ray"``).
Every bad argument raises one :class:`SearchError` (a ``ValueError``; an unwritable ``out``:
:class:`~swarm_chem_env._io.OutputPathError`, also a ``ValueError``) before any episode runs.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._checks import check_int
from .._io import atomic_write, check_writable_dir, show_progress
from ..executor import RAY_HINT, Executor, ray_available
from ..physics.constraints import Constraints
from .canonical import action_id, canonical, count_classes
from .designers import Designer, ExhaustiveDesigner, RandomDesigner, TPEDesigner
from .swarm import (
    CHECK_EVERY,
    DEFAULT_ITERATIONS,
    EpisodeResult,
    design_swarm,
    run_episodes,
    swarm_key,
)
from .tally import Proposal, ranking_key
from .targets import parse_target

__all__ = [
    "CHECK_EVERY",
    "MAX_EXHAUSTIVE_CLASSES",
    "METHODS",
    "RSPG_BATCH",
    "EpisodeCache",
    "Evaluation",
    "SearchError",
    "SearchResult",
    "evaluate",
    "executor_kind",
    "make_designer",
    "search",
]

METHODS = ("exhaustive", "random", "tpe", "rspg", "per-species")
#: the methods that are learners (:mod:`.learners`): a batch of at least 2, torch
LEARNERS = ("rspg", "per-species")
#: the rspg method's default batch (the learner's own default), or ``workers`` if larger
RSPG_BATCH = 8
#: exhaustive search refuses spaces with more classes than this
MAX_EXHAUSTIVE_CLASSES = 20_000
_CACHE_FORMAT = 1

#: a class's canonical setting
ClassSetting = Constraints


class SearchError(ValueError):
    """A search cannot run as asked; the message says what was found and how to fix it."""


# --------------------------------------------------------------------------------------------
# Cache
# --------------------------------------------------------------------------------------------

CacheKey = tuple[str, str, int, int, int, Any, int]


def _result_from_dict(d: dict) -> EpisodeResult:
    return EpisodeResult(
        bound=tuple(int(x) for x in d["bound"]),
        orbitals=tuple(tuple(int(x) for x in row) for row in d["orbitals"]),
        class_id=int(d["class_id"]), seed=int(d["seed"]), iterations=int(d["iterations"]),
        exact=float(d["exact"]), graded=float(d["graded"]),
        census={str(k): int(v) for k, v in d["census"].items()},
        wall_time=float(d["wall_time"]), details=dict(d.get("details", {})))


class EpisodeCache:
    """Episode results by (target spec, swarm key, class id, seed, iterations, early stop,
    check interval), in memory and, with ``path``, appended to a JSON-lines file.

    ``hits`` and ``misses`` count :meth:`get` calls; ``skipped_lines`` the lines of the file
    that could not be read (a truncated last line after an interrupted search, typically).
    """

    def __init__(self, path: str | Path | None = None):
        self.path = None if path is None else Path(path)
        self._data: dict[CacheKey, EpisodeResult] = {}
        self.hits = 0
        self.misses = 0
        self.skipped_lines = 0
        self._fh = None
        if self.path is not None and self.path.is_file():
            self._load()

    @staticmethod
    def key(target_spec: str, swarm: str, cid: int, seed: int, iterations: int,
            early_stop: int | None, check_every: int = CHECK_EVERY) -> CacheKey:
        return (str(target_spec), str(swarm), int(cid), int(seed), int(iterations),
                None if early_stop is None else int(early_stop),
                int(check_every) if early_stop is not None else 0)

    def _load(self) -> None:
        with open(self.path, "rb") as fh:
            for lineno, raw in enumerate(fh, 1):
                try:
                    line = raw.decode("utf-8")
                except UnicodeDecodeError as exc:  # a damaged line: say where, skip it, go on
                    warnings.warn(f"design cache {self.path}, line {lineno}: not UTF-8 "
                                  f"({exc.reason} at byte {exc.start}); line skipped (delete the "
                                  "file to rebuild the cache)", RuntimeWarning, stacklevel=3)
                    self.skipped_lines += 1
                    continue
                if not line.strip():
                    continue
                try:
                    rec = json.loads(line)
                    k = self.key(rec["target"], rec["swarm"], rec["class_id"], rec["seed"],
                                 rec["iterations"], rec["early_stop"], rec.get("check_every", 0))
                    self._data[k] = _result_from_dict(rec["result"])
                except (ValueError, KeyError, TypeError, AttributeError):
                    self.skipped_lines += 1

    def __len__(self) -> int:
        return len(self._data)

    def __contains__(self, key: CacheKey) -> bool:
        return key in self._data

    def get(self, key: CacheKey) -> EpisodeResult | None:
        r = self._data.get(key)
        if r is None:
            self.misses += 1
        else:
            self.hits += 1
        return r

    def put(self, key: CacheKey, result: EpisodeResult) -> None:
        self._data[key] = result
        if self.path is None:
            return
        if self._fh is None:
            # a line cut short by an interrupted writer must not swallow the next record
            needs_newline = False
            if self.path.is_file() and self.path.stat().st_size:
                with open(self.path, "rb") as fh:
                    fh.seek(-1, os.SEEK_END)
                    needs_newline = fh.read(1) != b"\n"
            self._fh = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - kept open
            if needs_newline:
                self._fh.write("\n")
        t, s, cid, seed, it, es, ce = key
        rec = {"format": _CACHE_FORMAT, "target": t, "swarm": s, "class_id": cid, "seed": seed,
               "iterations": it, "early_stop": es, "check_every": ce,
               "result": result.as_dict()}
        self._fh.write(json.dumps(rec, separators=(",", ":")) + "\n")
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> EpisodeCache:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# Evaluating one class
# --------------------------------------------------------------------------------------------


class Evaluation(NamedTuple):
    """One class evaluated on k seeds: ``graded, exact, results = evaluate(...)``."""

    graded: float  # mean graded score over the seeds
    exact: float  # mean exact score over the seeds
    results: tuple[EpisodeResult, ...]  # per seed, in seed order

    @property
    def class_id(self) -> int:
        return self.results[0].class_id

    @property
    def bound(self) -> tuple[int, ...]:
        return self.results[0].bound

    @property
    def orbitals(self) -> tuple[tuple[int, ...], ...]:
        return self.results[0].orbitals

    @property
    def constraints(self) -> Constraints:
        """The class's canonical setting as one :class:`~swarm_chem_env.Constraints`."""
        return self.results[0].constraints

    @property
    def sort_key(self) -> tuple:
        """Ascending = best first, by the one ranking rule (:func:`.tally.ranking_key`): higher
        graded, then higher exact, then (equal here: one search runs every class on the same
        seeds) more episodes, then lower class id."""
        return ranking_key(self.graded, self.exact, len(self.results), self.class_id)

    def proposal(self) -> Proposal:
        """This class as a designer's proposal (the record the learners give too)."""
        return Proposal(list(self.bound), [list(r) for r in self.orbitals], self.class_id,
                        self.graded, self.exact, len(self.results))

    def summary(self) -> dict:
        return {"class_id": self.class_id, "bound": list(self.bound),
                "orbitals": [list(r) for r in self.orbitals], "score": self.graded,
                "exact": self.exact,
                "per_seed": [{"seed": r.seed, "graded": r.graded, "exact": r.exact,
                              "iterations": r.iterations, "census": r.census}
                             for r in self.results]}


def _make_evaluation(results: Sequence[EpisodeResult]) -> Evaluation:
    k = len(results)
    return Evaluation(math.fsum(r.graded for r in results) / k,
                      math.fsum(r.exact for r in results) / k, tuple(results))


def _seed_list(seeds) -> tuple[int, ...]:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        k = check_int("seeds", seeds, min=1)
        return tuple(range(k))
    try:
        out = tuple(check_int("seeds", s, min=0) for s in seeds)
    except TypeError:
        raise SearchError(f"seeds: expected a count >= 1 or a sequence of seeds >= 0, found "
                          f"{seeds!r}") from None
    except ValueError as exc:
        raise SearchError(str(exc)) from None
    if not out or len(set(out)) != len(out):
        raise SearchError(f"seeds: expected at least one seed, all distinct, found {seeds!r}")
    return out


def _check_early_stop(early_stop) -> int | None:
    if early_stop is None:
        return None
    return check_int("early_stop", early_stop, min=1)


def evaluate(config, target, bound, orbitals, seeds, iterations: int = DEFAULT_ITERATIONS,
             early_stop: int | None = None, cache: EpisodeCache | None = None) -> Evaluation:
    """Evaluate one setting (canonicalised) on ``seeds`` (a count k: seeds 0..k−1, or a
    sequence of seeds), in this process: k episodes, minus those found in ``cache``.

    Returns ``Evaluation(graded, exact, results)``: the mean graded and exact scores over the
    seeds and the per-seed :class:`~.swarm.EpisodeResult` (``cache.hits`` counts the episodes
    that were not simulated).
    """
    seed_t = _seed_list(seeds)
    iterations = check_int("iterations", iterations, min=1)
    early_stop = _check_early_stop(early_stop)
    counts = [s.count for s in config.species]
    c = _canonical_setting(bound, orbitals, counts)
    cid = action_id(c, config.max_bond)
    spec = parse_target(target, config.symbols).spec
    skey = swarm_key(config)
    keys = [EpisodeCache.key(spec, skey, cid, s, iterations, early_stop) for s in seed_t]
    found = {s: (cache.get(k) if cache is not None else None)
             for s, k in zip(seed_t, keys, strict=True)}
    todo = [s for s in seed_t if found[s] is None]
    if todo:  # the seeds not in the cache, as one batch
        for s, r in zip(todo, run_episodes(config, spec, [(c, s) for s in todo],
                                           iterations=iterations, early_stop=early_stop,
                                           check_every=CHECK_EVERY), strict=True):
            found[s] = r
            if cache is not None:
                cache.put(keys[seed_t.index(s)], r)
    return _make_evaluation([found[s] for s in seed_t])


def _canonical_setting(bound, orbitals, counts) -> ClassSetting:
    """The canonical setting of ``(bound, orbitals)`` arrays, or of a ``Constraints`` passed
    as ``bound`` (``orbitals`` None)."""
    c = bound if isinstance(bound, Constraints) else Constraints(bound, orbitals)
    return canonical(c, counts)


# --------------------------------------------------------------------------------------------
# Executing episodes: in process, on a process pool, or as Ray tasks
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    constraints: Constraints  # canonical
    seed: int


#: episodes per compiled batch (:func:`.swarm.run_episodes`): one unit of work of a worker
BATCH = 16


def _episode_batch(config, target_spec: str, iterations: int, early_stop: int | None,
                   tasks: Sequence[_Task]) -> list[EpisodeResult]:
    """A batch of episodes in a worker (module level, so that it pickles)."""
    return run_episodes(config, target_spec, [(t.constraints, t.seed) for t in tasks],
                        iterations=iterations, early_stop=early_stop, check_every=CHECK_EVERY)


def executor_kind(backend: str, workers: int) -> str:
    """The :class:`~swarm_chem_env.executor.Executor` kind of a search's ``backend`` and
    ``workers``: Ray tasks, else a process pool (``workers > 1``) or this process."""
    if backend == "ray":
        return "ray"
    return "process" if workers > 1 else "inline"


class _EpisodeBatches:
    """Runs episode tasks on an executor, in batches; results come back in task order,
    ``on_done`` fires on completion."""

    def __init__(self, executor: Executor, config, target_spec: str, iterations: int,
                 early_stop: int | None):
        self.executor = executor
        self.shared = (config, target_spec, iterations, early_stop)

    def run(self, tasks: Sequence[_Task],
            on_done: Callable[[int, EpisodeResult], None]) -> list[EpisodeResult]:
        """Every task's result, in task order; the tasks go out in batches of up to
        :data:`BATCH` (fewer where that leaves a worker idle), one batch per worker call."""
        if not tasks:
            return []
        workers = self.executor.workers if self.executor.kind != "inline" else 1
        size = max(1, min(BATCH, -(-len(tasks) // workers)))
        batches = [list(range(i, min(i + size, len(tasks)))) for i in range(0, len(tasks), size)]
        out: list[EpisodeResult | None] = [None] * len(tasks)

        def batch_done(k: int, results: list[EpisodeResult]) -> None:
            for i, r in zip(batches[k], results, strict=True):
                out[i] = r
                on_done(i, r)

        self.executor.map(_episode_batch, [[tasks[i] for i in idx] for idx in batches],
                          shared=self.shared, on_done=batch_done)
        return out  # type: ignore[return-value]


# --------------------------------------------------------------------------------------------
# Search
# --------------------------------------------------------------------------------------------


@dataclass
class SearchResult:
    """What :func:`search` found and what it cost."""

    target: str  # the target's spec
    species: dict[str, int]
    method: str
    best_bound: tuple[int, ...]
    best_orbitals: tuple[tuple[int, ...], ...]
    best_class_id: int
    best_score: float  # mean graded score of the best class
    best_exact: float  # its mean exact score
    episodes: int  # episodes simulated
    simulated_iterations: int  # iterations simulated (early stop and cache hits excluded)
    cache_hits: int  # episodes taken from the cache
    classes_evaluated: int
    budget: int  # episodes allowed (classes x seeds)
    budget_used: int  # episodes of the evaluated classes, simulated or cached
    history: list[tuple[int, float]]  # (budget used, best score so far), per evaluated class
    wall_time: float
    evaluations: list[Evaluation] = field(repr=False)  # in evaluation order
    seed: int = 0
    seeds: tuple[int, ...] = ()
    iterations: int = DEFAULT_ITERATIONS  # iterations per episode (the cap, with early stop)
    early_stop: int | None = None
    out: Path | None = None
    note: str | None = None  # why a search stopped before its budget, if it did

    @property
    def best(self) -> Evaluation:
        return min(self.evaluations, key=lambda e: e.sort_key)

    @property
    def best_constraints(self) -> Constraints:
        """The best class's canonical setting as one :class:`~swarm_chem_env.Constraints`."""
        return Constraints(self.best_bound, self.best_orbitals)

    def ranking(self) -> list[Evaluation]:
        """Evaluated classes, best first."""
        return sorted(self.evaluations, key=lambda e: e.sort_key)

    def summary(self) -> dict:
        """The one-line JSON of ``swarm-chem design search``."""
        return {"target": self.target, "species": dict(self.species), "method": self.method,
                "best": {"bound": list(self.best_bound),
                         "orbitals": [list(r) for r in self.best_orbitals],
                         "class_id": self.best_class_id},
                "score": self.best_score, "exact": self.best_exact, "episodes": self.episodes,
                "iterations": self.simulated_iterations, "cache_hits": self.cache_hits,
                "wall_time_s": round(self.wall_time, 3),
                "out": None if self.out is None else str(self.out)}


class _Search:
    """State shared by the methods: the swarm, the cache, the executor and the counters."""

    def __init__(self, config, spec: str, seeds: tuple[int, ...], iterations: int,
                 early_stop: int | None, cache: EpisodeCache, executor: _EpisodeBatches,
                 bar):
        self.config, self.spec, self.seeds = config, spec, seeds
        self.iterations, self.early_stop = iterations, early_stop
        self.cache, self.executor, self.bar = cache, executor, bar
        self.counts = [s.count for s in config.species]
        self.skey = swarm_key(config)
        self.evaluated: dict[int, Evaluation] = {}
        self.order: list[Evaluation] = []
        self.episodes = 0
        self.sim_iterations = 0
        self.hits = 0
        self.history: list[tuple[int, float]] = []
        self.rows: list[tuple[int, int, float, float, float, int]] = []
        self._best: Evaluation | None = None

    def _key(self, cid: int, seed: int) -> CacheKey:
        return EpisodeCache.key(self.spec, self.skey, cid, seed, self.iterations,
                                self.early_stop)

    def evaluate_many(self, classes: Sequence[tuple[int, ClassSetting]]) -> list[Evaluation]:
        """Evaluate distinct new classes ``[(class_id, canonical Constraints), ...]`` in
        order."""
        found: dict[tuple[int, int], EpisodeResult] = {}
        tasks: list[_Task] = []
        task_keys: list[tuple[int, int]] = []
        n_hits = 0
        for cid, c in classes:
            for s in self.seeds:
                r = self.cache.get(self._key(cid, s))
                if r is None:
                    tasks.append(_Task(c, s))
                    task_keys.append((cid, s))
                else:
                    found[(cid, s)] = r
                    n_hits += 1
        self.hits += n_hits
        if self.bar is not None and n_hits:
            self.bar.update(n_hits)

        def on_done(i: int, r: EpisodeResult) -> None:
            cid, s = task_keys[i]
            self.cache.put(self._key(cid, s), r)
            self.episodes += 1
            self.sim_iterations += r.iterations
            if self.bar is not None:
                self.bar.update(1)

        for key, r in zip(task_keys, self.executor.run(tasks, on_done), strict=True):
            found[key] = r
        out = []
        for cid, _setting in classes:
            ev = _make_evaluation([found[(cid, s)] for s in self.seeds])
            self._record(ev)
            out.append(ev)
        return out

    def _record(self, ev: Evaluation) -> None:
        self.evaluated[ev.class_id] = ev
        self.order.append(ev)
        if self._best is None or ev.sort_key < self._best.sort_key:
            self._best = ev
            if self.bar is not None:
                self.bar.set_postfix(best=f"{ev.graded:.3f}", refresh=False)
        used = len(self.order) * len(self.seeds)
        self.history.append((used, self._best.graded))
        self.rows.append((used, ev.class_id, ev.graded, ev.exact, self._best.graded,
                          self._best.class_id))

    @property
    def used(self) -> int:
        return len(self.order) * len(self.seeds)


def _total_classes(S: int, max_bond: int, counts) -> int | None:
    try:
        return count_classes(S, max_bond, counts)
    except ValueError:  # too many raw orbital matrices to count
        return None


def search(target, species=None, *, method: str = "tpe", budget: int | None = None,
           seeds=2, iterations: int = DEFAULT_ITERATIONS, workers: int = 1,
           backend: str = "local", out: str | Path | None = None, seed: int = 0,
           early_stop: int | None = None, progress: bool | None = True, max_bond: int = 4,
           preset: str | None = None, batch: int | None = None, ray_address: str | None = None,
           max_classes: int = MAX_EXHAUSTIVE_CLASSES, cache: EpisodeCache | None = None,
           dim: int = 2) -> SearchResult:
    """Search the canonical bond-constraint classes for the best one on ``target``.

    Parameters
    ----------
    target : str or mapping
        A target of :func:`.targets.parse_target` (``"H2O"``, ``"ring:6[C2O4]"``, ...).
    species : mapping or str, optional
        The swarm (``"hydrogen=24,oxygen=12"``); default from the target (:func:`design_swarm`).
    method : ``"exhaustive"``, ``"random"``, ``"tpe"``, ``"rspg"`` or ``"per-species"`` (see
        the module docstring).
    budget : int
        Episodes (classes × seeds); required for random, tpe and rspg, optional for
        exhaustive.
    seeds : int or sequence of int
        k (seeds 0..k−1) or the episode seeds themselves.
    iterations : int
        Iterations per episode (the cap, with ``early_stop``).
    workers, backend, ray_address
        ``workers`` single-threaded processes (``backend="local"``) or Ray tasks.
    out : path, optional
        Directory for ``cache.jsonl``, ``result.json`` and ``history.csv`` (checked writable
        before any work). Without it, nothing is written and the cache lives in memory
        (or pass ``cache=``).
    seed : int
        Seed of the random and TPE samplers and of the rspg policy (exhaustive ignores it).
    early_stop : int, optional
        :func:`.swarm.run_episode` window (checked every :data:`CHECK_EVERY` iterations).
    progress : bool or None
        tqdm bar on stderr (None: only on a terminal with ``CI`` unset).
    batch : int, optional
        TPE trials or rspg samples asked per round (default ``workers``; rspg: max(8,
        ``workers``)).
    max_classes : int
        Exhaustive search refuses spaces with more classes.
    dim : int
        2, or 3 for the swarm in the cube (:func:`.swarm.design_swarm`).
    """
    t0 = time.perf_counter()
    plan = _plan(target, species, method, budget, seeds, iterations, workers, backend, out,
                 seed, early_stop, (max_bond, dim), preset, batch, ray_address, max_classes)
    st, note = _execute(plan, cache, progress)
    return _report(plan, st, note, time.perf_counter() - t0)


class _Plan(NamedTuple):
    """A search as checked and sized before any episode runs (:func:`_plan`)."""

    method: str
    config: Any
    spec: str
    seeds: tuple[int, ...]
    iterations: int
    early_stop: int | None
    workers: int
    backend: str
    ray_address: str | None
    seed: int
    batch: int
    budget: int
    total: int | None  # classes in the space (None: too many to count)
    n_classes: int  # classes the budget pays for
    out_dir: Path | None
    preset: str | None = None


def _plan(target, species, method, budget, seeds, iterations, workers, backend, out, seed,
          early_stop, swarm, preset, batch, ray_address, max_classes) -> _Plan:
    """Every argument of :func:`search` checked (one :class:`SearchError` each), the swarm
    built (``swarm``: its max_bond and dimension), the space counted and the budget sized;
    ``out`` checked writable."""
    (seed_t, iterations, workers, seed, early_stop, max_classes, batch, budget, config,
     spec) = _check_search_args(target, species, method, backend, ray_address, seeds,
                                iterations, workers, seed, early_stop, max_classes, batch,
                                budget, preset, swarm)
    k = len(seed_t)
    S, mb = config.n_species, config.max_bond
    total = _total_classes(S, mb, [s.count for s in config.species])
    budget = _check_budget(method, budget, total, k, max_classes, S, mb)
    _check_optional_deps(method, backend)
    out_dir = None if out is None else check_writable_dir(out, "--out")
    return _Plan(method, config, spec, seed_t, iterations, early_stop, workers, backend,
                 ray_address, seed, batch, budget, total, budget // k, out_dir, preset)


def _execute(plan: _Plan, cache: EpisodeCache | None, progress) -> tuple[_Search, str | None]:
    """Run the planned search (its own cache unless ``cache`` is given, a progress bar if
    asked); returns the search state and why it stopped early, if it did."""
    own_cache = cache is None
    if own_cache:
        cache = EpisodeCache(None if plan.out_dir is None else plan.out_dir / "cache.jsonl")
    k, total = len(plan.seeds), plan.total
    bar = None
    if show_progress(progress):
        from tqdm.auto import tqdm

        bar_total = (min(plan.n_classes, total) if total is not None else plan.n_classes) * k
        bar = tqdm(total=bar_total, desc=f"design {plan.method}", unit="ep", file=sys.stderr,
                   dynamic_ncols=True, smoothing=0.05)
    try:
        with Executor(executor_kind(plan.backend, plan.workers), plan.workers,
                      ray_address=plan.ray_address) as ex:
            batches = _EpisodeBatches(ex, plan.config, plan.spec, plan.iterations,
                                      plan.early_stop)
            st = _Search(plan.config, plan.spec, plan.seeds, plan.iterations, plan.early_stop,
                         cache, batches, bar)
            note = _run_method(st, plan, total)
    finally:
        if bar is not None:
            bar.close()
        if own_cache:
            cache.close()
    return st, note


def _report(plan: _Plan, st: _Search, note: str | None, wall_time: float) -> SearchResult:
    """The :class:`SearchResult` of a finished search (and its files, with ``out``)."""
    if not st.order:
        raise SearchError(f"{plan.method}: no class was evaluated")
    best = min(st.order, key=lambda e: e.sort_key)
    config = plan.config
    res = SearchResult(
        target=plan.spec, species={s.name: s.count for s in config.species},
        method=plan.method, best_bound=best.bound, best_orbitals=best.orbitals,
        best_class_id=best.class_id, best_score=best.graded, best_exact=best.exact,
        episodes=st.episodes, simulated_iterations=st.sim_iterations, cache_hits=st.hits,
        classes_evaluated=len(st.order), budget=plan.budget, budget_used=st.used,
        history=list(st.history), wall_time=wall_time, evaluations=st.order, seed=plan.seed,
        seeds=plan.seeds, iterations=plan.iterations, early_stop=plan.early_stop,
        out=plan.out_dir, note=note)
    if plan.out_dir is not None:
        _write_outputs(res, st.rows, config, plan.batch)
    return res


def _check_search_args(target, species, method, backend, ray_address, seeds, iterations,
                       workers, seed, early_stop, max_classes, batch, budget, preset,
                       swarm):
    """Every argument of :func:`search` checked (one :class:`SearchError` each) and the swarm
    built: ``(seeds, iterations, workers, seed, early_stop, max_classes, batch, budget,
    config, target spec)``."""
    try:
        if method not in METHODS:
            raise SearchError(f"method: expected one of {', '.join(METHODS)}, found {method!r}")
        if backend not in ("local", "ray"):
            raise SearchError(f"backend: expected 'local' or 'ray', found {backend!r}")
        if ray_address and backend != "ray":
            raise SearchError("ray_address needs backend='ray'")
        seed_t = _seed_list(seeds)
        iterations = check_int("iterations", iterations, min=1)
        workers = check_int("workers", workers, min=1)
        seed = check_int("seed", seed, min=0)
        early_stop = _check_early_stop(early_stop)
        max_classes = check_int("max_classes", max_classes, min=1)
        batch = _check_batch(method, batch, workers)
        if budget is not None:
            budget = check_int("budget", budget, min=1)
        max_bond, dim = swarm
        config = design_swarm(target, species, preset=preset, max_bond=max_bond, dim=dim)
        spec = parse_target(target, config.symbols).spec
    except SearchError:
        raise
    except ValueError as exc:
        raise SearchError(str(exc)) from None
    return (seed_t, iterations, workers, seed, early_stop, max_classes, batch, budget, config,
            spec)


def _check_batch(method: str, batch, workers: int) -> int:
    """Proposals asked per round: ``batch``, by default ``workers`` (rspg: max(8, workers));
    rspg needs two (it reinforces the top quantile of a batch)."""
    if batch is None:
        return max(RSPG_BATCH, workers) if method in LEARNERS else workers
    batch = check_int("batch", batch, min=1)
    if method in LEARNERS and batch < 2:
        raise SearchError(f"batch: expected at least 2 for method {method} (it reinforces the "
                          f"top quantile of a batch), found {batch}; fix: --batch 8 (or leave "
                          f"it out)")
    return batch


def _check_budget(method, budget, total, k, max_classes, S, mb) -> int:
    """The episode budget: all classes × seeds for exhaustive (refused past ``max_classes``
    or above the given budget); required for random, tpe and rspg; at least one class's
    seeds."""
    if method == "exhaustive":
        if total is None or total > max_classes:
            how_many = "too many classes to count" if total is None else f"{total:,} classes"
            raise SearchError(
                f"exhaustive: the space has {how_many} (S = {S}, max_bond = {mb}), more than "
                f"the limit of {max_classes:,}; use method random or tpe (or rspg) with a "
                f"budget, or a smaller max_bond")
        need = total * k
        if budget is None:
            budget = need
        elif budget < need:
            raise SearchError(
                f"exhaustive: evaluating all {total:,} classes on {k} seed(s) takes {need:,} "
                f"episodes, more than the budget of {budget:,}; raise the budget (or leave it "
                f"out), or use method random or tpe (or rspg)")
    elif budget is None:
        raise SearchError(f"budget: method {method} needs a budget of episodes (classes × "
                          f"seeds), e.g. {50 * k}")
    if budget < k:
        raise SearchError(f"budget: expected at least one class's worth of episodes (seeds = "
                          f"{k}), found {budget}; raise the budget or use fewer seeds")
    return budget


def _check_optional_deps(method: str, backend: str) -> None:
    """Optuna for tpe, torch for rspg, Ray for the ray backend: one line naming the install,
    before any work."""
    if method == "tpe":
        try:
            import optuna  # noqa: F401
        except ImportError:
            raise SearchError("method tpe needs Optuna, which is not installed: "
                              "pip install optuna") from None
    if method in LEARNERS:
        try:
            import torch  # noqa: F401
        except ImportError:
            raise SearchError(f"method {method}: expected torch (the risk-seeking learner's "
                              f"policy), found it not installed; fix: pip install "
                              f"'swarm_chem_env[rl]'") from None
    if backend == "ray" and not ray_available():
        raise SearchError(f"backend ray needs Ray, which is not installed: {RAY_HINT}")


def _run_method(st: _Search, plan: _Plan, total: int | None) -> str | None:
    """Drive the planned method's :class:`~.designers.Designer` on ``st`` until it has nothing
    more to propose; returns why it stopped early, if it did."""
    designer, k = make_designer(plan.method, plan.config, plan.n_classes, total, plan.seed,
                                plan.batch, plan.workers, target=plan.spec,
                                budget=plan.n_classes * len(plan.seeds),
                                iterations=plan.iterations, early_stop=plan.early_stop,
                                preset=plan.preset)
    while (todo := designer.ask(k)) is not None:
        designer.tell(st.evaluate_many(todo) if todo else [])
    return designer.note


def make_designer(method: str, config, n_classes: int, total: int | None, seed: int,
                  batch: int, workers: int, *, target: str | None = None,
                  budget: int | None = None, iterations: int = DEFAULT_ITERATIONS,
                  early_stop: int | None = None, preset: str | None = None
                  ) -> tuple[Designer, int]:
    """The :class:`~.designers.Designer` of ``method`` on ``config``'s space for
    ``n_classes`` classes (``total`` in the space, None: too many to count) and the classes to
    ask it for at a time: TPE's and rspg's ``batch``, else chunks of max(64, 8 · workers), so
    that the cache file grows as the search goes. rspg (:func:`.learners.rspg.search_designer`)
    also needs the ``target`` spec; its entropy schedule runs over ``budget`` episodes
    (default ``n_classes``), its env is built with ``iterations``, ``early_stop`` and
    ``preset``."""
    S, mb = config.n_species, config.max_bond
    counts = [s.count for s in config.species]
    chunk = max(64, 8 * workers)
    if method == "exhaustive":
        return ExhaustiveDesigner(S, mb, counts), chunk
    if method == "random":
        return RandomDesigner(S, mb, counts, n_classes, total, seed), chunk
    if method in LEARNERS:
        if target is None:
            raise SearchError(f"make_designer: expected target= (the spec the {method} policy "
                              "designs for), found None; fix: pass target='H2O' or the like")
        from .learners.per_species import IndependentLearners
        from .learners.rspg import search_designer

        learner = search_designer(config, target, n_classes=n_classes, total=total,
                                  batch=batch, seed=seed,
                                  budget=n_classes if budget is None else budget,
                                  iterations=iterations, early_stop=early_stop, preset=preset,
                                  learner=IndependentLearners if method == "per-species"
                                  else None, name=method)
        return learner, batch
    if method != "tpe":
        raise SearchError(f"method: expected one of {', '.join(METHODS)}, found {method!r}")
    names = [s.name for s in config.species]
    return TPEDesigner(S, mb, counts, n_classes, total, seed, names), batch


def _write_outputs(res: SearchResult, rows: Iterable[tuple], config, batch: int) -> None:
    from ..reproduce.runner import package_version

    doc = {
        "format": 1, "version": package_version(),
        "target": res.target, "species": res.species, "swarm": swarm_key(config),
        "method": res.method, "seed": res.seed, "seeds": list(res.seeds),
        "iterations_per_episode": res.iterations, "early_stop": res.early_stop,
        "check_every": CHECK_EVERY if res.early_stop is not None else None,
        "max_bond": config.max_bond, "budget": res.budget,
        "batch": batch if res.method in ("tpe", *LEARNERS) else None,
        **{k: v for k, v in res.summary().items() if k not in ("out",)},
        "best": res.best.summary(),
        "budget_used": res.budget_used, "classes_evaluated": res.classes_evaluated,
        "note": res.note,
        "ranking": [{k: v for k, v in e.summary().items() if k != "per_seed"}
                    for e in res.ranking()],
    }
    atomic_write(res.out / "result.json", json.dumps(doc, indent=1) + "\n")
    tmp = res.out / "history.csv.tmp"
    try:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["episode", "class_id", "score", "exact", "best_score", "best_class_id"])
            for used, cid, g, e, bg, bcid in rows:
                w.writerow([used, cid, repr(g), repr(e), repr(bg), bcid])
        tmp.replace(res.out / "history.csv")
    finally:
        tmp.unlink(missing_ok=True)
