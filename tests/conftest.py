"""Shared fixtures: where the authors' reference configs live (``../shared``), small swarms."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REFERENCE = SHARED / "reference-configs"


def pytest_configure(config):
    """Compile the main kernels once, in the controlling process, before pytest-xdist starts its
    workers: on a fresh clone every worker (and every CLI subprocess) would otherwise compile
    them at the same time; afterwards they all load numba's on-disk cache."""
    if hasattr(config, "workerinput") or config.getoption("collectonly", False):
        return
    import numpy as np

    from swarm_chem_env import Simulator, SwarmBatch
    from swarm_chem_env.design.swarm import design_swarm, run_episodes

    for preset in ("water", "bridge", "bridge-real"):
        Simulator(preset, seed=1).run(2)
    sim = Simulator("water", seed=1)
    sim.controller_velocities()
    sim.step(np.zeros((sim.n, 2)))
    SwarmBatch("water", [1, 2]).advance(2)
    run_episodes(design_swarm("H2O"), "H2O", [((1, 2), ((0, 1), (2, 0)), 1)], iterations=2)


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
