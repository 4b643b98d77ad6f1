"""A molecule census cheap enough for every ``env.step`` (``env.census()`` and the env's
``infos["census_counts"]`` with ``info_census``).

:class:`CensusCounter` is :func:`swarm_chem_env.metrics.census` for one swarm size and species
table, minus the input validation and with a per-config cache of code -> formula: it calls the
same compiled kernel (:func:`~swarm_chem_env.metrics.molecule_codes`) on the simulator's own
arrays, which already have the exact dtypes. The result equals ``metrics.census(...)`` exactly,
ordering included.

Numpy/numba only: no gymnasium or pettingzoo here.
"""

from __future__ import annotations

from ..metrics import census, census_codes_fit, code_formula, molecule_codes, tally_codes

__all__ = ["CensusCounter"]


class CensusCounter:
    """``census(state) -> {formula: count}`` for one swarm size and species table.

    Same value as :func:`swarm_chem_env.metrics.census`: Hill-order formulas (types sharing a
    symbol pooled), sorted by decreasing count, then formula. A state of another size, or a
    swarm too large for integer codes, goes through the validated ``metrics.census``.
    """

    def __init__(self, symbols, n_robots: int):
        self.symbols = tuple(symbols)
        self.n_types = len(self.symbols)
        self.base = int(n_robots) + 1
        self.fast = census_codes_fit(n_robots, self.n_types)
        self._formulas: dict[int, str] = {}

    def _formula(self, code: int) -> str:
        f = self._formulas.get(code)
        if f is None:
            f = self._formulas[code] = code_formula(code, self.base, self.symbols)
        return f

    def __call__(self, state) -> dict[str, int]:
        if not self.fast or state.species.shape[0] + 1 != self.base:
            return census(state.species, state.bonds, state.bond_counts, state.bounded,
                          self.symbols)
        codes, counts = molecule_codes(state.species, state.bonds, state.bond_counts,
                                       state.bounded, self.n_types, self.base)
        return tally_codes(codes, counts, self._formula)
