"""The worker map: a list of jobs through one function, in order, inline or on worker
processes (:func:`swarm_chem_env.workers.process_pool`: spawned, single-threaded, stopped at
once when a job fails).

``fn`` must be importable by name (a module-level function of an installed module or of a
script run as ``__main__``, which spawned workers import again) and the jobs picklable.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

__all__ = ["map_jobs"]


def map_jobs(fn: Callable[[Any], Any], jobs: Iterable[Any], workers: int = 1) -> list:
    """``[fn(j) for j in jobs]``, inline for ``workers <= 1`` or a single job, else on
    ``min(workers, len(jobs))`` spawned worker processes; results in the jobs' order."""
    jobs = list(jobs)
    if not (isinstance(workers, int) and not isinstance(workers, bool)):
        raise ValueError(f"map_jobs: expected an integer number of workers, found {workers!r}")
    if workers <= 1 or len(jobs) <= 1:
        return [fn(j) for j in jobs]
    return _pool_map(fn, jobs, min(workers, len(jobs)))


def _pool_map(fn, jobs: list, workers: int) -> list:
    from ..workers import process_pool

    with process_pool(workers) as ex:
        return list(ex.map(fn, jobs))
