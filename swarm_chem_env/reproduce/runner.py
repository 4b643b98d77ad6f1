"""Running a reproduction sweep: many seeded swarms per experiment, in parallel, resumably.

The paper's protocol (Sec. IV-A, "Diversity of patterns") is 100 runs of 20000 iterations for
each of the four experiments water, methane, polyamines and oxocarbon
(:mod:`swarm_chem_env.protocol`). Here **run r of an
experiment uses seed S + r** (S = ``--seed``, default 1), so any single run can be re-run on its
own: ``swarm-chem simulate water --seed S+r --steps T`` gives the numbers stored in
``DIR/water/run_<r>/``. The ``seed`` field inside a config is ignored by a sweep.

Every run goes through one pure function, :func:`execute_run`, whatever the backend, on one
:class:`swarm_chem_env.executor.Executor`:

- ``backend="local"``: a process pool (kind ``"process"``) with the ``spawn``
  context and ``workers`` processes (default ``os.cpu_count()``); each worker is single-threaded
  (``NUMBA_NUM_THREADS=1``, ``OMP_NUM_THREADS=1``, set before numba is imported), so W workers use
  W cores. ``workers=0`` runs every run inline, one after the other, in the calling process
  (no pool: for debugging, tests and notebooks).
- ``backend="ray"``: the same calls as Ray tasks, on ``ray.init(address=...)`` or a local
  ``ray.init(num_cpus=workers)``. On a cluster the output directory must be on a filesystem that
  all nodes share, and the package must be installed on every node.

Both give byte-identical run files, because a run depends only on (config, seed, steps).

Every run stores every column of :data:`swarm_chem_env.metrics.METRICS`, including those added
with :func:`~swarm_chem_env.metrics.register_metric` in the calling process: each run's
:class:`~swarm_chem_env.Simulator` is given those columns as its own (``metrics=``), so the
pool's workers and Ray's tasks register nothing (the columns' ``compute`` must be picklable, a
module-level function, for the local pool; Ray's cloudpickle also takes lambdas).
"""

from __future__ import annotations

import pickle
import re
import shutil
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import check_int
from .._io import check_writable_dir, show_progress
from ..executor import RAY_HINT, Executor, JobFailed, ray_available
from ..metrics import METRICS, MetricColumn
from ..protocol import DEFAULT_SEED, PAPER_EXPERIMENTS, PAPER_ITERATIONS, PAPER_RUNS
from ..state import SwarmState
from ..workers import SINGLE_THREAD_ENV, available_cpus
from . import store
from .store import ReproduceError, RunsFailedError

__all__ = [
    "PAPER_EXPERIMENTS",
    "PAPER_RUNS",
    "PAPER_ITERATIONS",
    "DEFAULT_SEED",
    "DEFAULT_OUT",
    "SINGLE_THREAD_ENV",
    "Experiment",
    "RunTask",
    "SweepResult",
    "resolve_experiments",
    "execute_run",
    "run_sweep",
    "package_version",
    "available_cpus",
]

DEFAULT_OUT = "runs/reproduce"

# One thread per worker: the workers already use every core, and a run's result must not depend
# on a thread count. Set before numba is imported (numba reads NUMBA_NUM_THREADS at import).
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


def package_version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("swarm_chem_env")
    except PackageNotFoundError:
        pass
    try:
        import swarm_chem_env

        return str(getattr(swarm_chem_env, "__version__", "unknown"))
    except Exception:  # noqa: BLE001 - a version string must never break a sweep
        return "unknown"


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


# ---- experiments -----------------------------------------------------------------------
@dataclass(frozen=True)
class Experiment:
    """One experiment of a sweep: its directory name, where it came from, and its config."""

    name: str  # directory name under DIR (preset name or YAML file stem)
    source: str  # what the user gave: a preset name or a YAML path
    config: dict[str, Any]  # plain-data config (SwarmConfig.to_dict()), sent to the workers


def resolve_experiments(specs: Sequence[Any]) -> list[Experiment]:
    """Experiments from preset names, YAML paths, ``SwarmConfig`` objects or (name, config) pairs.

    Every config is loaded and validated here, in the parent, so bad input fails with one clear
    error before any worker starts.
    """
    from ..configs import load_config

    if isinstance(specs, (str, Path)):
        specs = [specs]
    if not specs:
        raise ReproduceError("no experiments given; name presets (e.g. water) or YAML files")
    out: list[Experiment] = []
    for spec in specs:
        if isinstance(spec, tuple) and len(spec) == 2:
            name, cfg_spec = str(spec[0]), spec[1]
            source = cfg_spec if isinstance(cfg_spec, (str, Path)) else name
        elif isinstance(spec, (str, Path)):
            s = str(spec)
            is_file = s.endswith((".yaml", ".yml")) or Path(s).is_file()
            name = Path(s).stem if is_file else s
            cfg_spec, source = s, s
        elif hasattr(spec, "to_dict"):
            name, cfg_spec, source = str(getattr(spec, "name", "custom")), spec, "config"
        else:
            raise ReproduceError(
                f"experiment {spec!r}: expected a preset name, a YAML path, a SwarmConfig or a "
                "(name, config) pair"
            )
        cfg = load_config(cfg_spec)
        if not _NAME_RE.match(name):
            raise ReproduceError(
                f"experiment name {name!r}: expected letters, digits, '_', '-', '.', '+' (it "
                "names a directory); rename the YAML file"
            )
        out.append(Experiment(name=name, source=str(source), config=store.config_to_dict(cfg)))
    names = [e.name for e in out]
    dups = sorted({n for n in names if names.count(n) > 1})
    if dups:
        raise ReproduceError(
            f"experiment names must be unique (they name directories), found {dups} more than "
            "once; give each YAML file a different name"
        )
    return out


# ---- one run ---------------------------------------------------------------------------
def _final_value(name: str, v: float, specs: dict) -> int | float:
    """A last-iteration value for ``final.json``: an ``int`` column's integral value as int
    (``specs``: the run's own column declarations, by name)."""
    col = specs.get(name) or (METRICS[name] if name in METRICS else None)
    if name == "iteration" or (col is not None and col.dtype == "int" and float(v).is_integer()):
        return int(v)
    return float(v)


def _run_index(out_dir: Path) -> int | None:
    m = re.match(r"^run_(\d+)$", out_dir.name)
    return int(m.group(1)) if m else None


def _checked_metrics(res: Any, steps: int) -> tuple[np.ndarray, tuple[str, ...]]:
    """``run_fn``'s metrics (steps, len(columns)) float64 and their column names, checked."""
    metrics = np.asarray(res.metrics, dtype=np.float64)
    columns = tuple(getattr(res, "columns", None) or METRICS.names)
    if metrics.shape != (int(steps), len(columns)) or columns[0] != "iteration":
        raise RuntimeError(
            f"run_fn returned metrics of shape {metrics.shape} with the columns {columns}, "
            f"expected ({steps}, {len(columns)}) with 'iteration' first"
        )
    return metrics, columns


def _stored_state(st: Any, steps: int, seed: int) -> SwarmState:
    """The final state ``st`` of a run as the :class:`SwarmState` a run directory stores."""
    return SwarmState(
        positions=np.asarray(st.positions, dtype=np.float64),
        velocities=np.asarray(st.velocities, dtype=np.float64),
        species=np.asarray(st.species, dtype=np.int32),
        bonds=np.asarray(st.bonds, dtype=np.int32),
        bond_counts=np.asarray(st.bond_counts, dtype=np.int32),
        bounded=np.asarray(st.bounded, dtype=bool),
        anchor=np.asarray(getattr(st, "anchor", np.zeros(len(st.species), bool)), dtype=bool),
        step=int(getattr(st, "step", steps)),
        seed=int(getattr(st, "seed", seed)),
        # differential-drive robots' headings (zeros for holonomic swarms), so that a stored
        # bridge run resumes exactly (`swarm-chem simulate --load-state`)
        heading=None if getattr(st, "heading", None) is None
        else np.asarray(st.heading, dtype=np.float64),
    )


def _drawing_metadata(cfg: Any) -> dict[str, np.ndarray]:
    """Drawing metadata stored with the state, so that the snapshot figure needs no config."""
    return {
        "radii": np.array(cfg.radii, dtype=np.float64),
        "half_width": np.float64(cfg.world.half_width),
        "species_names": np.array(list(cfg.species_names), dtype=str),
    }


def execute_run(
    experiment: str,
    config: Any,
    seed: int,
    steps: int,
    out_dir: str | Path,
    *,
    run_fn: Callable[..., Any] | None = None,
    metrics: Sequence[MetricColumn] | None = None,
) -> dict[str, Any]:
    """Simulate one seeded swarm and store it atomically in ``out_dir``; return its summary.

    ``config`` is a preset name, YAML path, config dict or ``SwarmConfig``; ``out_dir`` is the
    run directory ``DIR/<experiment>/run_<r:03d>`` (if it appears meanwhile holding the same
    result, e.g. from an orphaned worker, that one is kept). ``run_fn`` defaults
    to :func:`swarm_chem_env.simulator.run_swarm` and is called as ``run_fn(config, seed,
    steps)``; it returns an object with ``metrics`` (steps, len(columns)), ``columns`` (the names,
    ``iteration`` first; default :data:`~swarm_chem_env.metrics.METRICS`' names), ``census``,
    ``state`` and ``wall_time``. The returned dict is ``final.json`` (whose ``final`` holds the
    last row, every column) plus ``wall_time`` and ``path``. ``metrics``: the added metric
    columns the default ``run_fn`` computes (the simulator's own; default those registered in
    this process).
    """
    from ..configs import load_config

    out_dir = Path(out_dir)
    cfg = load_config(config)
    if run_fn is None:
        from ..simulator import run_swarm

        def run_fn(c, s, n):
            return run_swarm(c, s, n, metrics=metrics)
    started = _now()
    t0 = time.perf_counter()
    res = run_fn(cfg, int(seed), int(steps))
    wall = time.perf_counter() - t0

    rows, columns = _checked_metrics(res, steps)
    specs = {c.name: c for c in getattr(res, "specs", ())}
    final = {name: _final_value(name, v, specs)
             for name, v in zip(columns, rows[-1].tolist(), strict=True)}
    summary = {
        "experiment": experiment,
        "run": _run_index(out_dir),
        "seed": int(seed),
        "steps": int(steps),
        "config": store.config_to_dict(cfg),
        "final": final,
        "census": {str(k): int(v) for k, v in dict(res.census).items()},
        "version": package_version(),
    }
    state = _stored_state(res.state, steps, seed)
    drawing = _drawing_metadata(cfg)
    timing = {
        "wall_time_s": wall,
        "sim_wall_time_s": float(getattr(res, "wall_time", wall)),
        "started_at": started,
        "finished_at": _now(),
        **store.host_info(),
    }
    store.write_run(out_dir, metrics=rows, summary=summary, state=state, timing=timing,
                    config=cfg, state_extra=drawing, columns=columns)
    return {**summary, "wall_time": wall, "path": str(out_dir)}


# ---- sweep -------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunTask:
    experiment: str
    run: int
    seed: int
    steps: int
    config: dict[str, Any] = field(repr=False)
    out_dir: Path


@dataclass
class SweepResult:
    """What :func:`run_sweep` did."""

    out: Path
    experiments: list[Experiment]
    runs: int
    steps: int | dict[str, int]  # {experiment: steps} when the experiments' defaults differ
    seed: int
    executed: list[dict[str, Any]]
    skipped: list[RunTask]
    failed: list[tuple[RunTask, str]]
    wall_time: float

    def steps_for(self, experiment: str) -> int:
        """The iterations of each run of ``experiment``."""
        return self.steps[experiment] if isinstance(self.steps, Mapping) else self.steps


def _extra_metrics(backend: str, workers: int) -> tuple[MetricColumn, ...]:
    """The metrics registered in this process (each run's simulator is given them: a worker
    registers nothing), checked to reach a spawned worker."""
    extra = METRICS.extra
    if extra and workers and backend == "local":
        for c in extra:
            try:
                pickle.dumps(c)
            except Exception as exc:  # noqa: BLE001 - PicklingError, AttributeError, TypeError
                raise ReproduceError(
                    f"metric {c.name!r} (register_metric) cannot be sent to the worker "
                    f"processes: its compute {c.compute!r} is not picklable ({exc}); define "
                    "it as a module-level function, or run the sweep inline with workers=0"
                ) from None
    return extra


def _execute_task(extra: Sequence[MetricColumn], run_fn, t: RunTask) -> dict[str, Any]:
    """:func:`execute_run` of one task, in a worker or inline, its simulator given the parent's
    added metrics."""
    return execute_run(t.experiment, t.config, t.seed, t.steps, t.out_dir, run_fn=run_fn,
                       metrics=extra)


def _run_tasks(tasks, workers, backend, address, run_fn, on_done, extra=()) -> None:
    """Every task on one :class:`~swarm_chem_env.executor.Executor`: inline (``workers=0``),
    a process pool (``backend="local"``) or Ray tasks; a task that raises is one failed run
    (``on_done(task, None, error text)``), the others go on."""
    if backend == "ray":
        kind = "ray"  # the nodes write to the absolute run directories
        tasks = [replace(t, out_dir=t.out_dir.absolute()) for t in tasks]
    else:
        kind = "process" if workers else "inline"
        workers = min(workers, len(tasks)) if workers else 1

    def done(i: int, result) -> None:
        if isinstance(result, JobFailed):
            on_done(tasks[i], None, result.message)
        else:
            on_done(tasks[i], result, None)

    with Executor(kind, workers, ray_address=address or None) as ex:
        ex.map(_execute_task, tasks, shared=(tuple(extra), run_fn), on_done=done,
               errors="return")


def _steps_text(steps) -> str:
    if isinstance(steps, Mapping):
        return ", ".join(f"{k}: {v}" for k, v in steps.items())
    return str(steps)



def run_sweep(
    experiments: Sequence[Any] = PAPER_EXPERIMENTS,
    *,
    runs: int = PAPER_RUNS,
    steps: int | None = PAPER_ITERATIONS,
    seed: int = DEFAULT_SEED,
    out: str | Path = DEFAULT_OUT,
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    overwrite: bool = False,
    progress: bool | None = None,
    run_fn: Callable[..., Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> SweepResult:
    """Run (or resume) a sweep: ``runs`` seeded runs of ``steps`` iterations per experiment.

    Finished runs already in ``out`` that match (seed, steps, config) are skipped; a stored run
    that does not match is an error unless ``overwrite`` (which deletes the stored runs of the
    requested experiments first). Raises :class:`ReproduceError` at the end if a run failed;
    every other run is stored regardless. ``progress=None`` shows a tqdm bar only on a terminal
    when ``CI`` is unset; otherwise one line per finished experiment goes to ``log``.
    ``workers=0`` (local backend only) runs the runs inline in this process, without a pool.
    ``steps=None`` gives every experiment its own default
    (:func:`~swarm_chem_env.reproduce.bridge.default_steps`: an anchor schedule's last move
    + 100 s, e.g. 50000 for ``bridge``; otherwise the paper's 20000); the result's ``steps`` is
    then ``{experiment: steps}`` unless they all agree.
    """
    t_start = time.perf_counter()
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    runs, steps, seed, workers = _check_sweep_args(runs, steps, seed, workers, backend,
                                                   ray_address)
    exps = resolve_experiments(experiments)
    steps_of, steps = _steps_of(exps, steps)
    out = check_writable_dir(out, "--out")  # OutputPathError (a ValueError) before any run
    store.clean_stale_tmp(out, [e.name for e in exps])
    tasks, skipped = _plan(exps, runs, seed, steps_of, steps, out, overwrite)
    # metrics added with register_metric go to the workers too: fail now if they cannot
    extra = _extra_metrics(backend, workers) if tasks else ()
    manifest, invocation = _begin_manifest(out, exps, runs, steps, steps_of, seed, workers,
                                           backend, ray_address, len(tasks), len(skipped))
    if skipped:
        _log_skipped(skipped, out, log)
    tracker = _Tracker(tasks, runs, show_progress(progress), log, t_start)
    status = "interrupted"
    try:
        if tasks:
            _run_tasks(tasks, workers, backend, ray_address, run_fn, tracker.done, extra)
        status = "failed" if tracker.failed else "complete"
    finally:
        tracker.close()
        store.clean_stale_tmp(out, [e.name for e in exps])
        wall = time.perf_counter() - t_start
        _end_manifest(out, manifest, invocation, status, wall, tracker)
    if tracker.failed:
        lines = "\n".join(f"  {t.experiment} run {t.run} (seed {t.seed})"
                          for t, _ in tracker.failed)
        raise RunsFailedError(
            f"{len(tracker.failed)} of {len(tasks)} runs failed (their errors are printed above; "
            f"the other runs are stored in {out}):\n{lines}\nFix the cause and run the same "
            "command again: finished runs are skipped."
        )
    return SweepResult(out=out, experiments=exps, runs=runs, steps=steps, seed=seed,
                       executed=tracker.executed, skipped=skipped, failed=tracker.failed,
                       wall_time=wall)


def _check_sweep_args(runs, steps, seed, workers, backend, ray_address):
    """The sweep's integers checked and the backend options consistent (one
    :class:`ReproduceError` each); ``(runs, steps, seed, workers)``."""
    if workers is None:
        workers = available_cpus()
    try:
        runs = check_int("runs", runs, min=1)
        if steps is not None:
            steps = check_int("steps", steps, min=1)
        seed, workers = check_int("seed", seed, min=0), check_int("workers", workers, min=0)
    except ValueError as exc:
        raise ReproduceError(str(exc)) from None
    if backend not in ("local", "ray"):
        raise ReproduceError(f"backend: expected 'local' or 'ray', found {backend!r}")
    if workers == 0 and backend != "local":
        raise ReproduceError("workers=0 (inline, no pool) needs backend 'local'; give Ray at "
                             "least one worker")
    if ray_address and backend != "ray":
        raise ReproduceError("--ray-address needs --backend ray")
    if backend == "ray" and not ray_available():
        raise ReproduceError(f"--backend ray needs Ray, which is not installed: {RAY_HINT}")
    return runs, steps, seed, workers


def _steps_of(exps, steps):
    """``({experiment: steps}, steps)``: each experiment's own default where ``steps`` is None;
    the second is one number when they all agree, else the mapping."""
    if steps is None:
        from .bridge import default_steps

        steps_of = {e.name: default_steps(e.config) for e in exps}
    else:
        steps_of = {e.name: steps for e in exps}
    if len(set(steps_of.values())) == 1:
        return steps_of, next(iter(steps_of.values()))
    return steps_of, dict(steps_of)


def _plan(exps, runs, seed, steps_of, steps, out, overwrite):
    """``(tasks to run, finished runs to skip)``; refuses stored runs that differ from the
    request before anything starts (``overwrite`` deletes them first)."""
    if overwrite:
        for e in exps:
            for _r, p in store.list_runs(out, e.name):
                shutil.rmtree(p)
    tasks: list[RunTask] = []
    skipped: list[RunTask] = []
    conflicts: list[str] = []
    for e in exps:
        for r in range(runs):
            t = RunTask(e.name, r, seed + r, steps_of[e.name], e.config,
                        store.run_dir(out, e.name, r))
            if not t.out_dir.is_dir():
                tasks.append(t)
                continue
            cols = tuple(c.name for c in METRICS.for_config(e.config))
            why = store.check_existing(t.out_dir, seed=t.seed, steps=t.steps, config=e.config,
                                       columns=cols)
            if why is None:
                skipped.append(t)
            else:
                conflicts.append(f"  {t.out_dir}: {why}")
    if conflicts:
        shown = "\n".join(conflicts[:10]) + (
            f"\n  ... and {len(conflicts) - 10} more" if len(conflicts) > 10 else ""
        )
        raise ReproduceError(
            f"{out} already holds runs that differ from this request "
            f"(seed {seed} + r, {_steps_text(steps)} steps):\n{shown}\n"
            "Use a new --out directory, or pass --overwrite to delete the stored runs of these "
            "experiments and run them again."
        )
    return tasks, skipped


def _begin_manifest(out, exps, runs, steps, steps_of, seed, workers, backend, ray_address,
                    n_tasks, n_skipped):
    """Record this invocation (and the experiments it asks for) in ``out``'s manifest before
    any run starts; ``(manifest, invocation)``."""
    manifest = store.read_manifest(out) or {}
    invocation = {
        "started_at": _now(), "finished_at": None, "status": "running",
        "argv": list(sys.argv), "experiments": [e.name for e in exps], "runs": runs,
        "steps": steps, "seed": seed, "workers": workers, "backend": backend,
        "ray_address": ray_address, "runs_to_execute": n_tasks, "runs_skipped": n_skipped,
        "version": package_version(), **store.host_info(),
    }
    exp_entries = dict(manifest.get("experiments", {}))
    for e in exps:
        exp_entries[e.name] = {"source": e.source, "config": e.config, "runs": runs,
                               "seed": seed, "seeds": [seed + r for r in range(runs)],
                               "steps": steps_of[e.name]}
    manifest.update({
        "format": 1,
        "package": "swarm_chem_env",
        "version": package_version(),
        "seed_rule": "run r of an experiment uses seed S + r (S = --seed); "
        "reproduce one run with: swarm-chem simulate <experiment> --seed S+r --steps T",
        "experiments": exp_entries,
        # JSON objects are written with sorted keys; this keeps the user's order
        "experiment_order": list(dict.fromkeys(
            [*manifest.get("experiment_order", []), *(e.name for e in exps)])),
        "workers": workers,
        "backend": backend,
        "started_at": manifest.get("started_at") or invocation["started_at"],
        "invocations": [*manifest.get("invocations", []), invocation],
    })
    manifest.setdefault("created_at", invocation["started_at"])
    store.write_manifest(out, manifest)
    return manifest, invocation


def _end_manifest(out, manifest, invocation, status, wall, tracker) -> None:
    """Close this invocation's entry (status, wall time, runs executed and failed)."""
    invocation.update(finished_at=_now(), status=status, wall_time_s=wall,
                      runs_executed=len(tracker.executed), runs_failed=len(tracker.failed))
    manifest.update(
        finished_at=invocation["finished_at"], status=status, wall_time_s=wall,
        total_wall_time_s=sum(float(i.get("wall_time_s") or 0.0)
                              for i in manifest["invocations"]),
    )
    store.write_manifest(out, manifest)


def _log_skipped(skipped, out, log) -> None:
    log(f"[reproduce] {len(skipped)} finished runs found in {out}; skipping them")
    version = package_version()
    old = sorted({str(store.read_final(t.out_dir).get("version")) for t in skipped} - {version})
    if old:
        log(f"[reproduce] warning: some stored runs were made by swarm_chem_env {old}, this "
            f"is {version}; pass --overwrite to run everything with this version")


class _Tracker:
    """The runs' outcomes as they finish: a tqdm bar (``show_bar`` and tasks to run) or one
    line per finished experiment, and the first error in full."""

    def __init__(self, tasks, runs: int, show_bar: bool, log, t_start: float):
        self.executed: list[dict[str, Any]] = []
        self.failed: list[tuple[RunTask, str]] = []
        self.todo: dict[str, int] = {}
        for t in tasks:
            self.todo[t.experiment] = self.todo.get(t.experiment, 0) + 1
        self.runs, self.log, self.t_start = runs, log, t_start
        self.bar = None
        if show_bar and tasks:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=len(tasks), desc="reproduce", unit="run", file=sys.stderr,
                            dynamic_ncols=True, smoothing=0.05)

    def done(self, t: RunTask, summary, err) -> None:
        if err is None:
            self.executed.append(summary)
        else:
            self.failed.append((t, err))
            # the first error in full; later ones (often the same cause) in one line
            detail = f":\n{err}" if len(self.failed) == 1 else f": {err.splitlines()[-1]}"
            self.log(f"[reproduce] {t.experiment} run {t.run} (seed {t.seed}) failed{detail}")
        self.todo[t.experiment] -= 1
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(f"{t.experiment} r{t.run}", refresh=False)
        elif self.todo[t.experiment] == 0:
            n_ok = self.runs - sum(1 for f, _ in self.failed if f.experiment == t.experiment)
            self.log(f"[reproduce] {t.experiment}: {n_ok}/{self.runs} runs done "
                     f"({time.perf_counter() - self.t_start:.1f} s)")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
