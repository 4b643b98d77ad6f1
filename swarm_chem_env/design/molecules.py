"""Molecules and formulas of a swarm state, for the design targets.

Pure Python (numpy + networkx): no numba, no gymnasium.

Molecules
---------
:func:`molecules` reads a swarm state in the simulator's layout: ``species`` (n,) type indices,
``bonds`` (n, S, M) where robot i's partners of type k are ``bonds[i, k, :bond_counts[i, k]]``
(-1 padding after), ``bond_counts`` (n, S) and ``bounded`` (n,) saturation flags. Bonds are
directed (i may list j while j does not list i). A *molecule* is defined as follows:

1. Build the undirected graph of **mutual** bonds: an edge i–j iff i lists j and j lists i.
2. A connected component of that graph with at least two robots is a molecule iff every member
   is saturated (``bounded``) and no member has a **one-sided** bond, i.e. every entry of every
   member's bond lists is reciprocated. (An *incoming* one-sided bond, j → i from a robot j that
   i does not list, is j's one-sided bond, not i's: it keeps j's component from counting, not
   i's.)
3. Isolated robots (no mutual bond) are never molecules.

A molecule's *composition* is its count of robots per type, a tuple of length S; its *formula*
(:func:`formula`) is written in Hill order from the types' chemical symbols.

These are the *design targets'* molecules (mutual-bond components, with their graphs, for
shapes). The census's molecules (:func:`swarm_chem_env.metrics.census`) are the authors'
directed traversal; :mod:`swarm_chem_env.chemistry` says how the two differ.

Every malformed input raises one ``ValueError`` whose message says what was expected, what was
found and how to fix it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from .. import chemistry
from .._checks import check_bond_lists, check_per_robot

__all__ = ["Molecule", "formula", "molecules", "parse_formula"]


# --------------------------------------------------------------------------------------------
# Symbols and formulas
# --------------------------------------------------------------------------------------------


def check_symbols(symbols: Sequence[str], n_types: int | None = None) -> tuple[str, ...]:
    if isinstance(symbols, str) or not isinstance(symbols, Sequence):
        raise ValueError(
            f"symbols: expected a sequence of chemical symbols, one per species type (e.g. "
            f"('H', 'O')), found {symbols!r}; fix: pass tuple(config.symbols)."
        )
    syms = tuple(symbols)
    if not syms or not all(isinstance(s, str) and s for s in syms):
        raise ValueError(
            f"symbols: expected at least one non-empty string symbol, found {syms!r}; "
            f"fix: pass one symbol per species type, e.g. ('H', 'O', 'N', 'C')."
        )
    if n_types is not None and len(syms) != n_types:
        raise ValueError(
            f"symbols: expected {n_types} symbols, one per species type (bonds.shape[1] = "
            f"{n_types}), found {len(syms)}: {syms!r}; fix: pass tuple(config.symbols)."
        )
    return syms


def check_composition(name: str, composition, n_types: int | None = None) -> tuple[int, ...]:
    arr = np.asarray(composition)
    if arr.ndim != 1 or (arr.size and arr.dtype.kind not in "iub"):
        raise ValueError(
            f"{name}: expected a 1-D sequence of non-negative integer counts per species type, "
            f"found {composition!r}; fix: pass e.g. (2, 1) for H2O with symbols ('H', 'O')."
        )
    comp = tuple(int(x) for x in arr)
    if n_types is not None and len(comp) != n_types:
        raise ValueError(
            f"{name}: expected {n_types} counts (one per species type), found {len(comp)}: "
            f"{comp}; fix: give a count for every type of the symbol table, zeros included."
        )
    if any(x < 0 for x in comp):
        raise ValueError(
            f"{name}: expected non-negative counts, found {comp}; fix: counts are robots per "
            f"species type."
        )
    return comp


def formula(composition: Sequence[int], symbols: Sequence[str]) -> str:
    """Molecular formula of a composition, in Hill order.

    Parameters
    ----------
    composition : sequence of int, length S
        Robots per species type.
    symbols : sequence of str, length S
        Chemical symbol of each type. Types sharing a symbol are pooled.

    Returns
    -------
    str
        With carbon present: C first, then H, then the other symbols alphabetically; without
        carbon, all symbols alphabetically. Counts of 1 are written without the digit, zero
        counts are dropped: ``(2, 1)`` with ``("H", "O")`` -> ``"H2O"``; ``(4, 0, 0, 1)`` with
        ``("H", "O", "N", "C")`` -> ``"CH4"``.
    """
    syms = check_symbols(symbols)
    comp = check_composition("composition", composition, len(syms))
    if not any(comp):
        raise ValueError(
            f"formula: expected at least one positive count, found {comp}; fix: pass the "
            f"composition of a non-empty molecule."
        )
    atoms: dict[str, int] = {}
    for s, c in zip(syms, comp, strict=True):
        atoms[s] = atoms.get(s, 0) + c
    return chemistry.formula(atoms)


def parse_formula(text: str, symbols: Sequence[str]) -> tuple[int, ...]:
    """Counts per species type of a formula such as ``"C2H8N2"``.

    Parameters
    ----------
    text : str
        Element symbols (a capital letter, then lower-case letters) each followed by an optional
        positive count; any order, repeats are summed (``"HOH"`` == ``"H2O"``).
    symbols : sequence of str, length S
        Chemical symbol of each species type.

    Returns
    -------
    tuple of int, length S
        Robots of each type, e.g. ``(8, 0, 2, 2)`` for ``"C2H8N2"`` with ``("H", "O", "N", "C")``.

    Raises
    ------
    ValueError
        Empty or malformed text, a zero count, a symbol not in ``symbols`` (the message lists
        the known ones) or one that several types share (ambiguous).
    """
    syms = check_symbols(symbols)
    if not isinstance(text, str):
        raise ValueError(
            f"formula: expected a string such as 'H2O', found {text!r}; fix: pass the formula "
            f"as text."
        )
    t = text.strip()
    if not t:
        raise ValueError(
            f"formula: expected element symbols with counts such as 'H2O', found {text!r} "
            f"(empty); fix: write at least one symbol."
        )
    counts = [0] * len(syms)
    for sym, c in chemistry.parse_atoms(t, syms):
        where = [k for k, s in enumerate(syms) if s == sym]
        if len(where) > 1:
            raise ValueError(
                f"formula {text!r}: expected each symbol to name one species type, found {sym!r} "
                f"shared by types {where}; fix: give those species distinct symbols."
            )
        counts[where[0]] += c
    return tuple(counts)


# --------------------------------------------------------------------------------------------
# Molecules
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Molecule:
    """One molecule of a swarm state (see the module docstring for the definition).

    Attributes
    ----------
    members : tuple of int
        Robot ids, ascending.
    composition : tuple of int, length S
        Members per species type.
    graph : networkx.Graph
        Mutual-bond graph of the members: nodes are robot ids with attribute ``"species"``
        (type index), edges the mutual bonds. Not part of equality or hashing.
    """

    members: tuple[int, ...]
    composition: tuple[int, ...]
    graph: nx.Graph = field(compare=False, hash=False, repr=False)

    @property
    def size(self) -> int:
        """Number of member robots."""
        return len(self.members)

    @property
    def n_bonds(self) -> int:
        """Number of (mutual) bonds."""
        return self.graph.number_of_edges()

    def degrees(self) -> tuple[int, ...]:
        """Degree of every member in the bond graph, descending."""
        return tuple(sorted((d for _, d in self.graph.degree()), reverse=True))


def _check_state(species, bonds, bond_counts, bounded):
    b, c = check_bond_lists(bonds, bond_counts)
    b, c = b.astype(np.int64), c.astype(np.int64)
    n, n_types, m = b.shape
    if n_types < 1:
        raise ValueError(
            f"bonds: expected at least one species type (shape (n, S, M) with S >= 1), found "
            f"{b.shape}; fix: pass the simulator's bonds array."
        )
    sp = check_per_robot("species", species, n, "int").astype(np.int64)
    if n and (sp.min() < 0 or sp.max() >= n_types):
        i = int(np.flatnonzero((sp < 0) | (sp >= n_types))[0])
        raise ValueError(
            f"species: expected type indices in [0, S = {n_types}), found species[{i}] = "
            f"{sp[i]}; fix: species indexes the species table (bonds.shape[1] types)."
        )
    sat = check_per_robot("bounded", bounded, n, "bool")
    valid = np.arange(m)[None, None, :] < c[:, :, None]
    src = np.broadcast_to(np.arange(n)[:, None, None], b.shape)[valid]
    ptype = np.broadcast_to(np.arange(n_types)[None, :, None], b.shape)[valid]
    dst = b[valid]
    if np.any(src == dst):
        i = int(src[src == dst][0])
        raise ValueError(
            f"bonds: expected partners other than the robot itself, found robot {i} listing "
            f"itself; fix: remove the self-bond from bonds[{i}]."
        )
    wrong = sp[dst] != ptype
    if np.any(wrong):
        i, j, k = int(src[wrong][0]), int(dst[wrong][0]), int(ptype[wrong][0])
        raise ValueError(
            f"bonds: expected bonds[i, k] to list partners of type k, found robot {j} (type "
            f"{sp[j]}) in bonds[{i}, {k}]; fix: file each partner under its own type."
        )
    return sp, sat, n_types, src, dst


def molecules(species, bonds, bond_counts, bounded) -> list[Molecule]:
    """The molecules of a swarm state.

    Parameters
    ----------
    species : (n,) int array
        Type index of each robot.
    bonds : (n, S, M) int array
        ``bonds[i, k, :bond_counts[i, k]]`` are robot i's partners of type k; -1 padding after.
    bond_counts : (n, S) int array
        Valid entries of each list.
    bounded : (n,) bool array
        Robot i holds its full valence (saturated).

    Returns
    -------
    list of Molecule
        The connected components of the mutual-bond graph with at least two robots, all
        saturated and without a one-sided (unreciprocated) entry in any member's lists; sorted
        by lowest member id.
    """
    sp, sat, n_types, src, dst = _check_state(species, bonds, bond_counts, bounded)
    n = sp.shape[0]
    code = src * n + dst
    recip = np.isin(dst * n + src, code)
    one_sided = np.zeros(n, dtype=bool)
    one_sided[src[~recip]] = True
    keep = recip & (src < dst)
    g = nx.Graph()
    g.add_edges_from(zip(src[keep].tolist(), dst[keep].tolist(), strict=True))
    out: list[Molecule] = []
    for comp in nx.connected_components(g):
        ids = np.fromiter(sorted(comp), dtype=np.int64)
        if ids.size < 2 or not sat[ids].all() or one_sided[ids].any():
            continue
        sub = nx.Graph(g.subgraph(ids.tolist()))
        nx.set_node_attributes(sub, {int(i): int(sp[i]) for i in ids}, "species")
        composition = tuple(int(x) for x in np.bincount(sp[ids], minlength=n_types))
        out.append(Molecule(tuple(ids.tolist()), composition, sub))
    out.sort(key=lambda mol: mol.members[0])
    return out
