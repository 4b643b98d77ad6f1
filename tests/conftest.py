"""Shared fixtures: where the authors' reference configs live (``../shared``), small swarms."""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import runpy
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REFERENCE = SHARED / "reference-configs"

# Bytecode is cached (``__pycache__``, git-ignored) even where the environment turns it off
# (PYTHONDONTWRITEBYTECODE=1 on some CI machines): otherwise every test worker re-rewrites the
# test modules' assertions and every process it starts (the process pools, Ray's workers, the
# CLI subprocesses) recompiles the package from source, ~10 s per worker per run.
sys.dont_write_bytecode = False
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)

# One BLAS / OpenMP thread per test process (set before numpy and torch are imported, which read
# these then): pytest-xdist already runs one worker per core, and two-thread BLAS and torch
# pools in each worker only contend for the same cores (measured on 2 cores: 180.6 s -> 163.4 s
# of test time for `make test`). The processes tests start inherit it. An explicit setting wins.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


_WARM_UP = (  # two halves of the compiled step's call tree, compiled side by side
    # the sampler alone, on rows of the types the fused step passes it
    "import numpy as np; from swarm_chem_env import Simulator; "
    "from swarm_chem_env.physics.sampler import gibbs_velocities, sampler_tables; "
    "s = Simulator('water', seed=1); "
    "gibbs_velocities(np.zeros((s.n, s.obs_layout(0).size), np.float32), s._ids, s.state.step, "
    "np.uint64(s.state.seed), sampler_tables(s.config, s.tables, s.arena.params))",
    # sensing, bond partition, move, metrics; then the fused step (the sampler from the cache)
    "import numpy as np; from swarm_chem_env import Simulator; s = Simulator('water', seed=1); "
    "s.step(np.zeros((s.n, 2))); Simulator('water', seed=1).run(2)",
    # the batched paths: design episodes (SwarmBatch) and the MARL batch env
    "import numpy as np; from swarm_chem_env.design.swarm import design_swarm, run_episodes; "
    "run_episodes(design_swarm('H2O'), 'H2O', [((1, 2), ((0, 1), (2, 0)), 3)], iterations=20, "
    "early_stop=10); from swarm_chem_env.marl.batch import SwarmBatchEnv; "
    "e = SwarmBatchEnv('water-mini', 2); e.reset(); e.step(np.zeros((2, e.n_agents, 2)))",
)

#: the test modules collected once (only where their rewritten assertions are not cached yet,
#: as on a fresh clone), so that the workers load them instead of each rewriting them
_COLLECT = ("import sys, pytest; sys.exit(pytest.main(['--collect-only', '-q', '-p', "
            "'no:xdist', '-p', 'no:cacheprovider', 'tests']) not in (0, 5))")


def _rewrites_cached() -> bool:
    cache = REPO / "tests" / "__pycache__"
    return all(any(cache.glob(f"{t.stem}.*-pytest-*.pyc"))
               for t in (REPO / "tests").glob("test_*.py"))


def pytest_configure(config):
    """Compile the main kernels into numba's on-disk cache before pytest-xdist starts its
    workers: on a fresh clone every worker and every CLI subprocess would otherwise compile
    them at the same time. Two processes compile the two halves of the step's call tree side by
    side (the sampler; the sensing, bond partition and move, then the fused step, which loads
    the sampler from the cache), one the batched paths (design episodes, the MARL batch env),
    and one collects the tests once where their rewritten
    assertions are not cached yet; with warm caches this takes a second."""
    if hasattr(config, "workerinput") or config.getoption("collectonly", False):
        return
    import subprocess
    import sys

    codes = _WARM_UP if _rewrites_cached() else (*_WARM_UP, _COLLECT)
    procs = [subprocess.Popen([sys.executable, "-c", code], cwd=REPO,
                              stdout=subprocess.DEVNULL) for code in codes]
    for p in procs:
        p.wait()


def pytest_collection_modifyitems(config, items):
    """Tests marked ``heavy`` first: with pytest-xdist (``make test`` runs ``-n auto``) the long
    ones then start at once instead of leaving one worker busy at the end."""
    items.sort(key=lambda item: item.get_closest_marker("heavy") is None)


@pytest.fixture(scope="session")
def ray_executor():
    """One Ray per test worker, started by an :class:`~swarm_chem_env.executor.Executor`
    (``kind="ray"``, 2 CPUs) and shared by the Ray tests: each start costs 5-10 s and its
    worker processes' imports. The executor test maps on it; the search and sweep tests ask for
    it so that their own executors find Ray running and use it (an executor stops only the Ray
    it started). Stopped, by the executor, when the session ends."""
    pytest.importorskip("ray")
    from swarm_chem_env.executor import Executor

    with Executor("ray", workers=2) as ex:
        ex.map(abs, [-1])  # starts Ray
        yield ex


@pytest.fixture
def reference_dir() -> Path:
    if not (REFERENCE / "water.yaml").is_file():
        pytest.skip(f"the authors' YAML files are not here ({REFERENCE}); they ship in the "
                    "project's ../shared directory, absent from a user's clone")
    return REFERENCE


@dataclass
class ScriptRun:
    """What :func:`run_script` returns: the fields of ``subprocess.CompletedProcess`` tests read."""

    args: list
    returncode: int
    stdout: str
    stderr: str


def run_script(script, *args, module: bool = False, cwd: Path = REPO) -> ScriptRun:
    """``python SCRIPT ARGS`` (``python -m MODULE ARGS`` with ``module=True``: its
    ``main(argv)``) run in this test process as ``__main__``, from ``cwd`` (default the
    repository root; a relative SCRIPT is found there), its output captured: the same code path
    as a new interpreter, without paying its start (torch, TorchRL and SB3 imports, the compiled
    kernels' loading) once per script. Exit codes as the interpreter's: ``SystemExit(n)`` gives
    n, an uncaught exception 1 with its traceback on stderr. Scripts whose figures depend on
    the process (thread counts, timings) keep running in their own process."""
    out, err = io.StringIO(), io.StringIO()
    argv, cwd, code = sys.argv, os.getcwd(), 0
    sys.argv = [str(script), *map(str, args)]
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                if module:  # its `if __name__ == "__main__": raise SystemExit(main())`
                    raise SystemExit(importlib.import_module(str(script)).main(list(sys.argv[1:])))
                else:
                    runpy.run_path(str(Path(cwd) / script), run_name="__main__")
            except SystemExit as exc:
                if isinstance(exc.code, str):
                    print(exc.code, file=sys.stderr)
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
            except Exception:  # noqa: BLE001 - reported as the interpreter would, exit code 1
                traceback.print_exc()
                code = 1
    finally:
        sys.argv = argv
        os.chdir(cwd)
    return ScriptRun([str(script), *map(str, args)], code, out.getvalue(), err.getvalue())
