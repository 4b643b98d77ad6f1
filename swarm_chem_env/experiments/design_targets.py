"""The design benchmarks' targets, in one place (``benchmarks/design_benchmark.py`` and
``benchmarks/design_learners.py`` run them)."""

from __future__ import annotations

__all__ = ["TARGETS"]

#: (name, target, species, paper constraints (bound, orbitals) in the swarm's type order or
#: None)
TARGETS = [
    ("H2O", "H2O", "hydrogen=24,oxygen=12", ([1, 2], [[1, 1], [2, 0]])),
    ("CH4", "CH4", "hydrogen=24,carbon=6", ([1, 4], [[1, 1], [4, 0]])),
    ("ring:6", "ring:6", "oxygen=12,carbon=6", None),
    ("CO2 chain", "chain:3[CO2]", "oxygen=12,carbon=6", None),
    ("C2H8N2", "C2H8N2", "hydrogen=24,nitrogen=6,carbon=6",
     ([1, 3, 4], [[1, 1, 1], [2, 0, 1], [2, 1, 1]])),
    ("H2O+CH4 mixture", "H2O:0.375,CH4:0.625", "hydrogen=24,oxygen=4,carbon=4", None),
]
