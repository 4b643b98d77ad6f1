"""Molecule on demand: bond constraints for a target, for the swarm on screen.

A :class:`DesignJob` asks for the constraints of one target, in a background thread (or in the
calling thread, ``background=False``, as headless runs do), and reports its progress as it goes:

* **search** (default): :func:`swarm_chem_env.design.search.search` on the species on screen
  with their counts (``species={"hydrogen": 120, "oxygen": 60}``; the design swarm has the
  same robots at the same density) with a small budget (TPE when Optuna is installed, else
  random), one seed per class and a capped episode length; the progress (episodes done, best
  score so far) comes from the episode cache the search writes each result to. A swarm with
  species outside the design set (hydrogen, oxygen, nitrogen, carbon: e.g. the bridge) is
  searched with random canonical classes evaluated on the swarm's own config
  (:func:`~swarm_chem_env.design.search.evaluate`).
* **policy**: a PPO model of ``train/ppo_bond_design.py``, loaded as ``train/evaluate.py`` does
  (``PPO.load``), asked once for an action on the design env of the target and the species on
  screen (its first decision, deterministic), canonicalised.

The result is mapped back to the swarm's own species table by name (:meth:`DesignJob.result`):
one :class:`~swarm_chem_env.Constraints` for ``Simulator.set_constraints``, with the rows and
columns of species absent from the design swarm kept as they were (:func:`map_by_name`, which
the learned schedules of :mod:`.schedule_demand` are mapped with too).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..physics.constraints import Constraints

__all__ = ["DesignJob", "SearchOptions", "load_policy", "map_by_name", "swarm_misfit"]


@dataclass
class SearchOptions:
    """How :class:`DesignJob` searches: the arguments it passes to ``search``."""

    budget: int = 24  # episodes (one seed each: classes)
    iterations: int = 600  # iterations per episode (early stop may cut them)
    early_stop: int | None = 100
    method: str | None = None  # None: "tpe" if Optuna is installed, else "random"
    seeds: int = 1
    seed: int = 0

    def resolved_method(self) -> str:
        if self.method is not None:
            return self.method
        try:
            import optuna  # noqa: F401
        except ImportError:
            return "random"
        return "tpe"


class _Cancelled(Exception):
    pass


def _progress_cache(job: DesignJob):
    from ..design.search import EpisodeCache

    class ProgressCache(EpisodeCache):
        """An in-memory episode cache that reports every episode to the job (and stops the
        search when the job is cancelled)."""

        def get(self, key):
            if job._cancel.is_set():
                raise _Cancelled
            return super().get(key)

        def put(self, key, result):
            super().put(key, result)
            job._episode(result)
            if job._cancel.is_set():
                raise _Cancelled

    return ProgressCache(None)


def load_policy(path: str | Path, device: str = "cpu"):
    """A PPO model of ``train/ppo_bond_design.py`` (as ``train/evaluate.py`` loads it)."""
    try:
        from stable_baselines3 import PPO
    except ImportError as exc:
        raise ImportError(f"--policy needs stable-baselines3 ({exc}); install the rl extra: "
                          "pip install 'swarm_chem_env[rl]'") from exc
    p = Path(path)
    if not p.is_file() and p.with_suffix(".zip").is_file():
        p = p.with_suffix(".zip")
    if not p.is_file():
        raise ValueError(f"--policy: no such file {str(path)!r}; expected the model.zip of "
                         "train/ppo_bond_design.py")
    try:
        return PPO.load(str(p), device=device)
    except Exception as exc:  # noqa: BLE001 - any unreadable file gets one message
        raise ValueError(f"--policy: cannot load {str(p)!r} as an SB3 PPO model ({exc})") from None


def swarm_misfit(tgt, config) -> str | None:
    """Why ``config``'s swarm cannot make target ``tgt`` (a species it needs has no robots,
    or it has more robots than the swarm), saying what to add; None when it can."""
    from ..design.targets import target_counts

    need, _, size = target_counts(tgt, config.n_species)
    have = np.array([sp.count for sp in config.species])
    missing = [config.species_names[k] for k in np.flatnonzero((need > 0) & (have == 0))]
    if missing:
        k = config.species_names.index(missing[0])
        return (f"{tgt.spec} needs {', '.join(missing)}: press {k + 1} and right-click to add "
                "some" if k < 9 else f"{tgt.spec} needs {', '.join(missing)}")
    if size > int(have.sum()):
        return f"{tgt.spec} has {size} robots, more than the swarm's {int(have.sum())}"
    return None


def map_by_name(screen_names, constraints: Constraints, names, bound, orbitals, *,
                max_bond: int | None = None) -> Constraints:
    """Constraints given for the species ``names`` (``bound`` (K,), ``orbitals`` (K, K) in that
    order) put onto a swarm whose species table is ``screen_names``.

    Parameters
    ----------
    screen_names : sequence of str
        The swarm's species names, in its table order (S of them).
    constraints : Constraints
        The constraints in force (kept for the species not in ``names``).
    names : sequence of str
        The K species ``bound`` and ``orbitals`` are given for; each one in ``screen_names``.
    bound, orbitals : (K,), (K, K) int array_like
        Their bounds and capacities, in the order of ``names``.
    max_bond : int, optional
        When given, the capacities are checked against it too (``Constraints.of``).

    Returns
    -------
    Constraints
        ``constraints`` with the rows and columns of ``names`` replaced; one ``ValueError``
        line if the result is not valid.
    """
    all_names = list(screen_names)
    orb = np.array(constraints.orbitals, np.int64)
    bnd = np.array(constraints.bound, np.int64)
    idx = [all_names.index(n) for n in names]
    b = np.asarray(bound, np.int64)
    o = np.asarray(orbitals, np.int64)
    for a, la in enumerate(idx):
        bnd[la] = b[a]
        for k, lk in enumerate(idx):
            orb[la, lk] = o[a, k]
    return Constraints.of(bnd, orb, n_species=len(all_names), max_bond=max_bond)


class DesignJob:
    """One request for the constraints of ``target`` (a spec string) on ``config``'s swarm.

    ``constraints`` is the :class:`~swarm_chem_env.Constraints` in force
    (``sim.bond_constraints``; kept where the design swarm has no say). ``search_fn`` replaces
    :func:`~swarm_chem_env.design.search.search` (same keyword arguments; it must return an
    object with ``species`` (name -> count, in the order of ``best_bound``), ``best_bound``,
    ``best_orbitals``, ``best_score``, ``best_exact``).
    ``policy`` is a loaded SB3 model or a path to one (then no search runs).

    Read while it runs: ``state`` ("running", "done", "failed", "cancelled"), ``done``/
    ``budget`` (episodes), ``best`` (the best episode so far: graded, exact, bound, orbitals in
    the design swarm's species order), ``error``, ``method``, ``wall_time``.
    """

    def __init__(self, target: str, config, constraints: Constraints, *,
                 options: SearchOptions | None = None,
                 search_fn: Callable[..., Any] | None = None, policy=None,
                 background: bool = True):
        self.target = str(target)
        self.config = config
        if not isinstance(constraints, Constraints):
            raise TypeError(f"DesignJob: expected the Constraints in force "
                            f"(sim.bond_constraints), found {type(constraints).__name__}")
        self.constraints0 = constraints
        self.options = options or SearchOptions()
        self.search_fn = search_fn
        self.policy = policy
        self.background = background
        self.state = "running"
        self.method = "policy" if policy is not None else (
            "custom" if search_fn is not None else self.options.resolved_method())
        self.budget = 1 if policy is not None else int(self.options.budget)
        self.done = 0
        self.best: SimpleNamespace | None = None
        self.error: str | None = None
        self.names: list[str] | None = None  # the design swarm's species, in its order
        self._result = None
        self._lock = threading.Lock()
        self._cancel = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = time.perf_counter()
        self._t1: float | None = None

    # ---- running ----------------------------------------------------------------------------
    def start(self) -> DesignJob:
        if self.background:
            self._thread = threading.Thread(target=self._run, name="swarm-chem-play-design",
                                            daemon=True)
            self._thread.start()
        else:
            self._run()
        return self

    def cancel(self) -> None:
        self._cancel.set()

    def join(self, timeout: float | None = None) -> bool:
        """Wait for the job; True if it has finished."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self.state != "running"

    @property
    def wall_time(self) -> float:
        return (self._t1 or time.perf_counter()) - self._t0

    def _species(self) -> dict[str, int]:
        return {s.name: s.count for s in self.config.species if s.count > 0}

    def _run(self) -> None:
        try:
            if self.policy is not None:
                res = self._ask_policy()
            else:
                res = self._search()
            names = list(res.species)
            with self._lock:
                self.names = names
                self._result = res
                self.state = "done"
        except _Cancelled:
            self.state = "cancelled"
        except Exception as exc:  # noqa: BLE001 - shown on the panel, never kills the app
            self.error = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.state = "failed"
        finally:
            self._t1 = time.perf_counter()

    def _episode(self, r) -> None:
        with self._lock:
            self.done += 1
            if self.best is None or (r.graded, r.exact) > (self.best.graded, self.best.exact):
                self.best = SimpleNamespace(graded=float(r.graded), exact=float(r.exact),
                                            bound=tuple(r.bound), orbitals=tuple(r.orbitals))

    def _search(self):
        from ..design.swarm import DESIGN_SPECIES

        o = self.options
        species = self._species()
        kwargs = dict(species=species, method=o.resolved_method(), budget=o.budget,
                      seeds=o.seeds, iterations=o.iterations, early_stop=o.early_stop,
                      progress=False, max_bond=self.config.max_bond, seed=o.seed,
                      cache=_progress_cache(self))
        if self.search_fn is not None:
            self.names = list(species)
            return self.search_fn(self.target, **kwargs)
        if set(species) <= set(DESIGN_SPECIES):
            from ..design.search import search

            order = [n for n in DESIGN_SPECIES if n in species]
            self.names = order
            return search(self.target, **{**kwargs, "species": {n: species[n] for n in order}})
        self.method = "random"
        self.names = list(self.config.species_names)
        return self._search_live()

    def _search_live(self):
        """Random canonical classes evaluated on the swarm's own config (species outside the
        design set)."""
        from ..design.canonical import action_nvec, canonical, class_id, decode_action
        from ..design.search import evaluate

        o = self.options
        c = self.config
        S, mb = c.n_species, c.max_bond
        counts = [s.count for s in c.species]
        rng = np.random.default_rng(o.seed)
        nvec = action_nvec(S, mb)
        seen: set[int] = set()
        cache = _progress_cache(self)
        best = None
        draws = 0
        while len(seen) * o.seeds < o.budget and draws < 100 * o.budget:
            draws += 1
            b, orb = decode_action(rng.integers(0, nvec), S, mb)
            cb, co = canonical(b, orb, counts)
            cid = class_id(cb, co, mb, counts)
            if cid in seen:
                continue
            seen.add(cid)
            ev = evaluate(c, self.target, cb, co, o.seeds, o.iterations, o.early_stop, cache)
            if best is None or ev.sort_key < best.sort_key:
                best = ev
        if best is None:
            raise ValueError("no class was evaluated")
        return SimpleNamespace(species={s.name: s.count for s in c.species},
                               best_bound=best.bound, best_orbitals=best.orbitals,
                               best_score=best.graded, best_exact=best.exact)

    def _ask_policy(self):
        from ..design.env import BondDesignEnv

        model = self.policy
        if isinstance(model, (str, Path)):
            model = self.policy = load_policy(model)  # the app keeps the loaded model
        meta = getattr(model, "design_meta", None) or {}
        species = self._species()
        want = list(meta.get("species", {}) or [])
        if want and sorted(want) != sorted(species):
            raise ValueError(f"the policy was trained on the species {want}; the swarm on "
                             f"screen has {list(species)}")
        env = BondDesignEnv(self.target, species, max_bond=int(meta.get("max_bond", 4)),
                            iterations=int(meta.get("iterations", 1000)),
                            decisions=int(meta.get("decisions", 1)))
        if (env.observation_space.shape != model.observation_space.shape
                or list(env.action_space.nvec) != list(model.action_space.nvec)):
            raise ValueError(f"the policy's spaces (observation {model.observation_space.shape})"
                             f" do not fit this swarm (observation "
                             f"{env.observation_space.shape})")
        obs, _ = env.reset(seed=self.options.seed)
        action, _ = model.predict(obs, deterministic=True)
        bound, orb = env.canonical(action)
        self.done = 1
        self.best = SimpleNamespace(graded=math.nan, exact=math.nan, bound=tuple(bound.tolist()),
                                    orbitals=tuple(map(tuple, orb.tolist())))
        return SimpleNamespace(species={s.name: s.count for s in env.config.species},
                               best_bound=bound, best_orbitals=orb, best_score=math.nan,
                               best_exact=math.nan)

    # ---- the result -------------------------------------------------------------------------
    def _full(self, names, bound, orbitals) -> Constraints:
        return map_by_name(self.config.species_names, self.constraints0, names, bound, orbitals)

    def result(self) -> Constraints | None:
        """The result's :class:`~swarm_chem_env.Constraints` in the swarm's species order, once
        done (None before)."""
        with self._lock:
            res = self._result
            names = self.names
        if res is None:
            return None
        return self._full(names, res.best_bound, res.best_orbitals)

    def best_so_far(self) -> Constraints | None:
        """The best episode's constraints so far, in the swarm's species order."""
        with self._lock:
            best, names = self.best, self.names
        if best is None or names is None:
            return None
        return self._full(names, best.bound, best.orbitals)

    @property
    def score(self) -> tuple[float, float] | None:
        """(graded, exact) of the result (the search's estimate), once done."""
        res = self._result
        if res is None:
            return None
        return float(res.best_score), float(res.best_exact)
