"""A per-step molecule census cheap enough for every ``env.step`` (the env's ``infos["census"]``).

:func:`swarm_chem_env.metrics.census` builds its tally in Python, group by group (≈ 0.3 ms for
water's 180 robots), which alone would exceed the env's whole step budget. Here one compiled pass
labels the molecule groups (the very traversal of
:func:`~swarm_chem_env.metrics.molecule_labels_kernel`), encodes each saturated group's composition
by species type as one integer and returns the distinct codes with their counts; Python then only
maps the few distinct codes to formulas, through a per-config cache. The result equals
``metrics.census(...)`` exactly, ordering included (tests/test_parallel_env.py checks it).

Numpy/numba only: no gymnasium or pettingzoo here.
"""

from __future__ import annotations

import numba
import numpy as np

from ..metrics import census as _slow_census
from ..metrics import formula, molecule_labels_kernel

__all__ = ["CensusCounter", "molecule_codes"]


@numba.njit(cache=True)
def molecule_codes(species, bonds, bond_counts, bounded, n_types, base):
    """Distinct composition codes of the saturated groups and their counts.

    A group with ``c[k]`` robots of type k has code Σ_k c[k]·base^(S−1−k), base = n + 1 (so the
    code is unique). Returns ``(codes (u,) int64 ascending, counts (u,) int64)``.
    """
    n = species.shape[0]
    labels, is_mol = molecule_labels_kernel(bonds, bond_counts, bounded)
    g = is_mol.shape[0]
    comp = np.zeros((g, n_types), np.int64)
    for i in range(n):
        comp[labels[i], species[i]] += 1
    m = 0
    for j in range(g):
        if is_mol[j]:
            m += 1
    codes = np.empty(m, np.int64)
    m = 0
    for j in range(g):
        if is_mol[j]:
            c = 0
            for k in range(n_types):
                c = c * base + comp[j, k]
            codes[m] = c
            m += 1
    codes.sort()
    u = 0
    for j in range(m):
        if j == 0 or codes[j] != codes[j - 1]:
            u += 1
    uniq = np.empty(u, np.int64)
    cnt = np.zeros(u, np.int64)
    u = -1
    for j in range(m):
        if j == 0 or codes[j] != codes[j - 1]:
            u += 1
            uniq[u] = codes[j]
        cnt[u] += 1
    return uniq, cnt


class CensusCounter:
    """``census(state) -> {formula: count}`` for one swarm size and species table.

    Same value as :func:`swarm_chem_env.metrics.census`: Hill-order formulas (types sharing a
    symbol pooled), sorted by decreasing count, then formula.
    """

    def __init__(self, symbols, n_robots: int):
        self.symbols = tuple(symbols)
        self.n_types = len(self.symbols)
        self.base = int(n_robots) + 1
        # int64 codes need base**S < 2**63; beyond that fall back to the Python census
        self.fast = self.base ** self.n_types < 2**62
        self._formulas: dict[int, str] = {}

    def _formula(self, code: int) -> str:
        f = self._formulas.get(code)
        if f is None:
            atoms: dict[str, int] = {}
            rest = code
            for k in range(self.n_types - 1, -1, -1):
                rest, c = divmod(rest, self.base)
                if c:
                    atoms[self.symbols[k]] = atoms.get(self.symbols[k], 0) + c
            f = self._formulas[code] = formula(atoms)
        return f

    def __call__(self, state) -> dict[str, int]:
        if not self.fast or state.species.shape[0] + 1 != self.base:
            return _slow_census(state.species, state.bonds, state.bond_counts, state.bounded,
                                self.symbols)
        codes, counts = molecule_codes(state.species, state.bonds, state.bond_counts,
                                       state.bounded, self.n_types, self.base)
        tally: dict[str, int] = {}
        for code, c in zip(codes.tolist(), counts.tolist(), strict=True):
            f = self._formula(code)
            tally[f] = tally.get(f, 0) + c
        if len(tally) < 2:
            return tally
        return dict(sorted(tally.items(), key=lambda kv: (-kv[1], kv[0])))
