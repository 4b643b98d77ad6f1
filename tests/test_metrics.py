"""Tests for swarm_chem_env.metrics: hand-built states with golden numbers worked out by hand,
the directed-bond subtleties of spec §4, input validation, and a property test against a plain
Python transcription of the authors' metric loops."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm_chem_env.metrics import (
    bond_graph_is_mutual,
    census,
    formula,
    molecule_labels,
    saturation_by_species,
    swarm_metrics,
)

H, O, N, C = 0, 1, 2, 3
SYMBOLS = ("H", "O", "N", "C")
# Per-type total capacity (bound) as in the paper's experiments: H 1, O 2, N 3, C 4.
BOUND = {H: 1, O: 2, N: 3, C: 4}


def make_state(species, lists, n_types=4, bound=None, velocities=None):
    """Arrays in the layout of ``SwarmState`` (swarm_chem_env/state.py) from per-robot partner
    lists (split by partner type).

    ``bounded`` is derived as the simulator derives it: bond_counts.sum() == bound.
    """
    species = np.asarray(species, dtype=np.int32)
    n = len(species)
    per_type = [
        [[j for j in lists[i] if species[j] == k] for k in range(n_types)] for i in range(n)
    ]
    m = max([1] + [len(lst) for row in per_type for lst in row])
    bonds = np.full((n, n_types, m), -1, dtype=np.int32)
    counts = np.zeros((n, n_types), dtype=np.int32)
    for i in range(n):
        for k in range(n_types):
            counts[i, k] = len(per_type[i][k])
            bonds[i, k, : counts[i, k]] = per_type[i][k]
    if bound is None:
        bound = np.array([BOUND[int(t)] for t in species], dtype=np.int32)
    bound = np.asarray(bound, dtype=np.int32)
    bounded = counts.sum(axis=1) == bound
    if velocities is None:
        velocities = np.zeros((n, 2))
    return dict(
        species=species,
        bonds=bonds,
        bond_counts=counts,
        bounded=bounded,
        bound=bound,
        velocities=np.asarray(velocities, dtype=np.float64),
    )


def metrics_of(s):
    return swarm_metrics(s["velocities"], s["bonds"], s["bond_counts"], s["bounded"], s["bound"])


def census_of(s, symbols=SYMBOLS):
    return census(s["species"], s["bonds"], s["bond_counts"], s["bounded"], symbols)


def labels_of(s):
    return molecule_labels(s["bonds"], s["bond_counts"], s["bounded"])


# ------------------------------------------------------------------------------------------
# Hand-built molecules
# ------------------------------------------------------------------------------------------


def test_water_molecule():
    # robot 0 = O bonded to H 1 and H 2; all bonds mutual, everyone saturated.
    s = make_state([O, H, H], [[1, 2], [0], [0]])
    assert s["bounded"].all()
    _, remaining, molecules = metrics_of(s)
    assert remaining == 0
    assert molecules == 1
    assert census_of(s) == {"H2O": 1}
    labels, is_mol = labels_of(s)
    assert labels.dtype == np.int32 and labels.tolist() == [0, 0, 0]
    assert is_mol.dtype == np.bool_ and is_mol.tolist() == [True]
    assert bond_graph_is_mutual(s["bonds"], s["bond_counts"]) == 1.0


def test_hydrogen_pair():
    s = make_state([H, H], [[1], [0]])
    assert metrics_of(s)[1:] == (0, 1)
    assert census_of(s) == {"H2": 1}


def test_methane():
    # C (type 3) at id 0 with four H; S = 4 so the bond arrays have a list per type.
    s = make_state([C, H, H, H, H], [[1, 2, 3, 4], [0], [0], [0], [0]])
    assert metrics_of(s)[1:] == (0, 1)
    assert census_of(s) == {"CH4": 1}


def test_census_order_and_mixture():
    # Two H2O (ids 0-2, 3-5), one H2 (6-7) and an unsaturated O with one H (8-9).
    lists = [[1, 2], [0], [0], [4, 5], [3], [3], [7], [6], [9], [8]]
    s = make_state([O, H, H, O, H, H, H, H, O, H], lists)
    _, remaining, molecules = metrics_of(s)
    assert remaining == 1  # the last O holds 1 of 2
    assert molecules == 3
    c = census_of(s)
    assert list(c.items()) == [("H2O", 2), ("H2", 1)]
    labels, is_mol = labels_of(s)
    assert labels.tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 3, 3]
    assert is_mol.tolist() == [True, True, True, False]


def test_census_ties_sorted_by_formula():
    # One H2O (ids 0-2) after one H2 (ids 3-4): equal counts -> alphabetical formula.
    s = make_state([O, H, H, H, H], [[1, 2], [0], [0], [4], [3]])
    assert list(census_of(s).items()) == [("H2", 1), ("H2O", 1)]


def test_census_pools_types_with_same_symbol():
    # Two species types that share the symbol "H": an H-H pair across the two types is "H2".
    s = make_state([0, 1], [[1], [0]], n_types=2, bound=[1, 1])
    assert census_of(s, symbols=("H", "H")) == {"H2": 1}


def test_census_compiled_codes_equal_the_group_by_group_tally(monkeypatch):
    # metrics.census counts integer-coded compositions in one compiled pass; the Python tally
    # (the fallback when the codes would overflow int64) must give the same dict, order included
    from swarm_chem_env import Simulator, load_config
    from swarm_chem_env import metrics as M

    for preset in ("water", "polyamines", "oxocarbon"):
        cfg = load_config(preset)
        sim = Simulator(cfg, seed=2)
        for t in range(201):
            sim.step()
            if t in (0, 1, 60, 200):
                st_ = sim.state
                args = (st_.species, st_.bonds, st_.bond_counts, st_.bounded, cfg.symbols)
                fast = census(*args)
                slow = M._census_by_groups(*args)
                assert list(fast.items()) == list(slow.items()), (preset, t)
                assert sum(fast.values()) == sim.metrics().molecules
    # the overflow guard: too many robots or types for int64 codes -> the Python tally
    assert M.census_codes_fit(180, 4) and not M.census_codes_fit(10**6, 4)
    s = make_state([O, H, H, H, H], [[1, 2], [0], [0], [4], [3]])
    calls = []
    monkeypatch.setattr(M, "census_codes_fit", lambda n, k: calls.append((n, k)) or False)
    assert list(census_of(s).items()) == [("H2", 1), ("H2O", 1)] and calls == [(5, 4)]


# ------------------------------------------------------------------------------------------
# Directed-bond subtleties (spec §4)
# ------------------------------------------------------------------------------------------


def test_one_sided_bond_counts_in_remaining_and_blocks_molecule():
    # H0 lists H1; H1 lists nothing. H0 saturated (1/1), H1 not (0/1).
    s = make_state([H, H], [[1], []])
    assert s["bounded"].tolist() == [True, False]
    _, remaining, molecules = metrics_of(s)
    assert remaining == 1  # one-sided bond: counted once (H1's open slot)
    assert molecules == 0  # start 0 reaches 1, which is unsaturated
    assert census_of(s) == {}
    assert bond_graph_is_mutual(s["bonds"], s["bond_counts"]) == 0.0


def test_missing_mutual_bond_counts_twice():
    s = make_state([H, H], [[], []])
    assert metrics_of(s)[1:] == (2, 0)


def test_visited_set_is_global():
    # H0 lists nothing (unsaturated), H1 lists H0 (saturated).
    # Start 0 -> {0}: not a molecule. Start 1 reaches 0, already visited by the earlier start:
    # not added, no merge -> {1}, all saturated -> counts. A merging traversal ({0, 1}) would
    # give 0. The mirror-image graph (H0 -> H1) gives 0: the count depends on robot ids.
    s = make_state([H, H], [[], [0]])
    assert metrics_of(s)[1:] == (1, 1)
    labels, is_mol = labels_of(s)
    assert labels.tolist() == [0, 1]
    assert is_mol.tolist() == [False, True]
    assert census_of(s) == {"H": 1}

    mirror = make_state([H, H], [[1], []])
    assert metrics_of(mirror)[2] == 0


def test_later_start_does_not_merge_into_saturated_molecule():
    # Ids 0-2: a saturated H2O. H3 (saturated) lists O0 one-sidedly; O0 already holds two H.
    # Start 0 -> {0, 1, 2}: molecule. Start 3 reaches only visited robot 0 -> {3}: molecule.
    # Two "molecules" from 4 robots (a merging traversal would count 1).
    s = make_state([O, H, H, H], [[1, 2], [0], [0], [0]])
    assert metrics_of(s)[1:] == (0, 2)
    assert census_of(s) == {"H2O": 1, "H": 1}


def test_outgoing_edges_only():
    # H2 lists O0 but O0's lists do not contain 2: from start 0 we reach {0, 1} only; O0 holds
    # 1 of 2 -> not saturated. Start 2 -> {2} (0 already visited), H2 saturated -> counts.
    s = make_state([O, H, H], [[1], [0], [0]])
    assert s["bounded"].tolist() == [False, True, True]
    _, remaining, molecules = metrics_of(s)
    assert remaining == 1
    assert molecules == 1
    labels, _ = labels_of(s)
    assert labels.tolist() == [0, 0, 1]


# ------------------------------------------------------------------------------------------
# Velocity error golden values
# ------------------------------------------------------------------------------------------


def test_velocity_error_water_golden():
    # O0 v=(1,0); H1, H2 v=(0,0); all mutual.
    # O0: G={0,1,2}, mean=(1/3,0); norms 2/3, 1/3, 1/3 -> e_0 = (4/3)/3 = 4/9.
    # H1: G={1,0}, mean=(1/2,0); norms 1/2, 1/2 -> e_1 = 1/2.  H2 likewise e_2 = 1/2.
    # error = (4/9 + 1/2 + 1/2) / 3 = (13/9) / 3 = 13/27.
    s = make_state([O, H, H], [[1, 2], [0], [0]], velocities=[(1, 0), (0, 0), (0, 0)])
    assert metrics_of(s)[0] == pytest.approx(13 / 27, rel=1e-12)


def test_velocity_error_pair_and_unbonded_robots_count_in_n():
    # H0 v=(3,0) <-> H1 v=(0,4): mean (1.5, 2); both deviations (±1.5, ∓2) have norm 2.5
    # -> e_0 = e_1 = (2.5 + 2.5)/2 = 2.5. Two unbonded robots: e = 0, but n = 4.
    # error = (2.5 + 2.5 + 0 + 0) / 4 = 1.25.
    v = [(3, 0), (0, 4), (-7, 1), (2, 2)]
    s = make_state([H, H, H, H], [[1], [0], [], []], velocities=v)
    assert metrics_of(s)[0] == pytest.approx(1.25, rel=1e-12)


def test_velocity_error_one_sided_bond():
    # H0 v=(2,0) lists H1 v=(0,0); H1 lists nothing.
    # e_0: mean (1,0), norms 1, 1 -> 1.  e_1: G={1} -> 0.  error = 1/2.
    s = make_state([H, H], [[1], []], velocities=[(2, 0), (0, 0)])
    assert metrics_of(s)[0] == pytest.approx(0.5, rel=1e-12)


def test_unbonded_swarm_has_zero_velocity_error():
    rng = np.random.default_rng(7)
    s = make_state([H] * 5, [[]] * 5, velocities=rng.uniform(-4.5, 4.5, (5, 2)))
    err, remaining, molecules = metrics_of(s)
    assert err == 0.0
    assert (remaining, molecules) == (5, 0)


# ------------------------------------------------------------------------------------------
# Formula formatting, diagnostics
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("counts", "expected"),
    [
        ({"C": 2, "H": 8, "N": 2}, "C2H8N2"),
        ({"N": 2, "H": 8, "C": 2}, "C2H8N2"),
        ({"O": 4}, "O4"),
        ({"H": 2, "O": 1}, "H2O"),
        ({"O": 1, "H": 2}, "H2O"),
        ({"C": 1, "O": 2}, "CO2"),
        ({"C": 1, "H": 4}, "CH4"),
        ({"C": 2, "O": 4}, "C2O4"),
        ({"H": 2}, "H2"),
        ({"N": 1, "H": 3}, "H3N"),  # no carbon: strictly alphabetical
        ({"H": 2, "O": 1, "N": 0}, "H2O"),  # zero counts dropped
    ],
)
def test_formula_hill_order(counts, expected):
    assert formula(counts) == expected


@pytest.mark.parametrize("bad", [{}, {"H": 0}, {"H": -1}, {"": 2}, {"H": 1.5}])
def test_formula_rejects_bad_counts(bad):
    with pytest.raises(ValueError, match="expected"):
        formula(bad)


def test_saturation_by_species():
    sat = saturation_by_species([0, 0, 1], [True, False, True], 3)
    assert sat.dtype == np.float64 and sat.shape == (3,)
    assert sat[0] == 0.5 and sat[1] == 1.0 and math.isnan(sat[2])


def test_bond_graph_is_mutual_fraction():
    # 0 <-> 1 mutual (2 directed bonds), 2 -> 3 one-sided: 2 of 3 directed bonds are mutual.
    s = make_state([H, H, H, H], [[1], [0], [3], []])
    assert bond_graph_is_mutual(s["bonds"], s["bond_counts"]) == pytest.approx(2 / 3)
    empty = make_state([H, H], [[], []])
    assert math.isnan(bond_graph_is_mutual(empty["bonds"], empty["bond_counts"]))


def test_accepts_other_integer_dtypes_and_lists():
    s = make_state([O, H, H], [[1, 2], [0], [0]], velocities=[(1, 0), (0, 0), (0, 0)])
    out = swarm_metrics(
        s["velocities"].tolist(),
        s["bonds"].astype(np.int64),
        s["bond_counts"].astype(np.int16),
        s["bounded"].astype(np.int8),
        s["bound"].tolist(),
    )
    assert out[1:] == (0, 1)
    assert out[0] == pytest.approx(13 / 27)
    assert isinstance(out[0], float) and type(out[1]) is int and type(out[2]) is int


# ------------------------------------------------------------------------------------------
# Input validation
# ------------------------------------------------------------------------------------------


def _water():
    return make_state([O, H, H], [[1, 2], [0], [0]])


@pytest.mark.parametrize(
    ("field", "value", "pattern"),
    [
        ("bonds", np.zeros((3, 4), dtype=np.int32), r"bonds: expected a 3-D .*\(n, S, M\)"),
        ("bonds", np.zeros((3, 4, 2)), r"bonds: expected an integer array"),
        ("bond_counts", np.zeros((3, 3), dtype=np.int32), r"bond_counts: expected shape"),
        ("velocities", np.zeros((3, 4)),
         r"velocities: expected shape \(n, 2\) or \(n, 3\) with n = 3"),
        ("bounded", np.ones(4, dtype=bool), r"bounded: expected shape \(n,\) = \(3,\)"),
        ("bounded", np.ones(3), r"bounded: expected a boolean array"),
        ("bound", np.ones((3, 1), dtype=np.int32), r"bound: expected shape \(n,\)"),
        ("bound", -np.ones(3, dtype=np.int32), r"bound: expected non-negative"),
    ],
)
def test_swarm_metrics_validation(field, value, pattern):
    s = _water()
    s[field] = value
    with pytest.raises(ValueError, match=pattern) as info:
        metrics_of(s)
    assert "fix:" in str(info.value) and "found" in str(info.value)


def test_bad_bond_ids_and_counts_are_rejected():
    s = _water()
    s["bonds"][0, H, 1] = 7  # id out of range inside the valid part of the list
    with pytest.raises(ValueError, match=r"bonds: expected robot ids in \[0, n = 3\)"):
        metrics_of(s)
    s = _water()
    s["bond_counts"][0, H] = 5  # exceeds M = 2
    with pytest.raises(ValueError, match=r"bond_counts: expected values in \[0, M = 2\]"):
        metrics_of(s)
    s = _water()
    s["bonds"][1, O, 0] = -1  # padding where bond_counts says a valid entry is
    with pytest.raises(ValueError, match="bonds: expected robot ids"):
        labels_of(s)


def test_census_validation():
    s = _water()
    with pytest.raises(ValueError, match=r"symbols: expected 4 non-empty chemical symbols"):
        census_of(s, symbols=("H", "O"))
    s["species"] = np.array([1, 0, 9], dtype=np.int32)
    with pytest.raises(ValueError, match=r"species: expected type indices in \[0, 4\)"):
        census_of(s)
    with pytest.raises(ValueError, match=r"n_species: expected a positive integer"):
        saturation_by_species([0], [True], 0)


# ------------------------------------------------------------------------------------------
# Property test against a plain transcription of the authors' loops
# ------------------------------------------------------------------------------------------


def reference_metrics(velocities, lists, bound, bounded):
    """The three metrics with Python lists and sets, following spec §4 literally."""
    n = len(lists)
    error = 0.0
    for i in range(n):
        group = [i] + lists[i]
        mean = sum(velocities[k] for k in group) / len(group)
        error += sum(float(np.hypot(*(velocities[k] - mean))) for k in group) / len(group)
    error /= n
    remaining = sum(int(bound[i]) - len(lists[i]) for i in range(n))
    visited: set[int] = set()
    molecules = 0
    for start in range(n):
        if start in visited:
            continue
        visited.add(start)
        members, frontier = [start], [start]
        while frontier:
            u = frontier.pop()
            for w in lists[u]:
                if w not in visited:
                    visited.add(w)
                    members.append(w)
                    frontier.append(w)
        molecules += all(bounded[k] for k in members)
    return error, remaining, molecules


@st.composite
def random_swarms(draw):
    """Random directed bond graphs that respect per-type orbitals and the total bound."""
    n_types = draw(st.integers(1, 3))
    orbitals = [[draw(st.integers(0, 2)) for _ in range(n_types)] for _ in range(n_types)]
    bound_t = [draw(st.integers(1, max(1, sum(orb)))) for orb in orbitals]
    n = draw(st.integers(1, 9))
    species = draw(st.lists(st.integers(0, n_types - 1), min_size=n, max_size=n))
    lists = []
    for i in range(n):
        room = bound_t[species[i]]
        mine = []
        for k in range(n_types):
            candidates = [j for j in range(n) if j != i and species[j] == k]
            cap = min(orbitals[species[i]][k], room, len(candidates))
            take = draw(st.integers(0, cap))
            chosen = draw(st.permutations(candidates))[:take]
            mine += chosen
            room -= take
        lists.append(mine)
    vel = draw(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=n, max_size=n))
    bound = [bound_t[t] for t in species]
    return make_state(species, lists, n_types=n_types, bound=bound, velocities=vel), lists


@settings(max_examples=150, deadline=None)
@given(random_swarms())
def test_metrics_match_reference_and_invariants(case):
    s, lists = case
    # The code walks bond lists type by type; make_state regrouped `lists` that way.
    n_types = s["bonds"].shape[1]
    flat = [
        [int(j) for k in range(n_types) for j in s["bonds"][i, k, : s["bond_counts"][i, k]]]
        for i in range(len(lists))
    ]
    assert [sorted(f) for f in flat] == [sorted(lst) for lst in lists]
    error, remaining, molecules = metrics_of(s)
    ref_error, ref_remaining, ref_molecules = reference_metrics(
        s["velocities"], flat, s["bound"], s["bounded"]
    )
    assert error == pytest.approx(ref_error, rel=1e-12, abs=1e-12)
    assert remaining == ref_remaining
    assert molecules == ref_molecules

    assert remaining == int((s["bound"] - s["bond_counts"].sum(axis=1)).sum()) >= 0
    labels, is_mol = labels_of(s)
    assert molecules == int(is_mol.sum())
    assert labels.min() == 0 and labels.max() == len(is_mol) - 1
    # groups are numbered by their (lowest-id) starting robot
    first_seen = [int(np.flatnonzero(labels == g)[0]) for g in range(len(is_mol))]
    assert first_seen == sorted(first_seen)
    for g in range(len(is_mol)):
        assert is_mol[g] == bool(s["bounded"][labels == g].all())

    symbols = ("H", "O", "C")[: s["bonds"].shape[1]]
    assert sum(census_of(s, symbols=symbols).values()) == molecules
    mutual = bond_graph_is_mutual(s["bonds"], s["bond_counts"])
    assert math.isnan(mutual) or 0.0 <= mutual <= 1.0
