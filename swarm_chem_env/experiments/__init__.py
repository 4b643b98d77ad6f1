"""The evaluation method the results stand on, as one module: the reserved evaluation seeds
(:mod:`.seeds`), fresh-seed scoring of a design (:mod:`.scoring`), intervals (t,
Clopper–Pearson, IQM with a stratified bootstrap: :mod:`.intervals`), the worker map
(:mod:`.jobs`), job caches keyed by their content with repo-relative paths (:mod:`.cache`),
table writers (:mod:`.tables`) and learning-curve figures (:mod:`.curves`); with what several
benchmarks share: the design targets (:mod:`.design_targets`), the bridge runs (:mod:`.bridge`)
and the speed measurements (:mod:`.timing`).

Above the simulator: nothing in :mod:`swarm_chem_env.physics` (or the simulator) imports it.
"""

from __future__ import annotations

from .cache import REPO, StaleCacheError, cached, portable, read_cached, resolve
from .curves import curve_figure, on_grid, plot_runs, summary
from .intervals import (
    Interval,
    bootstrap_iqm,
    clopper_pearson,
    iqm,
    mean_ci,
    stratified_bootstrap,
    t_interval,
)
from .jobs import map_jobs
from .scoring import evaluate_setting, fresh_seed_episodes, scores, setting_text
from .seeds import (
    DESIGN_EVAL,
    EVAL_SEED0,
    MARL_EVAL,
    TRAIN_SEED_BASE,
    SeedOverlapError,
    SeedRange,
    check_disjoint,
    eval_seeds,
)
from .tables import (
    Column,
    fmt_ci,
    fmt_range,
    markdown_table,
    write_csv,
    write_markdown,
    write_table,
)

__all__ = [
    "REPO", "StaleCacheError", "cached", "portable", "read_cached", "resolve", "curve_figure",
    "on_grid", "plot_runs", "summary", "Interval", "bootstrap_iqm", "clopper_pearson", "iqm",
    "mean_ci", "stratified_bootstrap", "t_interval", "map_jobs", "evaluate_setting",
    "fresh_seed_episodes", "scores", "setting_text", "DESIGN_EVAL", "EVAL_SEED0", "MARL_EVAL",
    "TRAIN_SEED_BASE", "SeedOverlapError", "SeedRange", "check_disjoint", "eval_seeds", "Column",
    "fmt_ci", "fmt_range", "markdown_table", "write_csv", "write_markdown", "write_table",
]
