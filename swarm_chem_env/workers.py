"""Worker processes, as every parallel runner here starts them (the paper protocol's sweep,
:mod:`swarm_chem_env.reproduce.runner`, and the design search, :mod:`swarm_chem_env.design.
search`): spawned, single-threaded, deaf to Ctrl-C (the parent stops them), and stopped at once
when a run fails.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import ProcessPoolExecutor

__all__ = ["SINGLE_THREAD_ENV", "available_cpus", "env_vars", "init_worker", "process_pool",
           "start_pool", "terminate_pool"]

#: the environment of a worker: one thread for numba and the BLAS libraries (the parallelism is
#: the processes')
SINGLE_THREAD_ENV = {
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


def available_cpus() -> int:
    """CPUs this process may use (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:
        return os.cpu_count() or 1


@contextlib.contextmanager
def env_vars(values: Mapping[str, str]) -> Iterator[None]:
    """Set environment variables for the duration (inherited by processes started meanwhile)."""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def init_worker() -> None:
    """In a worker, first: single-threaded, and Ctrl-C ignored (the parent handles it and stops
    the workers; a worker must not die half-way first)."""
    os.environ.update(SINGLE_THREAD_ENV)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def process_pool(workers: int, initializer: Callable[..., None] = init_worker,
                 initargs: tuple = ()) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``workers`` spawned processes, :data:`SINGLE_THREAD_ENV` set while it lives
    (the processes start at the first submit and inherit it); ``initializer`` must call
    :func:`init_worker`. On an exception the pool is stopped at once
    (:func:`terminate_pool`), else shut down after its work."""
    with env_vars(SINGLE_THREAD_ENV):
        ex = start_pool(workers, initializer, initargs)
        try:
            yield ex
        except BaseException:
            terminate_pool(ex)
            raise
        ex.shutdown(wait=True)


def start_pool(workers: int, initializer: Callable[..., None] = init_worker,
               initargs: tuple = ()) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes (not started yet: they start at the submits,
    which must run under ``env_vars(SINGLE_THREAD_ENV)``); ``initializer`` must call
    :func:`init_worker`. The caller shuts it down, or stops it with :func:`terminate_pool`."""
    ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=initializer,
                               initargs=initargs)


def terminate_pool(ex: ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel what is queued, terminate and join its processes."""
    procs = list(getattr(ex, "_processes", {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=5)
