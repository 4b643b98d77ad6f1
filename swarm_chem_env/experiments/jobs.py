"""The worker map: a list of jobs through one function, in order, inline, on worker processes
or as Ray tasks (:class:`swarm_chem_env.executor.Executor`: spawned, single-threaded workers,
stopped at once when a job fails).

``fn`` must be importable by name (a module-level function of an installed module or of a
script run as ``__main__``, which spawned workers import again) and the jobs picklable.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from ..executor import KINDS, Executor

__all__ = ["map_jobs"]


def map_jobs(fn: Callable[[Any], Any], jobs: Iterable[Any], workers: int = 1,
             kind: str | None = None, ray_address: str | None = None) -> list:
    """``[fn(j) for j in jobs]``, results in the jobs' order. ``kind`` (one of
    :data:`swarm_chem_env.executor.KINDS`) defaults to ``"inline"`` for ``workers <= 1`` or a
    single job and to ``"process"`` (``min(workers, len(jobs))`` spawned processes) else."""
    jobs = list(jobs)
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise ValueError(f"map_jobs: expected an integer number of workers, found {workers!r}")
    if kind is not None and kind not in KINDS:
        raise ValueError(f"map_jobs: expected kind in {KINDS}, found {kind!r}")
    if kind is None:
        kind = "inline" if workers <= 1 or len(jobs) <= 1 else "process"
    if kind == "inline":
        return [fn(j) for j in jobs]
    n = max(1, min(workers, len(jobs)))
    with Executor(kind, n, ray_address=ray_address) as ex:
        return ex.map(fn, jobs)
