"""The bond constraints as one value: :class:`Constraints` (bound, orbitals), validated once.

The bond rule (``physics/bonds.py``) reads two integer tables per swarm: ``bound`` (S,) — the
total capacity B^max (valence) of a robot of type i, >= 1 — and ``orbitals`` (S, S) —
``orbitals[i, k]`` the most bonds a robot of type i holds with robots of type k, >= 0. A
:class:`Constraints` holds both as read-only int64 arrays, in that order everywhere
(``Constraints(bound, orbitals)``), checked once when it is built; everything downstream (the
species tables, the simulator, the canonical form of :mod:`swarm_chem_env.design.canonical`,
the saved state, the design envs and search) takes it as is.

>>> from swarm_chem_env import Constraints
>>> c = Constraints([1, 2], [[0, 1], [2, 0]])
>>> c.text(["H", "O"])
'H:1[H0 O1] O:2[H2 O0]'
>>> Constraints.from_dict(c.to_dict()) == c
True

Only what a swarm's context knows is left for later: the species count of a swarm and its
bond-slot width ``max_bond`` (every capacity must fit the bond lists), checked by
:meth:`Constraints.check` (:meth:`~.tables.SpeciesTables.with_constraints` calls it), or at
once with ``Constraints.of(bound, orbitals, n_species=S, max_bond=M)``.

Every malformed input raises one ``ValueError`` line: what was expected, what was found, and
the fix.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Constraints", "constraints_arg"]

ConstraintsKey = tuple[tuple[int, ...], tuple[tuple[int, ...], ...]]


def _int_array(name: str, value) -> np.ndarray:
    """``value`` as int64 if every entry is a whole number (ints, or integral floats)."""
    try:
        a = np.asarray(value)
    except (ValueError, TypeError):  # ragged nesting
        raise ValueError(f"{name}: expected a rectangular array of integers, found {value!r}; "
                         f"fix: give every row the same length.") from None
    ok = a.size == 0 or np.issubdtype(a.dtype, np.integer) or (
        np.issubdtype(a.dtype, np.floating) and bool(np.all(np.isfinite(a)))
        and bool(np.all(a == np.round(a))))
    if a.dtype == object:
        ok = all(isinstance(x, numbers.Integral) and not isinstance(x, bool) for x in a.ravel())
    if not ok:
        raise ValueError(f"{name}: expected integers, found {a.tolist()!r}; fix: pass whole "
                         f"numbers.")
    return a.astype(np.int64)


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only C-contiguous int64 array (``a`` itself when it already is one)."""
    if a.dtype == np.int64 and not a.flags.writeable and a.flags.c_contiguous:
        return a
    out = np.array(a, dtype=np.int64, order="C")
    out.setflags(write=False)
    return out


def _check_shapes(b: np.ndarray, o: np.ndarray, n_species: int | None) -> None:
    if n_species is None and (b.ndim != 1 or b.size == 0):
        raise ValueError(f"bound: expected a 1-D array of S >= 1 valences, found shape "
                         f"{b.shape}; fix: pass one bound per species type, e.g. [1, 2].")
    if n_species is not None and b.shape != (n_species,):
        raise ValueError(f"bound: expected shape ({n_species},), found {b.shape}; fix: pass one "
                         f"bound per species type (S = {n_species}).")
    s = b.shape[0]
    if o.shape != (s, s):
        raise ValueError(f"orbitals: expected shape (S, S) = ({s}, {s}), found {o.shape}; fix: "
                         f"orbitals[i, k] is type i's capacity towards type k, one row and one "
                         f"column per species type.")


def _check_values(b: np.ndarray, o: np.ndarray, max_bond: int | None) -> None:
    if b.size and b.min() < 1:
        raise ValueError(f"bound: expected every valence >= 1, found {b.tolist()}; fix: a "
                         f"species holds at least one bond when saturated.")
    if o.size and o.min() < 0 and max_bond is None:
        raise ValueError(f"orbitals: expected capacities >= 0, found {o.tolist()}; fix: use 0 "
                         f"for no bond.")
    if max_bond is not None and o.size and (o.min() < 0 or o.max() > max_bond):
        fix = ("use 0 for no bond" if o.min() < 0 else
               f"lower them, or build the simulator with a config whose max_bond is at least "
               f"{int(o.max())}")
        raise ValueError(f"orbitals: expected capacities in [0, {max_bond}] (max_bond, the "
                         f"bond-slot width), found {o.tolist()}; fix: {fix}.")


@dataclass(frozen=True, eq=False, repr=False, init=False)
class Constraints:
    """The bond constraints of a swarm: ``bound`` (S,) and ``orbitals`` (S, S), read-only int64.

    ``Constraints(bound, orbitals)`` checks them once (whole numbers, shapes, ``bound >= 1``,
    ``orbitals >= 0``); the value is then immutable and compares, hashes and prints by its
    contents. See the module docstring.

    Parameters
    ----------
    bound : (S,) int array_like
        Total capacity (valence) of each species type, >= 1.
    orbitals : (S, S) int array_like
        ``orbitals[i, k]``: capacity of type i towards type k, >= 0.
    """

    bound: np.ndarray
    orbitals: np.ndarray

    def __init__(self, bound, orbitals):
        b, o = _int_array("bound", bound), _int_array("orbitals", orbitals)
        _check_shapes(b, o, None)
        _check_values(b, o, None)
        object.__setattr__(self, "bound", _frozen(b))
        object.__setattr__(self, "orbitals", _frozen(o))

    @classmethod
    def of(cls, bound, orbitals, *, n_species: int | None = None,
           max_bond: int | None = None) -> Constraints:
        """``Constraints(bound, orbitals)`` checked in a swarm's context in the same pass:
        ``n_species`` species and capacities in ``[0, max_bond]``."""
        b, o = _int_array("bound", bound), _int_array("orbitals", orbitals)
        _check_shapes(b, o, None if n_species is None else int(n_species))
        _check_values(b, o, None if max_bond is None else int(max_bond))
        return cls.unchecked(b, o)

    @classmethod
    def unchecked(cls, bound, orbitals) -> Constraints:
        """Wrap arrays already known valid (no checks): for values derived from a checked one
        (the canonical form only lowers entries) or from a checked action."""
        self = object.__new__(cls)
        object.__setattr__(self, "bound", _frozen(np.asarray(bound)))
        object.__setattr__(self, "orbitals", _frozen(np.asarray(orbitals)))
        return self

    def check(self, n_species: int, max_bond: int) -> Constraints:
        """``self``, if it fits a swarm of ``n_species`` types whose bond lists are
        ``max_bond`` wide (one ``ValueError`` otherwise); nothing else is checked again."""
        _check_shapes(self.bound, self.orbitals, int(n_species))
        _check_values(self.bound, self.orbitals, int(max_bond))
        return self

    # ---- value semantics ------------------------------------------------------------------
    @property
    def n_species(self) -> int:
        """S, the number of species types."""
        return int(self.bound.shape[0])

    @property
    def key(self) -> ConstraintsKey:
        """``(bound tuple, orbitals as a tuple of rows)``: hashable, e.g. for caches."""
        return tuple(self.bound.tolist()), tuple(tuple(r) for r in self.orbitals.tolist())

    def __eq__(self, other) -> bool:
        if not isinstance(other, Constraints):
            return NotImplemented
        return bool(np.array_equal(self.bound, other.bound)
                    and np.array_equal(self.orbitals, other.orbitals))

    def __hash__(self) -> int:
        return hash(self.key)

    def __repr__(self) -> str:
        return f"Constraints(bound={self.bound.tolist()}, orbitals={self.orbitals.tolist()})"

    def __reduce__(self):
        return (Constraints, (self.bound.tolist(), self.orbitals.tolist()))

    def text(self, symbols: Sequence[str]) -> str:
        """The project's text form, per species ``symbol:bound[capacities]``:
        ``'H:1[H0 O1] O:2[H2 O0]'``."""
        syms = [str(s) for s in symbols]
        if len(syms) != self.n_species:
            raise ValueError(f"symbols: expected {self.n_species} (one per species type), found "
                             f"{syms!r}; fix: pass config.symbols.")
        return " ".join(f"{s}:{b}[" + " ".join(f"{t}{o}" for t, o in zip(syms, row, strict=True))
                        + "]" for s, b, row in zip(syms, self.bound.tolist(),
                                                   self.orbitals.tolist(), strict=True))

    def to_dict(self) -> dict:
        """``{"bound": [...], "orbitals": [[...], ...]}`` (JSON-ready lists)."""
        return {"bound": self.bound.tolist(), "orbitals": self.orbitals.tolist()}

    @classmethod
    def from_dict(cls, d: Mapping) -> Constraints:
        """Inverse of :meth:`to_dict` (checked as the constructor checks)."""
        if not isinstance(d, Mapping) or set(d) != {"bound", "orbitals"}:
            raise ValueError(f"constraints: expected a mapping with keys 'bound' and 'orbitals', "
                             f"found {d!r}; fix: pass what Constraints.to_dict() returns.")
        return cls(d["bound"], d["orbitals"])


def constraints_arg(constraints, bound, orbitals, current: Constraints,
                    max_bond: int) -> Constraints:
    """What a ``set_constraints(constraints=None, *, bound=None, orbitals=None)`` call asks
    for, checked once.

    ``constraints``: one :class:`Constraints` (then ``bound`` and ``orbitals`` must be None;
    only its fit to ``current``'s species count and ``max_bond`` is checked); otherwise the
    arrays, either one None meaning ``current``'s.
    """
    if constraints is not None:
        if not isinstance(constraints, Constraints):
            raise TypeError(f"set_constraints: expected a Constraints as the first argument, "
                            f"found {type(constraints).__name__}; fix: pass arrays by name, "
                            f"set_constraints(bound=..., orbitals=...)")
        if bound is not None or orbitals is not None:
            raise TypeError("set_constraints: pass a Constraints alone, or bound=/orbitals= "
                            "arrays, not both")
        return constraints.check(current.n_species, max_bond)
    if isinstance(bound, Constraints) or isinstance(orbitals, Constraints):
        raise TypeError("set_constraints: a Constraints goes first (set_constraints(c)), not as "
                        "bound= or orbitals=")
    return Constraints.of(current.bound if bound is None else bound,
                          current.orbitals if orbitals is None else orbitals,
                          n_species=current.n_species, max_bond=max_bond)
