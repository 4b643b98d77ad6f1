"""The speed measurements several benchmarks share: a timed run of simulator steps and the
design episode rate (``benchmarks/bench_step.py``, ``bench_design.py`` and
``bench_before_after.py``)."""

from __future__ import annotations

import time

__all__ = ["timed", "episode_rate", "WATER"]

#: the water class the episode rate also times alone (bound, orbitals; H, O)
WATER = ((1, 2), ((0, 1), (2, 0)))


def timed(sim, steps: int) -> float:
    """Seconds ``sim`` takes for ``steps`` calls of ``sim.step()``."""
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return time.perf_counter() - t0


def episode_rate(species: str, iterations: int, n_classes: int, max_bond: int) -> dict:
    """Episodes/s in this (single-threaded) process over a seeded sample of classes."""
    import numpy as np

    from ..design.canonical import enumerate_classes
    from ..design.swarm import design_swarm, run_episode

    cfg = design_swarm("H2O", species, max_bond=max_bond)
    counts = [s.count for s in cfg.species]
    classes = enumerate_classes(cfg.n_species, max_bond, counts)
    rng = np.random.default_rng(0)
    pick = [classes[i] for i in rng.choice(len(classes), min(n_classes, len(classes)),
                                           replace=False)]
    run_episode(cfg, "H2O", *WATER, seed=0, iterations=5)  # load the compiled kernels
    t0 = time.perf_counter()
    for b, o in pick:
        run_episode(cfg, "H2O", b, o, seed=0, iterations=iterations)
    dt = time.perf_counter() - t0
    reps = max(2, n_classes // 4)
    t1 = time.perf_counter()
    for s in range(reps):
        run_episode(cfg, "H2O", *WATER, seed=s, iterations=iterations)
    dw = time.perf_counter() - t1
    return {"episodes_per_s_per_core": len(pick) / dt,
            "ms_per_iteration": 1e3 * dt / (len(pick) * iterations),
            "water_class_episodes_per_s": reps / dw,
            "sampled_classes": len(pick), "iterations": iterations}
