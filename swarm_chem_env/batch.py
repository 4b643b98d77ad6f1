"""``BatchedDict``: an ``{agent: row}`` dict that also carries the rows as one array.

PettingZoo's parallel API passes observations and actions as dicts of per-agent arrays. A swarm
policy works on all robots at once, so turning 180 arrays into one ``(n, d)`` array (and back)
on every step would cost more than the physics. The env's observation dict and the policies'
action dicts are therefore ``BatchedDict``: ordinary dicts (every key, every value, any dict
operation) whose values are the rows of ``.array`` in key order. Consumers that know the type
read ``.array`` directly; anything else sees a plain dict. Any change to the mapping (setting,
deleting, updating a key) drops ``.array`` to ``None``, so a modified dict is never mistaken for
the batch; writing into a row in place changes the batch too (the rows are views of it).

Pure Python + numpy: no gymnasium or pettingzoo here.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["BatchedDict", "batch_of"]


class BatchedDict(dict):
    """``dict(zip(names, array))`` that remembers ``array`` and ``names`` until modified."""

    __slots__ = ("array", "names")

    def __init__(self, names: Sequence[str], array: np.ndarray):
        super().__init__(zip(names, array, strict=True))
        self.names = names
        self.array = array

    def __setitem__(self, key, value):
        self.array = None
        super().__setitem__(key, value)

    def __delitem__(self, key):
        self.array = None
        super().__delitem__(key)

    def __ior__(self, other):
        self.array = None
        return super().__ior__(other)

    def pop(self, *args):
        self.array = None
        return super().pop(*args)

    def popitem(self):
        self.array = None
        return super().popitem()

    def clear(self):
        self.array = None
        super().clear()

    def update(self, *args, **kwargs):
        self.array = None
        super().update(*args, **kwargs)

    def setdefault(self, key, default=None):
        if key not in self:
            self.array = None
        return super().setdefault(key, default)

    def copy(self) -> dict:
        return dict(self)

    def __reduce__(self):  # pickles (vector-env workers) as a plain dict
        return (dict, (dict(self),))


def batch_of(d, names: Sequence[str]) -> np.ndarray | None:
    """``d.array`` if ``d`` is an unmodified BatchedDict over exactly ``names`` (same order),
    else ``None`` (the caller then stacks the values itself)."""
    if type(d) is BatchedDict and d.array is not None and (d.names is names or d.names == names):
        return d.array
    return None
