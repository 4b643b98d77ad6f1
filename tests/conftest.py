"""Shared fixtures: where the authors' reference configs live (``../shared``), small swarms."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REFERENCE = SHARED / "reference-configs"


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
)


def pytest_configure(config):
    """Compile the main kernels into numba's on-disk cache before pytest-xdist starts its
    workers: on a fresh clone every worker and every CLI subprocess would otherwise compile
    them at the same time. Two processes compile the two halves of the step's call tree side by
    side (the sampler; the sensing, bond partition and move, then the fused step, which loads
    the sampler from the cache); with a warm cache this takes a second."""
    if hasattr(config, "workerinput") or config.getoption("collectonly", False):
        return
    import subprocess
    import sys

    procs = [subprocess.Popen([sys.executable, "-c", code], cwd=REPO) for code in _WARM_UP]
    for p in procs:
        p.wait()


def pytest_collection_modifyitems(config, items):
    """Tests marked ``heavy`` first: with pytest-xdist (``make test`` runs ``-n auto``) the long
    ones then start at once instead of leaving one worker busy at the end."""
    items.sort(key=lambda item: item.get_closest_marker("heavy") is None)


@pytest.fixture
def reference_dir() -> Path:
    if not (REFERENCE / "water.yaml").is_file():
        pytest.skip(f"the authors' YAML files are not here ({REFERENCE}); they ship in the "
                    "project's ../shared directory, absent from a user's clone")
    return REFERENCE
