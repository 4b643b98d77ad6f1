"""Intervals: the Student-t interval of a mean, the Clopper–Pearson interval of a rate, and the
interquartile mean (IQM) with a stratified-bootstrap interval (Agarwal et al. 2021, "Deep RL at
the edge of the statistical precipice", as the ``rliable`` package computes it).

Every function checks its input first and raises one :class:`ValueError` (expected / found /
fix) before any arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..reproduce.stats import mean_ci

__all__ = ["Interval", "mean_ci", "t_interval", "clopper_pearson", "iqm", "bootstrap_iqm",
           "stratified_bootstrap", "bootstrap_distribution"]


@dataclass(frozen=True)
class Interval:
    """A point estimate with its two-sided interval ``[low, high]`` at ``confidence``."""

    point: float
    low: float
    high: float
    confidence: float

    @property
    def half_width(self) -> float:
        """Half the interval's width (the "± h" of a symmetric interval)."""
        return (self.high - self.low) / 2.0

    def as_dict(self, prefix: str = "") -> dict:
        return {f"{prefix}point": self.point, f"{prefix}low": self.low,
                f"{prefix}high": self.high}


def _check_confidence(confidence, who: str) -> float:
    if not (isinstance(confidence, (int, float)) and 0.0 < float(confidence) < 1.0):
        raise ValueError(f"{who}: expected a confidence level strictly between 0 and 1, found "
                         f"{confidence!r}; fix: pass e.g. 0.95")
    return float(confidence)


def t_interval(x, confidence: float = 0.95) -> Interval:
    """The mean of the 1-D sample ``x`` with its two-sided Student-t interval
    (:func:`swarm_chem_env.reproduce.stats.mean_ci`); one observation gives ``nan`` bounds."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"t_interval: expected a 1-D sample, found shape {a.shape}; fix: "
                         "flatten it or use mean_ci(x, axis=...)")
    m, h = mean_ci(a, confidence)
    return Interval(m, m - h, m + h, float(confidence))


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> Interval:
    """The rate ``k / n`` with its exact (Clopper–Pearson) two-sided interval: the ``p`` where
    ``P(X >= k | p)`` and ``P(X <= k | p)`` are ``α/2`` (0 for ``k = 0``, 1 for ``k = n``), as
    ``scipy.stats.binomtest(k, n).proportion_ci(method="exact")`` finds them."""
    c = _check_confidence(confidence, "clopper_pearson")
    ok = all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (k, n))
    if not (ok and 0 <= k <= n and n >= 1):
        raise ValueError(f"clopper_pearson: expected integer counts 0 <= k <= n, n >= 1, found "
                         f"k={k!r}, n={n!r}; fix: pass the successes and the trials")
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(c, method="exact")
    low, high = float(ci.low), float(ci.high)
    return Interval(k / n, low, high, c)


def iqm(scores) -> float:
    """The interquartile mean of all of ``scores``: the mean of what is left after
    ``int(0.25 · n)`` values are cut off at each end (``scipy.stats.trim_mean(x, 0.25)``, as
    rliable's ``aggregate_iqm``)."""
    a = np.asarray(scores, dtype=np.float64).ravel()
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"iqm: expected finite scores, found {a.size} values"
                         f"{'' if a.size == 0 else ' with nan or inf'}; fix: drop the failed runs")
    from scipy.stats import trim_mean

    return float(trim_mean(a, 0.25, axis=None))


def _as_runs_by_strata(scores, who: str) -> np.ndarray:
    a = np.asarray(scores, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] < 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"{who}: expected finite scores of shape (runs,) or (runs, strata), "
                         f"found shape {np.shape(scores)}; fix: one row per training seed")
    return a


def _iqm_rows(x: np.ndarray) -> np.ndarray:
    """:func:`iqm` of every row of ``x`` (``(reps, m)``) at once."""
    m = x.shape[1]
    cut = int(0.25 * m)
    return np.sort(x, axis=1)[:, cut:m - cut].mean(axis=1)


def bootstrap_distribution(scores, statistic=iqm, reps: int = 2000, seed: int = 0) -> np.ndarray:
    """The ``reps`` values of ``statistic`` over stratified bootstrap resamples of ``scores``
    (``(runs, strata)``; see :func:`stratified_bootstrap`)."""
    a = _as_runs_by_strata(scores, "stratified_bootstrap")
    if not (isinstance(reps, int) and not isinstance(reps, bool) and reps >= 1):
        raise ValueError(f"stratified_bootstrap: expected reps >= 1, found {reps!r}")
    rng = np.random.default_rng(seed)
    n, s = a.shape
    rows = rng.integers(0, n, size=(reps, n, s))
    samples = a[rows, np.arange(s)]  # (reps, n, s): each column draws its own rows
    if statistic is iqm:
        return _iqm_rows(samples.reshape(reps, n * s))
    return np.array([statistic(x) for x in samples])


def stratified_bootstrap(scores, statistic=iqm, confidence: float = 0.95, reps: int = 2000,
                         seed: int = 0) -> Interval:
    """``statistic(scores)`` with a percentile interval from ``reps`` stratified bootstrap
    resamples: in each resample, every column (stratum) draws its rows with replacement,
    independently of the other columns (rliable's ``StratifiedBootstrap``).

    ``scores`` is ``(runs, strata)``; rows are the independent training runs. rliable's strata
    are tasks. For several training seeds × several evaluation episodes on one task, pass
    ``(seeds, episodes)`` with episode k starting from the same fresh seed for every training
    seed: each episode is a stratum, and the bootstrap resamples which training seed scored it.
    A 1-D ``scores`` is one stratum (a plain bootstrap over runs).
    """
    c = _check_confidence(confidence, "stratified_bootstrap")
    a = _as_runs_by_strata(scores, "stratified_bootstrap")
    stats = bootstrap_distribution(a, statistic, reps, seed)
    lo, hi = np.percentile(stats, [50 * (1 - c), 50 * (1 + c)])
    return Interval(float(statistic(a)), float(lo), float(hi), c)


def bootstrap_iqm(scores, confidence: float = 0.95, reps: int = 2000,
                  seed: int = 0) -> Interval:
    """The IQM of ``scores`` (``(runs, strata)``, see :func:`stratified_bootstrap`) with its
    stratified-bootstrap percentile interval."""
    return stratified_bootstrap(scores, iqm, confidence, reps, seed)


