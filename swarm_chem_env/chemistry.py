"""Chemical formulas, written and read in one place.

:func:`formula` writes atom counts in Hill order (the census, the design targets' formulas and
the PettingZoo env's ``info_census`` all use it); :func:`parse_atoms` reads a formula's
(symbol, count) tokens over a swarm's symbols (the design targets and ``info_census``).

Two notions of *molecule* live elsewhere and are named apart: the census's molecules
(:func:`swarm_chem_env.metrics.census`: the authors' directed traversal of every robot's bond
lists, counted when every member is saturated) and the design targets' mutual-bond molecules
(:func:`swarm_chem_env.design.molecules.molecules`: connected components of the bonds both robots
list, with their graphs, for shapes).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

__all__ = ["formula", "hill_order", "parse_atoms", "ELEMENT_RE"]

#: an element symbol (a capital letter, then lower-case letters) and its optional count
ELEMENT_RE = re.compile(r"([A-Z][a-z]*)(\d*)")
_SYMBOL_RE = re.compile(r"[A-Z][a-z]*")


def hill_order(symbols: Iterable[str]) -> list[str]:
    """Symbols in Hill order: with carbon, C first, then H, then the others alphabetically;
    without carbon, all alphabetically."""
    syms = set(symbols)
    if "C" in syms:
        return ["C"] + (["H"] if "H" in syms else []) + sorted(syms - {"C", "H"})
    return sorted(syms)


def formula(counts_by_symbol: Mapping[str, int]) -> str:
    """Molecular formula in Hill order (:func:`hill_order`).

    A count of 1 is written without the digit; zero counts are dropped.
    ``{"H": 2, "O": 1}`` -> ``"H2O"``, ``{"C": 1, "H": 4}`` -> ``"CH4"``.
    """
    items: dict[str, int] = {}
    for sym, cnt in counts_by_symbol.items():
        if not isinstance(sym, str) or not sym:
            raise ValueError(
                f"formula: expected non-empty chemical symbols as keys, found {sym!r}; "
                f"fix: use e.g. {{'H': 2, 'O': 1}}."
            )
        if int(cnt) != cnt or cnt < 0:
            raise ValueError(
                f"formula: expected non-negative integer counts, found {sym!r}: {cnt!r}; "
                f"fix: pass atom counts such as {{'H': 2, 'O': 1}}."
            )
        if cnt:
            items[sym] = items.get(sym, 0) + int(cnt)
    if not items:
        raise ValueError(
            f"formula: expected at least one positive count, found {dict(counts_by_symbol)!r}; "
            f"fix: pass the atom counts of a non-empty molecule."
        )
    return "".join(s if items[s] == 1 else f"{s}{items[s]}" for s in hill_order(items))


def parse_atoms(text: str, symbols: Iterable[str]) -> list[tuple[str, int]]:
    """The (symbol, count) tokens of a formula such as ``"C2H8N2"``, in the order written.

    A token is an element symbol (a capital letter, then lower-case letters; or, for a swarm
    whose symbols do not look like elements, one of ``symbols`` verbatim) and an optional
    positive count. Raises one ``ValueError`` for a symbol not in ``symbols`` (the message
    lists them), a zero count, or text that is not such tokens (the message gives the
    position).
    """
    known = tuple(dict.fromkeys(symbols))
    odd = sorted((s for s in known if not _SYMBOL_RE.fullmatch(s)), key=len, reverse=True)
    verbatim = re.compile("(" + "|".join(map(re.escape, odd)) + r")(\d*)") if odd else None
    t = text.strip()
    out, pos = [], 0
    while pos < len(t):
        m = ELEMENT_RE.match(t, pos)
        if verbatim is not None and (m is None or m.group(1) not in known):
            m = verbatim.match(t, pos) or m
        if m is None or not m.group(0):
            break
        sym, num = m.group(1), m.group(2)
        if sym not in known:
            raise ValueError(
                f"formula {text!r}: expected symbols from the species table {list(known)}, found "
                f"unknown symbol {sym!r}; fix: use one of {', '.join(known)} (case matters)."
            )
        c = int(num) if num else 1
        if c == 0:
            raise ValueError(
                f"formula {text!r}: expected positive counts, found {sym}{num}; fix: leave a "
                f"species out of the formula instead of writing a zero count."
            )
        out.append((sym, c))
        pos = m.end()
    if pos != len(t):
        raise ValueError(
            f"formula {text!r}: expected element symbols (capital letter, then lower-case "
            f"letters) each followed by an optional count, found {t[pos:]!r} at position {pos}; "
            f"fix: write e.g. 'H2O' or 'C2H8N2' (shapes are written 'ring:6', mixtures "
            f"'H2O:0.5,H2O2:0.5')."
        )
    return out
