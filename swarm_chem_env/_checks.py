"""Argument checks shared across the package: one integer check, one message format.

:func:`check_int` validates a value passed from Python; :func:`int_arg` is the same check as an
``argparse`` ``type=`` for command-line text. Both say ``expected an integer >= <min>, found
<value>`` (or ``<= max`` / ``in [min, max]``), so the API and the CLI read alike.
"""

from __future__ import annotations

import argparse
import numbers
from collections.abc import Callable

__all__ = ["check_int", "int_arg"]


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
