"""Tests for swarm_chem_env.design.targets: hand-built bond graphs with golden scores worked out
by hand (in the comments), the molecule definition's edge cases, the degree-multiset claim on
every small connected graph, and the parsers' error messages."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from swarm_chem_env.design.targets import (
    SHAPE_CODES,
    FormulaTarget,
    MixtureTarget,
    Molecule,
    ShapeTarget,
    composition_fits,
    composition_similarity,
    formula,
    molecules,
    multiset_jaccard,
    parse_formula,
    parse_target,
    score,
    target_counts,
)

H, O, N, C = 0, 1, 2, 3
SYMBOLS = ("H", "O", "N", "C")
VALENCE = {H: 1, O: 2, N: 3, C: 4}


def make_state(species, edges=(), one_sided=(), bound=None, n_types=4):
    """State arrays from an edge list.

    ``edges``: mutual bonds (i, j) (each robot lists the other); ``one_sided``: (i, j) with i
    listing j only. ``bound``: per-robot valence (default: the type's VALENCE); ``bounded`` is
    derived as the simulator derives it, number of entries == valence.
    """
    species = np.asarray(species, dtype=np.int32)
    n = species.shape[0]
    lists: list[list[int]] = [[] for _ in range(n)]
    for i, j in edges:
        lists[i].append(j)
        lists[j].append(i)
    for i, j in one_sided:
        lists[i].append(j)
    m = max([1] + [len(x) for x in lists])
    bonds = np.full((n, n_types, m), -1, dtype=np.int32)
    counts = np.zeros((n, n_types), dtype=np.int32)
    for i in range(n):
        for j in lists[i]:
            k = species[j]
            bonds[i, k, counts[i, k]] = j
            counts[i, k] += 1
    if bound is None:
        bound = [VALENCE[int(t)] for t in species]
    bounded = counts.sum(axis=1) == np.asarray(bound)
    return species, bonds, counts, bounded


def water_edges(o, h1, h2):
    return [(o, h1), (o, h2)]


def score_of(target, state, symbols=SYMBOLS, **kw):
    return score(target, *state, symbols, **kw)


def mol_from_graph(g: nx.Graph, n_types=1) -> Molecule:
    """A Molecule from a bare graph (all robots of type 0), for shape-only checks."""
    g = nx.convert_node_labels_to_integers(g)
    nx.set_node_attributes(g, 0, "species")
    comp = (g.number_of_nodes(),) + (0,) * (n_types - 1)
    return Molecule(tuple(sorted(g.nodes)), comp, g)


# --------------------------------------------------------------------------------------------
# Molecules
# --------------------------------------------------------------------------------------------


def test_water_molecule_and_a_free_hydrogen():
    # H0–O1–H2 mutual and saturated (H valence 1, O valence 2); H3 unbonded.
    state = make_state([H, O, H, H], water_edges(1, 0, 2))
    mols = molecules(*state)
    assert len(mols) == 1
    m = mols[0]
    assert m.members == (0, 1, 2)
    assert m.composition == (2, 1, 0, 0)
    assert sorted(m.graph.edges) == [(0, 1), (1, 2)]
    assert nx.get_node_attributes(m.graph, "species") == {0: H, 1: O, 2: H}
    assert m.size == 3 and m.n_bonds == 2 and m.degrees() == (2, 1, 1)
    # exact = 3 of 4 robots in a matching molecule = 0.75; graded the same (similarity 1).
    s = score_of("H2O", state)
    assert s.exact == pytest.approx(0.75)
    assert s.graded == pytest.approx(0.75)
    assert s.n_molecules == 1 and s.census == {"H2O": 1} and s.n_robots == 4


def test_one_sided_bond_keeps_its_owner_component_out():
    # H0–O1 mutual; O1 -> H2 one-sided (O1 saturated with 2 entries); H2–H3 mutual.
    # Every robot is saturated. Mutual components: {0, 1} and {2, 3}. O1 has an unreciprocated
    # entry, so {0, 1} is no molecule; H2 is only the *target* of a one-sided bond, its own
    # list (H3) is reciprocated, so {2, 3} is an H2 molecule.
    state = make_state([H, O, H, H], edges=[(0, 1), (2, 3)], one_sided=[(1, 2)])
    assert state[3].all()
    mols = molecules(*state)
    assert [m.members for m in mols] == [(2, 3)]
    assert score_of("H2", state).exact == pytest.approx(0.5)  # 2 of 4 robots
    # H2 lacks oxygen: similarity to H2O is 0, so graded is 0 too.
    s = score_of("H2O", state)
    assert (s.exact, s.graded) == (0.0, 0.0)
    assert s.census == {"H2": 1}


def test_same_component_without_the_one_sided_bond_counts():
    # Control for the test above: H0–O1–H2 fully mutual (a water), H3 free.
    state = make_state([H, O, H, H], edges=[(0, 1), (1, 2)])
    assert [m.members for m in molecules(*state)] == [(0, 1, 2)]


def test_unsaturated_component_is_not_a_molecule():
    # H0–O1 mutual only: O holds 1 of its 2 bonds.
    state = make_state([H, O], edges=[(0, 1)])
    assert not state[3][1]
    assert molecules(*state) == []
    s = score_of("H2O", state)
    assert (s.exact, s.graded, s.n_molecules, s.census) == (0.0, 0.0, 0, {})


def test_isolated_robot_is_never_a_molecule_even_if_flagged_saturated():
    species, bonds, counts, _ = make_state([H, H])
    assert molecules(species, bonds, counts, np.array([True, True])) == []


def test_several_molecules_sorted_by_lowest_member():
    # H5–O4–H3 and H0–O2–H1: two waters; a pair H6–H7 (H2).
    state = make_state([H, H, O, H, O, H, H, H], edges=[(0, 2), (1, 2), (3, 4), (4, 5), (6, 7)])
    mols = molecules(*state)
    assert [m.members for m in mols] == [(0, 1, 2), (3, 4, 5), (6, 7)]
    assert score_of("H2O", state).census == {"H2O": 2, "H2": 1}


# --------------------------------------------------------------------------------------------
# Formulas
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "comp, text",
    [
        ((2, 1, 0, 0), "H2O"),
        ((4, 0, 0, 1), "CH4"),
        ((8, 0, 2, 2), "C2H8N2"),
        ((0, 2, 0, 1), "CO2"),
        ((4, 0, 2, 0), "H4N2"),  # no carbon: all alphabetical
        ((0, 1, 1, 0), "NO"),
        ((2, 2, 0, 0), "H2O2"),
    ],
)
def test_formula_hill_order_and_round_trip(comp, text):
    assert formula(comp, SYMBOLS) == text
    assert parse_formula(text, SYMBOLS) == comp


def test_formula_pools_types_sharing_a_symbol():
    assert formula((1, 2), ("O", "O")) == "O3"


def test_parse_formula_any_order_and_repeats():
    assert parse_formula("OH2", SYMBOLS) == (2, 1, 0, 0)
    assert parse_formula("HOH", SYMBOLS) == (2, 1, 0, 0)


@pytest.mark.parametrize(
    "text, match",
    [
        ("H2Xe", r"unknown symbol 'Xe'.*H, O, N, C"),
        ("h2o", r"capital letter"),
        ("H0", r"positive counts"),
        ("", r"empty"),
        ("H2 O", r"found ' O'"),
    ],
)
def test_parse_formula_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse_formula(text, SYMBOLS)


def test_parse_formula_rejects_ambiguous_symbol():
    with pytest.raises(ValueError, match=r"'O' shared by types \[0, 1\]"):
        parse_formula("O2", ("O", "O"))


def test_formula_errors():
    with pytest.raises(ValueError, match="at least one positive count"):
        formula((0, 0, 0, 0), SYMBOLS)
    with pytest.raises(ValueError, match="expected 4 counts"):
        formula((1, 2), SYMBOLS)


# --------------------------------------------------------------------------------------------
# Similarities
# --------------------------------------------------------------------------------------------


def test_multiset_jaccard_by_hand():
    # {1, 1, 2, 2, 2, 2} vs {2 x 6}: min 0 + 4, max 2 + 6 -> 4 / 8
    assert multiset_jaccard([1, 1, 2, 2, 2, 2], [2] * 6) == pytest.approx(0.5)
    assert multiset_jaccard({"a": 2}, {"a": 2}) == 1.0
    assert multiset_jaccard([], []) == 1.0


def test_composition_similarity_by_hand():
    # H2O2 vs H2O: min 2 + 1 = 3, max 2 + 2 = 4
    assert composition_similarity((2, 2, 0, 0), (2, 1, 0, 0)) == pytest.approx(0.75)
    # H2 lacks the O of H2O: 0 although the Jaccard index would be 2/3
    assert composition_similarity((2, 0, 0, 0), (2, 1, 0, 0)) == 0.0
    # the molecule may have extra types: CH4 vs H4 (target without C) = 4 / 5
    assert composition_similarity((4, 0, 0, 1), (4, 0, 0, 0)) == pytest.approx(0.8)


# --------------------------------------------------------------------------------------------
# Shapes
# --------------------------------------------------------------------------------------------

CO = ("C", "O")  # two types: 0 carbon, 1 oxygen
SC, SO = 0, 1
RING_SPECIES = [SC, SO, SO, SC, SO, SO]


def ring_and_chain_state():
    """Robots 0–5: a 6-ring C–O–O–C–O–O; robots 6–11: a 6-chain with the same species.

    Every robot of the ring has valence 2; the chain's two ends valence 1 (as if of a
    one-bond type), so all twelve are saturated. Both molecules are C2O4.
    """
    ring = [(i, (i + 1) % 6) for i in range(6)]
    chain = [(6 + i, 7 + i) for i in range(5)]
    bound = [2] * 6 + [1, 2, 2, 2, 2, 1]
    return make_state(RING_SPECIES * 2, ring + chain, bound=bound, n_types=2)


@pytest.mark.parametrize(
    "target, exact, graded",
    [
        # ring matches; the chain's degrees {1, 1, 2, 2, 2, 2} vs {2 x 6}: 4/8 = 0.5
        # exact = 6/12, graded = (6 * 1 + 6 * 0.5) / 12 = 0.75
        ("ring:6", 0.5, 0.75),
        # symmetric: the chain matches, the ring scores 4/8
        ("chain:6", 0.5, 0.75),
        # both molecules are C2O4
        ("C2O4", 1.0, 1.0),
        # label satisfied: same as ring:6
        ("ring:6[C2O4]", 0.5, 0.75),
        # label C3O3: composition J = (2 + 3) / (3 + 4) = 5/7; ring 1 * 5/7, chain 0.5 * 5/7
        # exact 0; graded = (6 * 5/7 + 6 * 5/14) / 12 = 15/28
        ("ring:6[C3O3]", 0.0, 15 / 28),
        # chain:4 {1, 1, 2, 2}: ring {2 x 6} -> 2 / (6 + 2) = 1/4; 6-chain -> (2 + 2) / (2 + 4)
        # = 2/3; graded = (6/4 + 6 * 2/3) / 12 = 11/24
        ("chain:4", 0.0, 11 / 24),
    ],
)
def test_ring_versus_chain(target, exact, graded):
    s = score_of(target, ring_and_chain_state(), CO)
    assert s.exact == pytest.approx(exact)
    assert s.graded == pytest.approx(graded)
    assert s.n_molecules == 2 and s.census == {"C2O4": 2}


def test_ring_and_chain_molecules():
    mols = molecules(*ring_and_chain_state())
    ring, chain = mols
    assert ring.members == tuple(range(6)) and chain.members == tuple(range(6, 12))
    assert ShapeTarget("ring", 6, CO).matches(ring)
    assert not ShapeTarget("ring", 6, CO).matches(chain)
    assert ShapeTarget("chain", 6, CO).matches(chain)
    assert not ShapeTarget("chain", 6, CO).matches(ring)
    assert not ShapeTarget("ring", 6, CO, label="C3O3").matches(ring)


def test_star_methane():
    # C0 bonded to H1..H4 (C valence 4, H valence 1): CH4, a star of 5.
    state = make_state([C, H, H, H, H], [(0, 1), (0, 2), (0, 3), (0, 4)])
    (m,) = molecules(*state)
    assert ShapeTarget("star", 5, SYMBOLS).matches(m)
    assert FormulaTarget("CH4", SYMBOLS).matches(m)
    assert score_of("star:5", state).exact == 1.0
    assert score_of("star:5[CH4]", state).exact == 1.0
    # chain:5 {1, 1, 2, 2, 2} vs the star {4, 1, 1, 1, 1}: min 2, max 1 + 4 + 3 = 8 -> 0.25
    s = score_of("chain:5", state)
    assert (s.exact, s.graded) == (0.0, pytest.approx(0.25))
    # label C2H3 vs CH4: min 1 + 3 = 4, max 2 + 4 = 6 -> 2/3 (shape matches, label does not)
    s = score_of("star:5[C2H3]", state)
    assert (s.exact, s.graded) == (0.0, pytest.approx(2 / 3))
    # star:4 {3, 1, 1, 1} vs {4, 1, 1, 1, 1}: min 3, max 1 + 4 + 1 = 6 -> 0.5
    assert score_of("star:4", state).graded == pytest.approx(0.5)


def test_water_is_chain3_and_star3():
    (m,) = molecules(*make_state([H, O, H], water_edges(1, 0, 2)))
    assert ShapeTarget("chain", 3, SYMBOLS).matches(m)
    assert ShapeTarget("star", 3, SYMBOLS).matches(m)
    assert not ShapeTarget("ring", 3, SYMBOLS).matches(m)
    # ring:3 {2, 2, 2} vs {2, 1, 1}: 1 / (3 + 2) = 0.2
    assert ShapeTarget("ring", 3, SYMBOLS).similarity(m) == pytest.approx(0.2)


def _connected_atlas_graphs():
    return [g for g in nx.graph_atlas_g()[1:] if g.number_of_nodes() >= 2 and nx.is_connected(g)]


def test_degree_similarity_is_one_iff_isomorphic_on_all_small_connected_graphs():
    # Every connected graph of 2..7 nodes (1 + 2 + 6 + 21 + 112 + 853 = 995 graphs) against
    # every shape of its size.
    graphs = _connected_atlas_graphs()
    assert len(graphs) == 995
    n_match = 0
    for g in graphs:
        m = mol_from_graph(g)
        n = g.number_of_nodes()
        for kind, lo in (("ring", 3), ("chain", 2), ("star", 3)):
            if n < lo:
                continue
            t = ShapeTarget(kind, n, ("X",))
            iso = nx.is_isomorphic(g, t.template)
            assert t.matches(m) == iso
            assert (t.similarity(m) == 1.0) == iso, (kind, n, sorted(g.edges))
            n_match += iso
    # one ring per n >= 3 (5), one chain per n >= 2 (6), one star per n >= 3 (5)
    assert n_match == 16


def test_degree_claim_needs_connectivity():
    # Two disjoint triangles have the degree multiset of ring:6 but are not a 6-ring; molecules
    # are connected components, so this cannot come out of molecules().
    m = mol_from_graph(nx.disjoint_union(nx.cycle_graph(3), nx.cycle_graph(3)))
    t = ShapeTarget("ring", 6, ("X",))
    assert t.similarity(m) == 1.0 and not t.matches(m)


def test_star3_is_chain3_template():
    assert nx.is_isomorphic(ShapeTarget("star", 3, ("X",)).template,
                            ShapeTarget("chain", 3, ("X",)).template)


# --------------------------------------------------------------------------------------------
# Mixtures
# --------------------------------------------------------------------------------------------


def mixture_state():
    """Four waters (12 robots), one H–O–O–H (4), one H–O–O–O–H (5): n = 21."""
    species, edges = [], []

    def add(sp, bonds):
        base = len(species)
        species.extend(sp)
        edges.extend((base + a, base + b) for a, b in bonds)

    for _ in range(4):
        add([H, O, H], [(0, 1), (1, 2)])
    add([H, O, O, H], [(0, 1), (1, 2), (2, 3)])
    add([H, O, O, O, H], [(0, 1), (1, 2), (2, 3), (3, 4)])
    return make_state(species, edges)


def test_mixture_overfilled_component_is_capped():
    # x_H2O = 12/21 > 0.5 -> capped at 0.5; x_H2O2 = 4/21. exact = 0.5 + 4/21 = 29/42.
    # H2O3: similarity to H2O = (2 + 1)/(2 + 3) = 0.6, to H2O2 = (2 + 2)/(2 + 3) = 0.8 ->
    # assigned to H2O2. g_H2O = 12/21 -> 0.5, g_H2O2 = (4 + 5 * 0.8)/21 = 8/21.
    # graded = 0.5 + 8/21 = 37/42.
    s = score_of({"H2O": 0.5, "H2O2": 0.5}, mixture_state())
    assert s.exact == pytest.approx(29 / 42)
    assert s.graded == pytest.approx(37 / 42)
    assert s.exact_by_component == pytest.approx((12 / 21, 4 / 21))
    assert s.graded_by_component == pytest.approx((12 / 21, 8 / 21))
    assert s.census == {"H2O": 4, "H2O2": 1, "H2O3": 1}
    # The same target as a string, weights in another order of components.
    s2 = score_of("H2O2:0.5,H2O:0.5", mixture_state())
    assert s2.exact == pytest.approx(29 / 42) and s2.graded == pytest.approx(37 / 42)


def test_mixture_uneven_weights():
    # weights 0.25 / 0.75: min(12/21, 0.25) + min(4/21, 0.75) = 0.25 + 4/21
    s = score_of({"H2O": 0.25, "H2O2": 0.75}, mixture_state())
    assert s.exact == pytest.approx(0.25 + 4 / 21)
    assert s.graded == pytest.approx(0.25 + 8 / 21)


def test_mixture_ties_go_to_the_first_component():
    # H2O2 vs H3O2: (2 + 2)/(3 + 2) = 0.8; vs H2O3: (2 + 2)/(2 + 3) = 0.8 -- a tie.
    (m,) = molecules(*make_state([H, O, O, H], [(0, 1), (1, 2), (2, 3)]))
    a = parse_target("H3O2:0.5,H2O3:0.5", SYMBOLS)
    b = parse_target("H2O3:0.5,H3O2:0.5", SYMBOLS)
    assert a.assign(m) == (0, pytest.approx(0.8))
    assert b.assign(m) == (0, pytest.approx(0.8))
    assert a.components[0].formula == "H3O2" and b.components[0].formula == "H2O3"


def test_mixture_overlapping_components_count_each_robot_once():
    # Two waters: each matches both H2O and chain:3. It is assigned to the first listed, so
    # x = (1, 0) and exact = min(1, 0.5) + 0 = 0.5, not 1.0.
    state = make_state([H, O, H, H, O, H], [(0, 1), (1, 2), (3, 4), (4, 5)])
    s = score_of({"H2O": 0.5, "chain:3": 0.5}, state)
    assert s.exact_by_component == (1.0, 0.0)
    assert s.exact == pytest.approx(0.5) and s.graded == pytest.approx(0.5)


def test_mixture_with_a_shape_component():
    # ring/chain state (12 robots): ring:6 and chain:6 half each -> both filled exactly.
    s = score_of("ring:6:0.5,chain:6:0.5", ring_and_chain_state(), CO)
    assert (s.exact, s.graded) == (pytest.approx(1.0), pytest.approx(1.0))
    s = score_of({"ring:6[C2O4]": 0.5, "CO2": 0.5}, ring_and_chain_state(), CO)
    # ring -> ring:6[C2O4] (1.0). The chain scores 0.5 * 1 against ring:6[C2O4] and, as C2O4
    # vs CO2, (1 + 2)/(2 + 4) = 0.5 against CO2: a tie, so it goes to the first listed.
    # g_ring = (6 + 6 * 0.5)/12 = 0.75 -> capped at 0.5; x_ring = 6/12 = 0.5; CO2 gets nothing.
    assert s.exact == pytest.approx(0.5)
    assert s.graded_by_component == pytest.approx((0.75, 0.0))
    assert s.graded == pytest.approx(0.5)


# --------------------------------------------------------------------------------------------
# Exclusion (anchors)
# --------------------------------------------------------------------------------------------


def test_exclude_anchors_from_n():
    # Bridge-like: X0–C1–O2–O3–C4–X5 (anchors X valence 1, C and O valence 2), O6, O7 free.
    sym = ("O", "C", "X")
    bo, bc, bx = 0, 1, 2
    species = [bx, bc, bo, bo, bc, bx, bo, bo]
    edges = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]
    state = make_state(species, edges, bound=[1, 2, 2, 2, 2, 1, 2, 2], n_types=3)
    anchors = np.array(species) == bx
    # all 8 counted: 6/8; anchors left out: 4 of the 6 others
    assert score_of("chain:6[C2O2X2]", state, sym).exact == pytest.approx(0.75)
    s = score_of("chain:6[C2O2X2]", state, sym, exclude=anchors)
    assert s.exact == pytest.approx(4 / 6) and s.n_robots == 6
    with pytest.raises(ValueError, match="at least one counted robot"):
        score_of("chain:6", state, sym, exclude=np.ones(8, bool))
    with pytest.raises(ValueError, match="boolean mask of shape"):
        score_of("chain:6", state, sym, exclude=np.ones(8, int))


# --------------------------------------------------------------------------------------------
# Parsing targets
# --------------------------------------------------------------------------------------------


def test_parse_target_kinds_and_round_trip():
    f = parse_target("OH2", SYMBOLS)
    assert isinstance(f, FormulaTarget) and f.formula == "H2O" and f.composition == (2, 1, 0, 0)
    r = parse_target(" ring:6[O4C2] ", SYMBOLS)
    assert isinstance(r, ShapeTarget) and (r.kind, r.n, r.label) == ("ring", 6, "C2O4")
    assert r.composition == (0, 4, 0, 2)
    mix = parse_target("H2O:0.25, ring:4[H2O2]:0.75", SYMBOLS)
    assert isinstance(mix, MixtureTarget) and mix.weights == (0.25, 0.75)
    assert mix.components == (f, ShapeTarget("ring", 4, SYMBOLS, "H2O2"))
    one = parse_target("H2O:1", SYMBOLS)
    assert isinstance(one, MixtureTarget) and one.components == (f,)
    for t in (f, r, mix, parse_target("star:5", SYMBOLS), parse_target("chain:2", SYMBOLS)):
        assert parse_target(t.spec, SYMBOLS) == t
        assert parse_target(t, SYMBOLS) is t
        assert isinstance(t.describe(), str) and t.describe()
    assert hash(mix) == hash(parse_target(mix.spec, SYMBOLS))


def test_mapping_keys_may_be_targets():
    f = FormulaTarget("H2O", SYMBOLS)
    mix = parse_target({f: 0.5, "H2O2": 0.5}, SYMBOLS)
    assert mix.components[0] is f


@pytest.mark.parametrize(
    "spec, match",
    [
        ("H2Xe", r"unknown symbol 'Xe'.*H, O, N, C"),
        ("ring:2", r"robots n: expected an integer >= 3, found 2"),
        ("chain:1", r"robots n: expected an integer >= 2, found 1"),
        ("star:2", r"robots n: expected an integer >= 3, found 2"),
        ("ring:x", r"whole number of robots after 'ring:', found 'x'"),
        ("ring:", r"whole number of robots"),
        ("hex:6", r"unknown kind 'hex'"),
        ("ring:6[C2O3]", r"sum to n = 6, found 5"),
        ("ring:6[]", r"non-empty formula label"),
        ("ring:6[C2O4", r"expected a shape 'kind:n'"),
        ("ring:6[Zz6]", r"unknown symbol 'Zz'"),
        ("H2O:0.5,H2O2:0.4", r"summing to 1.*found .* summing to 0.9"),
        ("H2O:0.5,H2O2", r"found none for \['H2O2'\]"),
        ("H2O:abc", r"number as the weight of 'H2O', found 'abc'"),
        ("H2O:0,H2O2:1", r"weight > 0 for 'H2O'"),
        ("H2O:-0.5,H2O2:1.5", r"weight > 0 for 'H2O'"),
        ("H2O:0.5,OH2:0.5", r"distinct components, found 'H2O' at positions 0 and 1"),
        ("H2O:0.5,,H2O2:0.5", r"empty item"),
        ("", r"empty"),
        ("water", r"capital letter"),
        ("H2O:0.7", r"summing to 1"),
        ("H2O:nan,H2O2:0.5", r"finite weight"),
    ],
)
def test_parse_target_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        parse_target(spec, SYMBOLS)


def test_parse_target_other_errors():
    with pytest.raises(ValueError, match="non-empty mapping"):
        parse_target({}, SYMBOLS)
    with pytest.raises(ValueError, match="formula or shape strings as keys"):
        parse_target({3: 1.0}, SYMBOLS)
    with pytest.raises(ValueError, match="a number as the weight"):
        parse_target({"H2O": "half", "H2O2": 0.5}, SYMBOLS)
    with pytest.raises(ValueError, match="a number as the weight"):
        parse_target({"H2O": True}, SYMBOLS)
    with pytest.raises(ValueError, match=r"weights summing to 1"):
        parse_target({"H2O": 0.5, "H2O2": 0.5 + 1e-6}, SYMBOLS)
    # within the tolerance
    assert isinstance(parse_target({"H2O": 0.5, "H2O2": 0.5 + 1e-12}, SYMBOLS), MixtureTarget)
    with pytest.raises(ValueError, match="expected a string"):
        parse_target(3, SYMBOLS)
    with pytest.raises(ValueError, match="expected the symbol table"):
        parse_target(FormulaTarget("H2O", ("H", "O")), SYMBOLS)
    with pytest.raises(ValueError, match="flatten nested mixtures"):
        inner = parse_target("H2O:0.5,H2O2:0.5", SYMBOLS)
        MixtureTarget((inner, FormulaTarget("CH4", SYMBOLS)), (0.5, 0.5))
    with pytest.raises(ValueError, match="same symbols"):
        MixtureTarget((FormulaTarget("H2O", SYMBOLS), FormulaTarget("H2O2", ("H", "O"))),
                      (0.5, 0.5))
    with pytest.raises(ValueError, match="expected 2 weights"):
        MixtureTarget((FormulaTarget("H2O", SYMBOLS), FormulaTarget("H2O2", SYMBOLS)), (1.0,))
    with pytest.raises(ValueError, match="kind in"):
        ShapeTarget("hex", 6, SYMBOLS)
    with pytest.raises(ValueError, match="integer number of robots"):
        ShapeTarget("ring", 6.0, SYMBOLS)
    with pytest.raises(ValueError, match="one symbol per species type"):
        parse_target("H2O", ())


def test_molecule_from_another_symbol_table_is_rejected():
    (m,) = molecules(*make_state([H, O, H], water_edges(1, 0, 2)))
    with pytest.raises(ValueError, match="expected a molecule of 2 species types"):
        FormulaTarget("H2O", ("H", "O")).matches(m)


# --------------------------------------------------------------------------------------------
# State validation
# --------------------------------------------------------------------------------------------


def test_state_validation_errors():
    species, bonds, counts, bounded = make_state([H, O, H], water_edges(1, 0, 2))
    bad = bonds.copy()
    bad[0, O, 0] = 0  # robot 0 lists itself
    with pytest.raises(ValueError, match="robot 0 listing itself"):
        molecules(species, bad, counts, bounded)
    bad = bonds.copy()
    bad[1, H, :] = [0, -1]
    bad[1, O, 0] = 2  # robot 2 (type H) filed under type O in robot 1's lists
    c2 = counts.copy()
    c2[1] = [1, 1, 0, 0]
    with pytest.raises(ValueError, match="list partners of type k"):
        molecules(species, bad, c2, bounded)
    with pytest.raises(ValueError, match=r"bond_counts: expected shape \(n, S\)"):
        molecules(species, bonds, counts[:, :2], bounded)
    with pytest.raises(ValueError, match=r"species: expected shape \(n,\)"):
        molecules(species[:2], bonds, counts, bounded)
    with pytest.raises(ValueError, match="type indices in"):
        molecules(np.array([0, 5, 0]), bonds, counts, bounded)
    with pytest.raises(ValueError, match="boolean array"):
        molecules(species, bonds, counts, np.array([0.5, 1.0, 1.0]))
    bad = bonds.copy()
    bad[0, O, 0] = 7
    with pytest.raises(ValueError, match=r"robot ids in \[0, n = 3\)"):
        molecules(species, bad, counts, bounded)
    with pytest.raises(ValueError, match=r"values in \[0, M = "):
        molecules(species, bonds, counts + 5, bounded)
    with pytest.raises(ValueError, match="expected 4 symbols"):
        score("H2O", species, bonds, counts, bounded, ("H", "O"))


# --------------------------------------------------------------------------------------------
# Helpers for swarms and observations
# --------------------------------------------------------------------------------------------


def test_composition_fits_presets():
    # water 120 H + 60 O -> 60 H2O, nothing left
    fit = composition_fits(parse_target("H2O", SYMBOLS), (120, 60, 0, 0))
    assert (fit.molecules, fit.robots_used, fit.total, fit.max_exact) == (60, 180, 180, 1.0)
    assert fit.leftover == (0, 0, 0, 0) and fit.limiting == (H, O)
    # polyamines 120 H + 30 N + 30 C -> min(120 // 8, 30 // 2, 30 // 2) = 15 C2H8N2
    fit = composition_fits(parse_target("C2H8N2", SYMBOLS), (120, 0, 30, 30))
    assert (fit.molecules, fit.max_exact, fit.leftover) == (15, 1.0, (0, 0, 0, 0))
    # oxocarbon 130 O + 50 C, CO2: min(130 // 2, 50) = 50 molecules, 150 of 180 robots, 30 O left
    fit = composition_fits(parse_target("CO2", SYMBOLS), (0, 130, 0, 50))
    assert (fit.molecules, fit.robots_used, fit.leftover, fit.limiting) == (
        50, 150, (0, 30, 0, 0), (C,))
    assert fit.max_exact == pytest.approx(5 / 6)
    # labelled shape uses its label; unlabelled: any 6 robots -> 20 // 6 = 3 rings
    fit = composition_fits(parse_target("ring:6[C2O4]", SYMBOLS), (0, 9, 0, 9))
    assert (fit.molecules, fit.leftover) == (2, (0, 1, 0, 5))  # 9 // 4 = 2; 9 - 8, 9 - 4
    fit = composition_fits(parse_target("ring:6", SYMBOLS), (5, 5, 5, 5))
    assert (fit.molecules, fit.robots_used, fit.max_exact, fit.leftover) == (3, 18, 0.9, None)
    # a type missing entirely: no molecule
    assert composition_fits(parse_target("CH4", SYMBOLS), (100, 0, 0, 0)).molecules == 0
    with pytest.raises(ValueError, match="per component"):
        composition_fits(parse_target("H2O:0.5,H2O2:0.5", SYMBOLS), (10, 10, 0, 0))
    with pytest.raises(ValueError, match="expected 4 counts"):
        composition_fits(parse_target("H2O", SYMBOLS), (10, 10))


def test_target_counts():
    counts, code, size = target_counts(parse_target("H2O", SYMBOLS), 4)
    assert counts.tolist() == [2, 1, 0, 0] and (code, size) == (0, 3)
    assert counts.dtype == np.int64
    counts, code, size = target_counts(parse_target("ring:6[C2O4]", SYMBOLS), 6)
    assert counts.tolist() == [0, 4, 0, 2, 0, 0] and (code, size) == (1, 6)
    counts, code, size = target_counts(parse_target("chain:4", SYMBOLS), 4)
    assert counts.tolist() == [0, 0, 0, 0] and (code, size) == (2, 4)
    assert target_counts(parse_target("star:5", SYMBOLS), 4)[1:] == (3, 5)
    counts, code, size = target_counts(parse_target("H2O:0.5,H2O2:0.5", SYMBOLS), 4)
    assert counts.tolist() == [0, 0, 0, 0] and (code, size) == (4, 0)
    assert SHAPE_CODES == {"formula": 0, "ring": 1, "chain": 2, "star": 3, "mixture": 4}
    with pytest.raises(ValueError,
                       match=r"S \(the number of species slots\): expected an integer >= 4"):
        target_counts(parse_target("H2O", SYMBOLS), 2)
    with pytest.raises(ValueError, match="call parse_target"):
        target_counts("H2O", 4)
