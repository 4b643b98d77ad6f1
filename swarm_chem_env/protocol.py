"""The paper's simulation protocol (Rezeck & Chaimowicz, Sec. IV-A, "Diversity of patterns"),
defined once: 100 seeded runs of 20000 iterations for each of four experiments.

Used as the defaults of ``swarm-chem simulate --steps``, ``swarm-chem reproduce --runs/--steps``,
the env's ``max_cycles`` and the report's comparison with the paper. Plain constants, no imports,
so any module (core, env, reproduce) may import it.
"""

__all__ = ["PAPER_EXPERIMENTS", "PAPER_RUNS", "PAPER_ITERATIONS", "DEFAULT_SEED"]

PAPER_EXPERIMENTS = ("water", "methane", "polyamines", "oxocarbon")
PAPER_RUNS = 100  # runs per experiment
PAPER_ITERATIONS = 20000  # iterations per run: the paper's horizon
DEFAULT_SEED = 1  # base seed of a sweep: run r uses seed DEFAULT_SEED + r
