"""Formulas written and read in one place (``swarm_chem_env.chemistry``)."""

from __future__ import annotations

import pytest

from swarm_chem_env import chemistry, metrics
from swarm_chem_env.design import targets


@pytest.mark.parametrize("atoms, text", [
    ({"H": 2, "O": 1}, "H2O"),
    ({"H": 4, "C": 1}, "CH4"),  # carbon first, then hydrogen
    ({"N": 2, "H": 8, "C": 2}, "C2H8N2"),
    ({"O": 2, "C": 1, "Ca": 1}, "CCaO2"),  # with carbon: C, H, then alphabetical
    ({"O": 1, "H": 1, "Na": 1}, "HNaO"),  # without carbon: all alphabetical
    ({"H": 2, "O": 0}, "H2"),  # zero counts dropped
])
def test_hill_formula(atoms, text):
    assert chemistry.formula(atoms) == text
    assert chemistry.parse_atoms(text, list(atoms)) == [
        (s, atoms[s]) for s in chemistry.hill_order(s for s, c in atoms.items() if c)]


def test_every_writer_is_the_one_formula():
    assert metrics.formula is chemistry.formula
    assert targets.formula((2, 1, 0, 0), ("H", "O", "N", "C")) == "H2O"
    assert targets.formula((4, 0, 0, 1), ("H", "O", "N", "C")) == "CH4"
    assert targets.parse_formula("HOH", ("H", "O")) == (2, 1)  # repeats are summed


def test_parse_atoms_reads_symbols_that_are_not_elements_verbatim():
    assert chemistry.parse_atoms("A12B", ["A1", "B"]) == [("A1", 2), ("B", 1)]
    assert chemistry.parse_atoms("HHe2", ["H", "He"]) == [("H", 1), ("He", 2)]


@pytest.mark.parametrize("text, match", [
    ("H2Xe", r"unknown symbol 'Xe'; fix: use one of H, O"),
    ("H0O", r"expected positive counts, found H0"),
    ("h2o", r"found 'h2o' at position 0"),
    ("H2O+", r"found '\+' at position 3"),
])
def test_parse_atoms_errors_say_what_and_where(text, match):
    with pytest.raises(ValueError, match=match):
        chemistry.parse_atoms(text, ["H", "O"])


def test_formula_refuses_bad_counts():
    with pytest.raises(ValueError, match="non-negative integer counts"):
        chemistry.formula({"H": -1})
    with pytest.raises(ValueError, match="at least one positive count"):
        chemistry.formula({"H": 0})
