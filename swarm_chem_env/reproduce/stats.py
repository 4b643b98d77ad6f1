"""Across-run statistics as the paper reports them.

The paper (Sec. IV-A, Fig. 4) plots, for every iteration, the mean over 100 runs with a shaded
99 % confidence interval, and quotes last-iteration values such as "59.96 ± 0.09". Those are the
mean ± the *half-width* of the two-sided Student-t interval (reference-model §4), not a standard
deviation:

    half_width = t.ppf((1 + confidence) / 2, n - 1) * s / sqrt(n),   s = std(x, ddof=1)

For the paper's 99 % level that is ``t.ppf(0.995, n - 1) * s / sqrt(n)``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["mean_ci"]


def mean_ci(x, confidence: float = 0.99, axis: int = 0):
    """Mean and half-width of the two-sided Student-t confidence interval along ``axis``.

    ``x`` is a 1-D sample (returns two floats) or an array such as ``(runs, iterations)``, which
    with ``axis=0`` gives one mean and one half-width per iteration (the figure bands). With a
    single observation (n = 1) the half-width is ``nan``; with zero-variance data it is 0.
    """
    if not (isinstance(confidence, (int, float)) and 0.0 < float(confidence) < 1.0):
        raise ValueError(
            f"mean_ci: expected a confidence level strictly between 0 and 1, found {confidence!r};"
            " pass e.g. 0.99 for the paper's 99 % interval"
        )
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:
        raise ValueError("mean_ci: expected an array of observations, found a scalar")
    n = a.shape[axis]
    if n == 0:
        raise ValueError(f"mean_ci: expected at least one observation along axis {axis}, found 0")
    mean = a.mean(axis=axis)
    if n < 2:
        half = np.full_like(mean, np.nan)
    else:
        from scipy.stats import t

        s = a.std(axis=axis, ddof=1)
        half = t.ppf(0.5 + float(confidence) / 2.0, n - 1) * s / math.sqrt(n)
    if np.ndim(mean) == 0:
        return float(mean), float(half)
    return mean, half
