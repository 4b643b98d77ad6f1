"""Shared fixtures: where the authors' reference configs live (``../shared``), small swarms."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
REFERENCE = SHARED / "reference-configs"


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
