"""One way to run many independent jobs: in this process, on a pool of worker processes, or
as Ray tasks.

Every parallel runner of the package goes through :class:`Executor` (the design search's
episode batches, the paper protocol's sweep, the experiments' worker map)::

    from swarm_chem_env.executor import Executor

    with Executor("process", workers=4) as ex:
        cubes = ex.map(pow, [3, 3], shared=(2,))             # [pow(2, 3), pow(2, 3)] = [8, 8]
        results = ex.map(run_batch, batches, shared=(config,), on_done=progress)

``ex.map(fn, jobs, shared=(a, b))`` calls ``fn(a, b, job)`` for every job and returns the
results **in job order**, whatever order they finish in; ``on_done(i, result)`` (optional) is
called in this process as each job finishes (completion order; jobs that finish together in
job order). ``shared`` holds the arguments every job takes (a swarm's config, say): a Ray
executor puts them into the object store once per :meth:`Executor.map`, a process pool pickles
them with each job.

The kinds:

- ``"inline"``: every job in this process, one after the other (debugging, tests, notebooks;
  ``workers`` is ignored).
- ``"process"``: ``workers`` spawned processes (:func:`swarm_chem_env.workers.start_pool`, as
  :func:`~swarm_chem_env.workers.process_pool` starts them): single-threaded
  (:data:`~swarm_chem_env.workers.SINGLE_THREAD_ENV`), deaf to Ctrl-C (the parent stops them),
  started at the first :meth:`~Executor.map` and kept until :meth:`~Executor.close` (or the end
  of the ``with`` block). ``fn``, the jobs and ``shared`` must pickle (module-level functions).
- ``"ray"``: Ray tasks of one CPU each, on ``ray.init(address=ray_address)`` or a local
  ``ray.init(num_cpus=workers)`` (started here unless Ray is already initialised, and then shut
  down by :meth:`~Executor.close`); each task runs with :data:`SINGLE_THREAD_ENV`, no retries.

Failures: with ``errors="raise"`` (the default) the first job that raises stops the map: the
pool's processes are terminated (``"process"``), the pending tasks cancelled (``"ray"``) and the
exception propagates; a Ctrl-C or any exception in ``on_done`` does the same. With
``errors="return"`` a failed job's result is a :class:`JobFailed` (its formatted traceback) and
the other jobs go on. A failed process pool is not reused: the next map starts a new one.
"""

from __future__ import annotations

import contextlib
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from typing import Any

from .workers import SINGLE_THREAD_ENV, env_vars, start_pool, terminate_pool

__all__ = ["KINDS", "Executor", "ExecutorError", "JobFailed", "RAY_HINT", "ray_available"]

#: the executor kinds
KINDS = ("inline", "process", "ray")

#: how to get Ray
RAY_HINT = "pip install 'swarm_chem_env[ray]'"


class ExecutorError(ValueError):
    """A bad :class:`Executor` argument, or a kind whose dependency is missing."""


@dataclass(frozen=True)
class JobFailed:
    """The result of a job that raised, under ``errors="return"``."""

    index: int  # the job's position in the map's jobs
    message: str  # its formatted traceback (Ray's error text for a Ray task)


def ray_available() -> bool:
    """Whether Ray can be imported."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _call(fn: Callable[..., Any], *args: Any) -> Any:
    """A Ray task: ``fn(*args)`` (any callable, builtins included, travels as an argument)."""
    return fn(*args)


def _format_exc(exc: BaseException) -> str:
    return "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)).rstrip()


class Executor:
    """Runs jobs inline, on a process pool or as Ray tasks; see the module docstring.

    ``kind``: one of :data:`KINDS`. ``workers``: the processes of a pool, or the CPUs of a local
    Ray (>= 1; ignored inline). ``ray_address``: an existing Ray cluster (``kind="ray"`` only).
    Use it as a context manager, or call :meth:`close`.
    """

    def __init__(self, kind: str = "inline", workers: int = 1, *,
                 ray_address: str | None = None):
        if kind not in KINDS:
            raise ExecutorError(f"kind: expected one of {', '.join(map(repr, KINDS))}, "
                                f"found {kind!r}")
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ExecutorError(f"workers: expected an int >= 1, found {workers!r}")
        if ray_address is not None and kind != "ray":
            raise ExecutorError(f"ray_address needs kind='ray', found kind={kind!r}")
        if kind == "ray" and not ray_available():
            raise ExecutorError(f"kind='ray' needs Ray, which is not installed: {RAY_HINT}")
        self.kind, self.workers, self.ray_address = kind, workers, ray_address
        self._pool = None
        self._ray_started = False
        self._remote = None

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self._abort()
        self.close()

    def __repr__(self) -> str:
        return f"Executor(kind={self.kind!r}, workers={self.workers})"

    def close(self) -> None:
        """Shut the pool down after its work / shut down the Ray this executor started."""
        if self._pool is not None:
            pool, self._pool = self._pool, None
            pool.shutdown(wait=True)
        if self._ray_started:
            import ray

            ray.shutdown()
            self._ray_started = False
            self._remote = None

    def map(self, fn: Callable[..., Any], jobs: Iterable[Any], *, shared: Sequence[Any] = (),
            on_done: Callable[[int, Any], None] | None = None,
            errors: str = "raise") -> list[Any]:
        """``[fn(*shared, job) for job in jobs]``, run by this executor's kind; see the module
        docstring for ``on_done`` and ``errors``."""
        if errors not in ("raise", "return"):
            raise ExecutorError(f"errors: expected 'raise' or 'return', found {errors!r}")
        jobs = list(jobs)
        out: list[Any] = [None] * len(jobs)

        def done(i: int, result: Any) -> None:
            out[i] = result
            if on_done is not None:
                on_done(i, result)

        if not jobs:
            return out
        run = {"inline": self._map_inline, "process": self._map_pool, "ray": self._map_ray}
        run[self.kind](fn, jobs, tuple(shared), done, errors == "return")
        return out

    # -- the kinds ---------------------------------------------------------------------------

    @staticmethod
    def _map_inline(fn, jobs, shared, done, keep_going) -> None:
        for i, job in enumerate(jobs):
            try:
                result = fn(*shared, job)
            except Exception as exc:  # noqa: BLE001 - a failed job, like a worker's
                if not keep_going:
                    raise
                result = JobFailed(i, _format_exc(exc))
            done(i, result)

    def _map_pool(self, fn, jobs, shared, done, keep_going) -> None:
        if self._pool is None:
            self._pool = start_pool(self.workers)
        try:
            with env_vars(SINGLE_THREAD_ENV):  # the processes start at the submits
                pending: dict[Future, int] = {self._pool.submit(fn, *shared, job): i
                                              for i, job in enumerate(jobs)}
            while pending:
                finished, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for fut in sorted(finished, key=pending.__getitem__):
                    i = pending.pop(fut)
                    exc = fut.exception()
                    if exc is None:
                        done(i, fut.result())
                    elif keep_going:
                        done(i, JobFailed(i, _format_exc(exc)))
                    else:
                        raise exc
        except BaseException:
            self._abort()
            raise

    def _map_ray(self, fn, jobs, shared, done, keep_going) -> None:
        import ray

        runtime_env = {"env_vars": dict(SINGLE_THREAD_ENV)}
        self._init_ray(runtime_env)
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1, max_retries=0)(_call)
        refs = [ray.put(a) for a in (fn, *shared)]
        pending = {self._remote.options(runtime_env=runtime_env).remote(*refs, job): i
                   for i, job in enumerate(jobs)}
        try:
            while pending:
                finished, _ = ray.wait(list(pending), num_returns=1)
                for ref in finished:
                    i = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        if not keep_going:
                            raise
                        result = JobFailed(i, str(exc))
                    done(i, result)
        except BaseException:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise

    def _init_ray(self, runtime_env: dict[str, Any]) -> None:
        import ray

        if ray.is_initialized():
            return
        kwargs: dict[str, Any] = {"runtime_env": runtime_env, "include_dashboard": False,
                                  "logging_level": "WARNING"}
        if self.ray_address:
            kwargs["address"] = self.ray_address
        else:
            kwargs["num_cpus"] = self.workers
        ray.init(**kwargs)
        self._ray_started = True

    def _abort(self) -> None:
        """Stop a process pool now (its processes terminated); the next map starts a new one."""
        if self._pool is not None:
            pool, self._pool = self._pool, None
            terminate_pool(pool)
