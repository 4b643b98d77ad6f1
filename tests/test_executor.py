"""The one executor (swarm_chem_env.executor): every kind gives the same ordered results, the
failure modes stop or report, and bad arguments give one clear error."""

from __future__ import annotations

import operator
import os

import pytest

from swarm_chem_env.executor import KINDS, Executor, ExecutorError, JobFailed, ray_available
from swarm_chem_env.workers import SINGLE_THREAD_ENV

#: the jobs are stdlib functions, which every kind's workers import (a Ray worker cannot import
#: this test module)
scaled = operator.mul  # scaled(factor, x) = factor * x
divided = operator.truediv  # divided(6, 0) raises ZeroDivisionError


def fail_on_three(x: int) -> int:
    if x == 3:
        raise RuntimeError(f"job {x} fails")
    return x


def worker_env(_job) -> dict:
    return {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}


def _kinds():
    yield "inline"
    yield "process"
    yield pytest.param("ray", marks=[pytest.mark.heavy, pytest.mark.skipif(
        not ray_available(), reason="needs Ray: pip install 'swarm_chem_env[ray]'")])


@pytest.fixture
def executor(request, kind):
    """A 2-worker executor of ``kind``; for Ray the session's (its start is the slow part)."""
    if kind == "ray":
        yield request.getfixturevalue("ray_executor")
        return
    with Executor(kind, workers=2) as ex:
        yield ex


@pytest.mark.parametrize("kind", list(_kinds()))
def test_every_kind_gives_ordered_results_and_reports_each_job_once(kind, executor):
    seen = []
    ex = executor
    got = ex.map(scaled, range(7), shared=(3,), on_done=lambda i, r: seen.append((i, r)))
    assert got == [3 * x for x in range(7)]
    assert sorted(seen) == [(i, 3 * i) for i in range(7)]
    # a second map reuses the executor (the pool / the Ray it started)
    assert ex.map(scaled, [5], shared=(2,)) == [10]
    # errors="return": the failed job is a JobFailed, the others go on
    out = ex.map(divided, [1, 0, 2], shared=(6,), errors="return")
    assert out[0] == 6.0 and out[2] == 3.0
    assert isinstance(out[1], JobFailed) and out[1].index == 1
    assert "ZeroDivisionError" in out[1].message
    # errors="raise" (the default): the job's own exception type propagates
    with pytest.raises(ZeroDivisionError):
        ex.map(divided, [2, 0], shared=(6,))
    assert ex.map(scaled, [1], shared=(4,)) == [4]  # and the executor still works


@pytest.mark.parametrize("kind", ["inline", "process"])
def test_a_failed_job_raises_and_the_executor_recovers(kind):
    with Executor(kind, workers=2) as ex:
        with pytest.raises(RuntimeError, match="job 3 fails"):
            ex.map(fail_on_three, [1, 2, 3, 4])
        assert ex._pool is None  # a process pool was stopped, not left running
        assert ex.map(fail_on_three, [1, 2]) == [1, 2]  # a new pool


def test_an_exception_in_on_done_stops_the_pool():
    def boom(i, r):
        raise KeyError("stop")

    ex = Executor("process", workers=2)
    with pytest.raises(KeyError):
        ex.map(scaled, range(4), shared=(1,), on_done=boom)
    assert ex._pool is None
    ex.close()


def test_process_workers_are_single_threaded_and_the_parent_env_is_restored():
    before = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    with Executor("process", workers=2) as ex:
        envs = ex.map(worker_env, range(2))
        assert {k: os.environ.get(k) for k in SINGLE_THREAD_ENV} == before
    assert envs == [dict(SINGLE_THREAD_ENV)] * 2


def test_empty_jobs_start_nothing():
    ex = Executor("process", workers=2)
    assert ex.map(scaled, [], shared=(1,)) == []
    assert ex._pool is None


@pytest.mark.parametrize("kwargs, match", [
    ({"kind": "threads"}, r"kind: expected one of 'inline', 'process', 'ray', found 'threads'"),
    ({"kind": "process", "workers": 0}, r"workers: expected an int >= 1, found 0"),
    ({"kind": "process", "workers": 2.0}, r"workers: expected an int >= 1, found 2.0"),
    ({"kind": "process", "ray_address": "auto"}, r"ray_address needs kind='ray'"),
])
def test_bad_arguments_give_one_clear_error(kwargs, match):
    with pytest.raises(ExecutorError, match=match):
        Executor(**kwargs)


def test_bad_errors_mode():
    with pytest.raises(ExecutorError, match=r"errors: expected 'raise' or 'return', found 'x'"):
        Executor().map(scaled, [1], shared=(1,), errors="x")


def test_ray_missing_gives_the_install_hint(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ExecutorError, match=r"pip install 'swarm_chem_env\[ray\]'"):
        Executor("ray", workers=1)


def test_kinds_are_the_documented_ones():
    assert KINDS == ("inline", "process", "ray")
