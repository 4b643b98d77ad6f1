"""Reproduce the paper's simulated experiments (Sec. IV-A, Figs. 3 and 4) at scale.

``swarm-chem reproduce`` runs R seeded swarms of T iterations per experiment (run r uses seed
S + r), in a local process pool or on Ray, storing each finished run atomically so a sweep can be
interrupted and resumed; ``swarm-chem summarize DIR`` rebuilds the table (last-iteration mean ±
99 % t half-width, next to the paper's numbers) and the figures from the stored runs.

Two-anchor swarms (``bridge``, ``bridge-real``, ``bridge-numerical``; paper Sec. IV-C) get the
bridge report of :mod:`.bridge` instead of the paper's table: the fraction of runs connected and
the time to connect, and for each anchor move the fraction reconnected and the time to
reconnect; their default run length is their anchor schedule's last move + 100 s.

Modules: :mod:`.stats` (``mean_ci``), :mod:`.store` (run files, manifest), :mod:`.runner`
(``execute_run``, ``run_sweep``), :mod:`.report` (tables, figures, ``PAPER_VALUES``),
:mod:`.bridge` (the bridge report) and :mod:`.cli` (``add_parsers``).
"""

from .report import PAPER_VALUES, Report, summarize
from .runner import execute_run, run_sweep
from .stats import mean_ci
from .store import ReproduceError, load_experiment

__all__ = [
    "PAPER_VALUES",
    "Report",
    "ReproduceError",
    "execute_run",
    "load_experiment",
    "mean_ci",
    "run_sweep",
    "summarize",
]
