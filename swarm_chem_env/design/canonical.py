"""Canonical bond constraints: one representative per class of equivalent settings.

Pure Python (numpy + itertools): no numba, no gymnasium.

The bond constraints of a swarm of S species types are ``bound`` (S,) ints >= 1 (valence: the
total bonds a robot of type i holds when saturated) and ``orbitals`` (S, S) ints >= 0
(``orbitals[i, k]``: the most bonds a robot of type i holds with robots of type k). The bond rule
(``physics/bonds.py``, spec §2.3) reads them in exactly three places, for a robot i of type t_i
and a neighbour j of type t_j:

* *room*: j has room for i iff ``used_j[t_i] < orbitals[t_j, t_i]`` and
  ``used_j[t_i] + used_j[higher precedence than t_i] < bound[t_j]``;
* *take*: i keeps ``min(candidates of type k, orbitals[t_i, k], bound[t_i] − taken so far)``
  candidates of type k, in precedence order;
* *saturation*: i is ``bounded`` iff it ends with ``bound[t_i]`` bonds.

Many raw settings therefore behave identically. :func:`canonical` maps a setting to a
representative by these rules, applied in the order 1, 2, 3, 1:

1. **An orbital above its species' bound acts as the bound**:
   ``orbitals[i, k] = min(orbitals[i, k], bound[i])``. Exact: in *room*, ``used + higher <
   bound`` already implies ``used < bound <= orbitals``; in *take*, ``bound − taken <= bound``
   is the smaller term either way.
2. **Inert capacities are zeroed**:

   a. with ``counts`` (robots per type): a capacity towards a type absent from the swarm
      (``counts[k] == 0``: ``orbitals[:, k] = 0``) or towards its own type when that type has
      fewer than 2 robots (``counts[i] < 2``: ``orbitals[i, i] = 0``) is never read, since no
      such neighbour exists (a robot is not its own neighbour). ``counts=None`` assumes every
      type has >= 2 robots, and skips this step;
   b. then **a capacity towards a type with none back** is inert: if ``orbitals[k, i] == 0``
      then ``orbitals[i, k] = 0``. A robot j of type k never has *room* for type i (``used <
      0`` is false) and never lists a type-i robot (its *take* is 0), so a type-i robot never
      holds a type-k bond: its capacity towards k is never used. (Step a runs first so that the
      row of an absent type is zeroed too: an absent type becomes bound 1, all orbitals 0.)
      One pass suffices: the condition is symmetric in (i, k).

   Caveat — exact for S <= 2, not in general for S >= 3. Besides *room*/*take*, the bond rule
   has a *cycle* check: a neighbour is rejected when one of its partners is already among i's
   candidates, and candidates include neighbours of types i may take 0 of. With
   ``orbitals[B, A] > 0 == orbitals[A, B]``, a type-B neighbour j with room for A is still
   *marked* as a candidate of a type-A robot i; a third type C bonded to j (and bondable by A)
   is then rejected by i as a "cycle", which step b removes. With S <= 2 the marked robots
   can only veto robots of types i takes none of, so step b is exact; tests/test_canonical.py
   checks both facts on the simulator's own bond kernel.
3. **A bound above the usable capacity never saturates**: with the usable capacity
   ``u_i = Σ_k orbitals[i, k]`` (after rules 1–2), a robot of type i never holds more than u_i
   bonds, so every ``bound > u_i`` behaves the same (*room*'s bound test always passes, *take*'s
   bound term never binds, the robot is never saturated): ``bound[i] = min(bound[i], u_i + 1)``.
   ``bound == u_i`` is different (the robot can saturate), so u_i + 1 is the representative.

Rule 1 once more ends the sequence; it is a no-op (rule 3 keeps ``bound > each orbital``
wherever it lowers a bound) but makes the fixed point explicit. The result is idempotent:
``canonical(*canonical(b, o)) == canonical(b, o)``, and a setting is canonical iff every
orbital is <= its bound, the zero pattern of ``orbitals`` is symmetric (and respects
``counts``), and ``bound[i] <= Σ_k orbitals[i, k] + 1``.

"Behaves identically" is about the bond graphs, hence the trajectories under the Gibbs
controller and every molecule/target score. Two quantities do read the raw numbers: the
*remaining bonds* metric (Σ bound − bonds, rule 3) and the per-robot observation feature
``bonds_free`` (``orbitals − used``, rules 1–2). A canonical setting may also fail
:class:`~swarm_chem_env.configs.Species` validation (``bound <= Σ orbitals``): rule 3 leaves
``bound = u + 1`` for never-saturating types (``Simulator.set_constraints`` accepts it).

Counting classes
----------------
:func:`enumerate_classes` lists the distinct canonical settings over every raw setting with
bound in 1..max_bond and every orbital in 0..max_bond ((max_bond)^S · (max_bond + 1)^(S²) raw
settings: 10 000 for S = 2, max_bond = 4, which give **1360** classes). Canonicalisation only
lowers values, so every canonical setting lies in that range and is its own representative:
:func:`count_classes` counts the fixed points, vectorised.

For S = 2 the rules are also complete: tests/test_canonical.py runs the simulator's bond kernel
on random scenarios and finds the 1360 classes pairwise distinguishable (bond lists or
saturation flags differ) while raw settings behave exactly as their representatives (all
10 000 were checked once on 40 scenarios of 6 steps; the test samples 400). Were
the saturation flags ignored (bond lists only), ``bound == u_i`` would join ``bound > u_i`` and
925 classes would remain; they matter for molecules and for the controller.

Action encoding
---------------
A Gymnasium ``MultiDiscrete(action_nvec(S, max_bond))`` action is, per species i in turn,
``[bound[i] − 1, orbitals[i, 0], ..., orbitals[i, S − 1]]``: entry i·(S + 1) has ``max_bond``
values (bound 1..max_bond), the next S have ``max_bond + 1`` (orbital 0..max_bond).
:func:`class_id` is the mixed-radix integer of the *canonical* setting's action a with radices
r = ``action_nvec``, first entry most significant: id = Σ_j a_j · Π_{l > j} r_l (the value of
``numpy.ravel_multi_index(a, r)``). Settings share an id iff they share a class; the ids are not
contiguous (use the index into :func:`enumerate_classes` for a dense one).

The :class:`~swarm_chem_env.Constraints` value
--------------------------------------------
Every function that takes a setting takes either the two arrays, ``f(bound, orbitals, ...)``,
or one :class:`~swarm_chem_env.Constraints` (checked once when it was built, never again
here), ``f(c, ...)``: ``canonical(c, counts)`` returns a ``Constraints`` (the array form
returns arrays), ``class_id(c, max_bond, counts)``, ``class_key(c, counts)``. An action
decodes straight into one, :func:`action_constraints`, and :func:`action_id` numbers a
setting already canonical without canonicalising it again (``class_id(c, mb, counts) ==
action_id(canonical(c, counts), mb)``).

Every malformed input raises one ``ValueError`` saying what was expected, what was found and
how to fix it.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..physics.constraints import Constraints

__all__ = [
    "action_constraints",
    "action_id",
    "action_nvec",
    "canonical",
    "class_id",
    "class_key",
    "count_classes",
    "decode_action",
    "encode_action",
    "enumerate_classes",
    "is_canonical",
]

ClassKey = tuple[tuple[int, ...], tuple[tuple[int, ...], ...]]

# count_classes enumerates the orbital matrices at once: bound the memory (int8, S^2 each).
_MAX_MATRICES = 12_000_000


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _int_array(name: str, a, shape_text: str) -> np.ndarray:
    arr = np.asarray(a)
    if arr.size and arr.dtype.kind not in "iub":
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            return arr.astype(np.int64)
        raise ValueError(
            f"{name}: expected integers of shape {shape_text}, found dtype {arr.dtype} "
            f"({a!r}); fix: pass whole numbers."
        )
    return arr.astype(np.int64)


def _check_int(name: str, v, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise ValueError(
            f"{name}: expected an integer >= {lo}, found {v!r}; fix: pass e.g. {max(lo, 2)}."
        )
    return int(v)


def _check_counts(counts, s: int) -> np.ndarray | None:
    if counts is None:
        return None
    c = _int_array("counts", counts, f"({s},)")
    if c.shape != (s,) or (c.size and c.min() < 0):
        raise ValueError(
            f"counts: expected {s} robot counts >= 0, one per species type, found "
            f"{np.asarray(counts).tolist()}; fix: pass [sp.count for sp in config.species]."
        )
    return c


def _as_constraints(fn: str, bound, orbitals, counts) -> tuple[Constraints, Any, bool]:
    """``(setting, counts, given as a Constraints)`` of ``fn(bound, orbitals, counts)`` or of
    ``fn(constraints, counts)``; the arrays are checked (:class:`Constraints`), a
    ``Constraints`` is not (it was when it was built)."""
    if isinstance(bound, Constraints):
        if orbitals is not None and counts is not None:
            raise TypeError(f"{fn}(constraints, counts): expected at most one more argument "
                            f"(counts), found two")
        return bound, (orbitals if orbitals is not None else counts), True
    if orbitals is None:
        raise TypeError(f"{fn}: expected (bound, orbitals[, counts]) or (Constraints[, "
                        f"counts]), found no orbitals")
    return Constraints(bound, orbitals), counts, False


def _check_setting(bound, orbitals, counts=None):
    c = bound if isinstance(bound, Constraints) else Constraints(bound, orbitals)
    return c.bound, c.orbitals, _check_counts(counts, c.n_species)


# --------------------------------------------------------------------------------------------
# Canonical form
# --------------------------------------------------------------------------------------------


def _canonical_lists(bound: list[int], orb: list[list[int]],
                     counts: Sequence[int] | None) -> tuple[list[int], list[list[int]]]:
    """Rules 1, 2, 3, 1 on plain lists (no validation); returns new lists."""
    s = len(bound)
    o = [[min(orb[i][k], bound[i]) for k in range(s)] for i in range(s)]  # rule 1
    if counts is not None:  # rule 2a
        for i in range(s):
            for k in range(s):
                if counts[k] == 0 or (i == k and counts[i] < 2):
                    o[i][k] = 0
    o = [[o[i][k] if o[k][i] else 0 for k in range(s)] for i in range(s)]  # rule 2b
    b = [min(bound[i], sum(o[i]) + 1) for i in range(s)]  # rule 3
    o = [[min(o[i][k], b[i]) for k in range(s)] for i in range(s)]  # rule 1 again
    return b, o


def canonical(bound, orbitals=None, counts=None):
    """The canonical representative of a bond-constraint setting (rules 1, 2, 3, 1).

    Parameters
    ----------
    bound : (S,) int array_like, or a :class:`~swarm_chem_env.Constraints`
        Valence of each type, >= 1 — or the whole setting (then ``orbitals`` is left out:
        ``canonical(c, counts)``).
    orbitals : (S, S) int array_like
        ``orbitals[i, k]``: capacity of type i towards type k, >= 0.
    counts : (S,) int array_like, optional
        Robots of each type; enables rule 2a (None: every type has >= 2 robots).

    Returns
    -------
    (bound, orbitals) : int64 arrays of shapes (S,) and (S, S), or a ``Constraints``
        New arrays (the inputs are not modified); a ``Constraints`` when given one.
    """
    c, counts, as_value = _as_constraints("canonical", bound, orbitals, counts)
    cnt = _check_counts(counts, c.n_species)
    cb, co = _canonical_lists(c.bound.tolist(), c.orbitals.tolist(),
                              None if cnt is None else cnt.tolist())
    b_arr = np.array(cb, dtype=np.int64)
    o_arr = np.array(co, dtype=np.int64).reshape(c.orbitals.shape)
    if as_value:  # only lowered from a checked setting: still valid
        return Constraints.unchecked(b_arr, o_arr)
    return b_arr, o_arr


def is_canonical(bound, orbitals=None, counts=None) -> bool:
    """Whether the setting (arrays, or a ``Constraints`` then counts) is its own canonical
    representative."""
    c, counts, _ = _as_constraints("is_canonical", bound, orbitals, counts)
    return canonical(c, counts) == c


def class_key(bound, orbitals=None, counts=None) -> ClassKey:
    """Hashable key of the setting's class: ``(bound tuple, orbitals as a tuple of rows)``.

    The key is that of the canonical setting, so two settings share a key iff they share a
    class; ``np.array(key[0]), np.array(key[1])`` rebuilds the canonical arrays (and
    ``Constraints(*key)`` the value). Takes the arrays or a ``Constraints`` then counts.
    """
    c, counts, _ = _as_constraints("class_key", bound, orbitals, counts)
    return canonical(c, counts).key


def _check_space(S, max_bond) -> tuple[int, int]:
    return _check_int("S", S, 1), _check_int("max_bond", max_bond, 1)


def enumerate_classes(S: int, max_bond: int, counts=None) -> list[ClassKey]:
    """All distinct classes over the raw settings with bound in 1..max_bond, orbitals 0..max_bond.

    Parameters
    ----------
    S : int
        Number of species types, >= 1.
    max_bond : int
        Largest bound and orbital, >= 1.
    counts : (S,) int array_like, optional
        Robots per type, as in :func:`canonical`.

    Returns
    -------
    list of class keys (see :func:`class_key`), sorted
        ``len(enumerate_classes(2, 4)) == 1360``. Brute force over every raw setting
        (``max_bond**S * (max_bond + 1)**(S*S)`` of them): meant for small spaces; use
        :func:`count_classes` for the number alone.
    """
    s, mb = _check_space(S, max_bond)
    c = None
    if counts is not None:
        _, _, carr = _check_setting(np.ones(s, np.int64), np.zeros((s, s), np.int64), counts)
        c = carr.tolist()
    seen: set[ClassKey] = set()
    orb_values = range(mb + 1)
    for bound in itertools.product(range(1, mb + 1), repeat=s):
        bl = list(bound)
        for flat in itertools.product(orb_values, repeat=s * s):
            rows = [list(flat[i * s:(i + 1) * s]) for i in range(s)]
            cb, co = _canonical_lists(bl, rows, c)
            seen.add((tuple(cb), tuple(tuple(r) for r in co)))
    return sorted(seen)


def count_classes(S: int, max_bond: int, counts=None) -> int:
    """Number of classes, ``len(enumerate_classes(S, max_bond, counts))``, computed faster.

    Counts the canonical (fixed-point) settings in the raw range, vectorised over the orbital
    matrices for each bound vector: a setting is canonical iff every orbital is <= its bound,
    ``orbitals[i, k] > 0 ⇔ orbitals[k, i] > 0``, the rule-2a zeros hold, and
    ``bound[i] <= Σ_k orbitals[i, k] + 1``. S = 2, max_bond = 4: about a millisecond; S = 3,
    max_bond = 4: under a second.
    """
    s, mb = _check_space(S, max_bond)
    if (mb + 1) ** (s * s) > _MAX_MATRICES:
        raise ValueError(
            f"count_classes: expected at most {_MAX_MATRICES:,} orbital matrices "
            f"((max_bond + 1)^(S^2)), found {(mb + 1) ** (s * s):,} for S = {s}, max_bond = {mb}; "
            f"fix: use a smaller S or max_bond (S = 3 works up to max_bond = 5)."
        )
    allowed = np.ones((s, s), dtype=bool)
    if counts is not None:
        _, _, carr = _check_setting(np.ones(s, np.int64), np.zeros((s, s), np.int64), counts)
        allowed[:, carr == 0] = False
        allowed[np.arange(s), np.arange(s)] &= carr >= 2
    # Orbital matrices satisfying the bound-independent conditions: value <= max_bond, zero
    # where rule 2a forbids, symmetric zero pattern. Enumerate them once, row-major.
    grids = np.indices((mb + 1,) * (s * s), dtype=np.int8).reshape(s * s, -1).T
    o = grids.reshape(-1, s, s)
    ok = np.all(allowed[None] | (o == 0), axis=(1, 2))
    ok &= np.all((o > 0) == (np.swapaxes(o, 1, 2) > 0), axis=(1, 2))
    o = o[ok].astype(np.int64)
    # Row by row, the canonical bounds are max(1, largest orbital) .. min(max_bond, u_i + 1).
    lo = np.maximum(o.max(axis=2), 1)
    hi = np.minimum(o.sum(axis=2) + 1, mb)
    return int(np.prod(np.clip(hi - lo + 1, 0, None), axis=1).sum())


# --------------------------------------------------------------------------------------------
# Action encoding
# --------------------------------------------------------------------------------------------


def action_nvec(S: int, max_bond: int) -> np.ndarray:
    """``MultiDiscrete`` sizes: per species ``[max_bond]`` (bound − 1) then S × ``[max_bond+1]``.

    Returns an int64 array of length S·(S + 1).
    """
    s, mb = _check_space(S, max_bond)
    return np.tile(np.array([mb] + [mb + 1] * s, dtype=np.int64), s)


def _decode(action, S: int, max_bond: int | None) -> tuple[np.ndarray, np.ndarray]:
    s = _check_int("S", S, 1)
    a = _int_array("action", action, f"({s * (s + 1)},)")
    if a.shape != (s * (s + 1),):
        raise ValueError(
            f"action: expected a 1-D array of S·(S + 1) = {s * (s + 1)} entries for S = {s}, "
            f"found shape {a.shape}; fix: pass one MultiDiscrete(action_nvec(S, max_bond)) "
            f"sample."
        )
    lo_fail = a.min() < 0
    hi_fail = False
    if max_bond is not None:
        nvec = action_nvec(s, max_bond)
        hi_fail = bool(np.any(a >= nvec))
    if lo_fail or hi_fail:
        bad = int(np.flatnonzero((a < 0) | (a >= (nvec if hi_fail else np.inf)))[0])
        limit = f"[0, {nvec[bad] - 1}]" if max_bond is not None else ">= 0"
        raise ValueError(
            f"action: expected entry {bad} in {limit}, found {a[bad]} (action {a.tolist()}); "
            f"fix: sample from MultiDiscrete(action_nvec(S, max_bond))."
        )
    rows = a.reshape(s, s + 1)
    return rows[:, 0] + 1, rows[:, 1:].copy()


def decode_action(action, S: int, max_bond: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(bound (S,), orbitals (S, S))`` int64 of a raw action (not canonicalised).

    Parameters
    ----------
    action : (S·(S + 1),) int array_like
        Per species i: ``[bound[i] − 1, orbitals[i, 0], ..., orbitals[i, S − 1]]``.
    S : int
        Number of species types.
    max_bond : int, optional
        If given, the action is also checked against :func:`action_nvec` (S, max_bond).
    """
    return _decode(action, S, max_bond)


def action_constraints(action, S: int, max_bond: int | None = None, *,
                       checked: bool = False) -> Constraints:
    """:func:`decode_action` as one :class:`~swarm_chem_env.Constraints` (not canonicalised;
    the action's check is the setting's: every entry >= 0 gives bound >= 1, orbitals >= 0).

    ``checked=True``: the caller has already checked ``action`` (an int array of S·(S + 1)
    entries in range, e.g. an element of its ``MultiDiscrete`` space); it is only decoded.
    """
    if checked:
        rows = np.asarray(action, np.int64).reshape(S, S + 1)
        return Constraints.unchecked(rows[:, 0] + 1, rows[:, 1:])
    return Constraints.unchecked(*_decode(action, S, max_bond))


def encode_action(bound, orbitals=None, max_bond: int | None = None) -> np.ndarray:
    """The action of a setting, inverse of :func:`decode_action`: int64 (S·(S + 1),).

    ``encode_action(bound, orbitals[, max_bond])`` or ``encode_action(c[, max_bond])`` with a
    ``Constraints``. With ``max_bond`` the setting must fit :func:`action_nvec` (bound <=
    max_bond, orbitals <= max_bond).
    """
    if isinstance(bound, Constraints):
        c = bound
        if orbitals is not None:
            if max_bond is not None:
                raise TypeError("encode_action(constraints, max_bond): expected at most one "
                                "more argument, found two")
            max_bond = orbitals
    else:
        c = Constraints(bound, orbitals)
    b, o = c.bound, c.orbitals
    if max_bond is not None:
        mb = _check_int("max_bond", max_bond, 1)
        if b.max() > mb or o.max() > mb:
            raise ValueError(
                f"encode_action: expected bound and orbitals <= max_bond = {mb}, found bound "
                f"{b.tolist()}, orbitals {o.tolist()}; fix: canonicalise first or raise max_bond."
            )
    return np.concatenate([(b - 1)[:, None], o], axis=1).reshape(-1)


def action_id(c: Constraints, max_bond: int) -> int:
    """Mixed-radix integer of the action of ``c`` itself (radices ``action_nvec(S,
    max_bond)``, first entry most significant), *not* canonicalised: the class id of a setting
    that already is canonical, ``class_id(c, mb, counts) == action_id(canonical(c, counts),
    mb)``."""
    a = encode_action(c, max_bond)
    out = 0
    for digit, radix in zip(a.tolist(), action_nvec(c.n_species, max_bond).tolist(),
                            strict=True):
        out = out * radix + digit
    return out


def class_id(bound, orbitals=None, max_bond: int | None = None, counts=None) -> int:
    """Mixed-radix integer of the canonical setting's action (see the module docstring).

    ``class_id(bound, orbitals, max_bond[, counts])`` or ``class_id(c, max_bond[, counts])``
    with a ``Constraints``. id = Σ_j a_j · Π_{l > j} r_l with a = ``encode_action(
    *canonical(bound, orbitals, counts))`` and r = ``action_nvec(S, max_bond)``; the canonical
    setting must fit max_bond (bound <= max_bond, orbitals <= max_bond).
    """
    if isinstance(bound, Constraints) and orbitals is not None:  # class_id(c, max_bond, ...)
        if max_bond is not None and counts is not None:
            raise TypeError("class_id(constraints, max_bond, counts): expected at most two "
                            "more arguments, found three")
        orbitals, max_bond, counts = None, orbitals, (counts if max_bond is None else max_bond)
    if max_bond is None:
        raise TypeError("class_id: expected max_bond, found none")
    c, counts, _ = _as_constraints("class_id", bound, orbitals, counts)
    return action_id(canonical(c, counts), max_bond)
