"""Fresh-seed scoring of a bond-constraint setting: episodes from seeds no run trained or
searched on (:data:`swarm_chem_env.experiments.seeds.DESIGN_EVAL`), run as one compiled batch,
and their mean graded and exact scores with 95 % t-intervals.
"""

from __future__ import annotations

from collections.abc import Sequence

from .intervals import mean_ci
from .seeds import DESIGN_EVAL, SeedRange

__all__ = ["fresh_seed_episodes", "scores", "evaluate_setting", "setting_text"]


def fresh_seed_episodes(target: str, species: str, bound, orbitals, seeds: Sequence[int],
                        iterations: int) -> list[tuple]:
    """``[(seed, graded, exact, census)]`` of the setting on each seed, as one compiled batch
    (:func:`swarm_chem_env.design.swarm.run_episodes`)."""
    from ..design.swarm import design_swarm, run_episodes

    cfg = design_swarm(target, species)
    res = run_episodes(cfg, target, [(bound, orbitals, s) for s in seeds],
                       iterations=iterations)
    return [(r.seed, r.graded, r.exact, r.census) for r in res]


def scores(rows: Sequence[tuple], confidence: float = 0.95) -> dict:
    """Mean graded and exact scores of :func:`fresh_seed_episodes` rows with their t-interval
    half-widths: ``{"graded", "graded_ci95", "exact", "exact_ci95"}`` (the keys say 95 %, the
    default ``confidence``)."""
    if not rows:
        raise ValueError("scores: expected at least one episode row, found none")
    g, gh = mean_ci([r[1] for r in rows], confidence)
    x, xh = mean_ci([r[2] for r in rows], confidence)
    return {"graded": g, "graded_ci95": gh, "exact": x, "exact_ci95": xh}


def evaluate_setting(target: str, species: str, bound, orbitals, n: int, iterations: int,
                     reserved: SeedRange = DESIGN_EVAL) -> dict:
    """:func:`scores` of the setting on the first ``n`` seeds of ``reserved``, with the first
    episode's census (``"census"``)."""
    rows = fresh_seed_episodes(target, species, bound, orbitals, reserved.seeds(n), iterations)
    return {**scores(rows), "census": rows[0][3]}


def setting_text(bound, orbitals, symbols: Sequence[str]) -> str:
    """A setting as the result tables print it: ``H:1[H1 O1] O:2[H2 O0]`` (per species:
    bound[capacities]; :meth:`swarm_chem_env.Constraints.text`), ``-`` for none."""
    if bound is None:
        return "-"
    from ..physics.constraints import Constraints

    return Constraints(bound, orbitals).text(symbols)
