"""Argument checks shared across the package: one integer check, one message format.

:func:`check_int` validates a value passed from Python; :func:`int_arg` is the same check as an
``argparse`` ``type=`` for command-line text. Both say ``expected an integer >= <min>, found
<value>`` (or ``<= max`` / ``in [min, max]``), so the API and the CLI read alike.
"""

from __future__ import annotations

import argparse
import numbers
from collections.abc import Callable

import numpy as np

__all__ = ["check_int", "int_arg", "check_int_array", "check_bond_lists", "check_per_robot"]


def _expected(min: int | None, max: int | None) -> str:
    if min is not None and max is not None:
        return f"an integer in [{min}, {max}]"
    if min is not None:
        return f"an integer >= {min}"
    if max is not None:
        return f"an integer <= {max}"
    return "an integer"


def _in_range(v: int, min: int | None, max: int | None) -> bool:
    return (min is None or v >= min) and (max is None or v <= max)


def check_int(where: str, value, *, min: int | None = None, max: int | None = None,
              fix: str | None = None) -> int:
    """``int(value)`` if ``value`` is an integer (Python or numpy, not a bool) in
    ``[min, max]`` (each bound optional, inclusive); else one ``ValueError``:
    ``"<where>: expected an integer >= <min>, found <value!r>"`` (then ``"; fix: <fix>"``).
    """
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral)
            or not _in_range(value, min, max)):
        hint = f"; fix: {fix}" if fix else ""
        raise ValueError(f"{where}: expected {_expected(min, max)}, found {value!r}{hint}")
    return int(value)


def int_arg(min: int | None = None, max: int | None = None) -> Callable[[str], int]:
    """An ``argparse`` ``type=``: command-line text -> an integer in ``[min, max]``.

    argparse prefixes the message with the option, e.g. ``argument --steps: expected an integer
    >= 0, found '-3'``.
    """

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or not _in_range(v, min, max):
            raise argparse.ArgumentTypeError(f"expected {_expected(min, max)}, found {text!r}")
        return v

    parse.__name__ = "integer"  # argparse's "invalid <name> value" fallback names the type
    return parse


# ---- a swarm state's arrays: the one validator of bond lists (metrics, design targets) --------

def check_int_array(name: str, a, ndim: int, layout: str) -> np.ndarray:
    """``np.asarray(a)`` if it is an integer (or bool) array of ``ndim`` dimensions; else one
    ``ValueError`` naming ``layout`` (e.g. ``"(n, S, M)"``)."""
    arr = np.asarray(a)
    if arr.ndim != ndim:
        raise ValueError(
            f"{name}: expected a {ndim}-D integer array of shape {layout}, found shape "
            f"{arr.shape}; fix: pass the array in the layout of SwarmState "
            f"(swarm_chem_env/state.py): {layout}."
        )
    if arr.size and arr.dtype.kind not in "iub":
        raise ValueError(
            f"{name}: expected an integer array of shape {layout}, found dtype {arr.dtype}; "
            f"fix: pass integer ids/counts (e.g. arr.astype(np.int32))."
        )
    return arr


def check_bond_lists(bonds, bond_counts) -> tuple[np.ndarray, np.ndarray]:
    """``(bonds (n, S, M), bond_counts (n, S))`` checked: integer arrays of matching shapes,
    counts in [0, M], robot ids in [0, n) in the first ``bond_counts[i, k]`` entries of each
    list. Returned as arrays of their own dtype (the callers convert)."""
    b = check_int_array("bonds", bonds, 3, "(n, S, M)")
    c = check_int_array("bond_counts", bond_counts, 2, "(n, S)")
    n, s, m = b.shape
    if c.shape != (n, s):
        raise ValueError(
            f"bond_counts: expected shape (n, S) = ({n}, {s}) to match bonds {b.shape}, found "
            f"{c.shape}; fix: bond_counts[i, k] is the number of valid entries of bonds[i, k]."
        )
    if c.size and (c.min() < 0 or c.max() > m):
        i, k = np.argwhere((c < 0) | (c > m))[0]
        raise ValueError(
            f"bond_counts: expected values in [0, M = {m}], found bond_counts[{i}, {k}] = "
            f"{c[i, k]}; fix: a count cannot exceed the list width bonds.shape[2]."
        )
    valid = np.arange(m)[None, None, :] < c[:, :, None]
    ids = b[valid]
    if ids.size and (ids.min() < 0 or ids.max() >= n):
        i, k, y = np.argwhere(valid & ((b < 0) | (b >= n)))[0]
        raise ValueError(
            f"bonds: expected robot ids in [0, n = {n}) in the first bond_counts[i, k] entries "
            f"of bonds[i, k], found bonds[{i}, {k}, {y}] = {b[i, k, y]}; fix: keep the -1 "
            f"padding after the valid entries and make bond_counts match the lists."
        )
    return b, c


def check_per_robot(name: str, a, n: int, kind: str) -> np.ndarray:
    """A per-robot array ``(n,)``: ``kind="bool"`` (bool, or integers 0/1, returned as bool)
    or ``"int"`` (integers)."""
    arr = np.asarray(a)
    if arr.shape != (n,):
        raise ValueError(
            f"{name}: expected shape (n,) = ({n},) with one entry per robot (n from bonds), "
            f"found {arr.shape}; fix: pass a 1-D array indexed by robot id."
        )
    if kind == "bool":
        if arr.dtype.kind == "b" or (arr.dtype.kind in "iu" and np.all((arr == 0) | (arr == 1))):
            return arr.astype(np.bool_)
        raise ValueError(
            f"{name}: expected a boolean array (saturated flags), found dtype {arr.dtype}; "
            f"fix: pass state.bounded (bond_counts.sum(axis=1) == bound)."
        )
    return check_int_array(name, arr, 1, f"({n},)")
