"""Tests for swarm_chem_env.design.canonical: hand-built settings, the class count, idempotence,
the action encoding, and the rules' exactness checked on the simulator's own bond kernel."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from swarm_chem_env.design.canonical import (
    action_nvec,
    canonical,
    class_id,
    class_key,
    count_classes,
    decode_action,
    encode_action,
    enumerate_classes,
    is_canonical,
)

H, O = 0, 1  # two-type tables (H, O) in the hand-built cases


def canon(bound, orbitals, counts=None):
    b, o = canonical(bound, orbitals, counts)
    return b.tolist(), o.tolist()


def all_raw_settings(S, max_bond):
    for bound in itertools.product(range(1, max_bond + 1), repeat=S):
        for flat in itertools.product(range(max_bond + 1), repeat=S * S):
            yield np.array(bound), np.array(flat).reshape(S, S)


# --------------------------------------------------------------------------------------------
# Hand-built cases
# --------------------------------------------------------------------------------------------


def test_paper_water_constraints_are_canonical():
    # H: bound 1, orbitals [H 1, O 1]; O: bound 2, orbitals [H 2, O 0].
    bound, orbitals = [1, 2], [[1, 1], [2, 0]]
    assert canon(bound, orbitals) == (bound, orbitals)
    assert is_canonical(bound, orbitals)
    b, o = canonical(bound, orbitals)
    assert b.dtype == np.int64 and o.dtype == np.int64


def test_rule1_orbital_above_bound_acts_as_bound():
    # H orbitals [3, 1] with bound 1 -> [1, 1]
    assert canon([1, 2], [[3, 1], [2, 0]]) == ([1, 2], [[1, 1], [2, 0]])
    # O orbitals [4, 0] with bound 2 -> [2, 0]
    assert canon([1, 2], [[1, 1], [4, 0]]) == ([1, 2], [[1, 1], [2, 0]])
    assert not is_canonical([1, 2], [[3, 1], [2, 0]])


def test_rule2_one_sided_capacity_is_inert():
    # H–O zero on both sides: H–H and O–O capacities stay (the diagonal is its own partner).
    assert canon([1, 2], [[1, 0], [0, 2]]) == ([1, 2], [[1, 0], [0, 2]])
    # O -> H 2 but H -> O 0: O's capacity towards H is inert and is zeroed.
    assert canon([1, 2], [[1, 0], [2, 2]]) == ([1, 2], [[1, 0], [0, 2]])
    # H -> O 1 but O -> H 0: H's capacity towards O is zeroed; H keeps H–H.
    assert canon([1, 2], [[1, 1], [0, 2]]) == ([1, 2], [[1, 0], [0, 2]])


def test_rule3_bound_above_usable_capacity():
    # bound 4 with usable 1 + 1 = 2 -> 3 (never saturates either way)
    assert canon([4, 2], [[1, 1], [1, 1]]) == ([3, 2], [[1, 1], [1, 1]])
    # bound == usable is kept: the robot can saturate
    assert canon([2, 2], [[1, 1], [1, 1]]) == ([2, 2], [[1, 1], [1, 1]])
    # no capacity at all -> bound 1
    assert canon([3, 4], [[0, 0], [0, 0]]) == ([1, 1], [[0, 0], [0, 0]])
    # rule 3 after rule 2: O -> H 2 is inert, so O's usable capacity is 0 + 0 -> bound 1
    assert canon([1, 2], [[1, 0], [2, 0]]) == ([1, 1], [[1, 0], [0, 0]])


def test_rules_in_sequence():
    # H bound 3 orbitals [4, 2] -> rule 1 [3, 2]; O orbitals [0, 4] bound 4 -> rule 1 [0, 4];
    # rule 2: H -> O 2 but O -> H 0 -> H [3, 0]; rule 3: H usable 3 -> bound min(3, 4) = 3,
    # O usable 4 -> bound 4.
    assert canon([3, 4], [[4, 2], [0, 4]]) == ([3, 4], [[3, 0], [0, 4]])
    # bound 4, orbitals [1, 4] towards a partner with [3, 0]: usable 1 + 4 -> bound 4 stays;
    # partner bound 2: orbitals [3, 0] -> [2, 0], usable 2 -> bound 2. Then H -> O is capped
    # at its own bound 4 (no change).
    assert canon([4, 2], [[1, 4], [3, 0]]) == ([4, 2], [[1, 4], [2, 0]])


def test_rule2a_counts():
    # O absent: every capacity towards O and O's whole row are inert; O becomes bound 1.
    assert canon([1, 2], [[1, 1], [2, 1]], counts=[10, 0]) == ([1, 1], [[1, 0], [0, 0]])
    # a single H: H–H is inert (a robot is not its own neighbour); H–O stays.
    assert canon([1, 2], [[1, 1], [2, 0]], counts=[1, 5]) == ([1, 2], [[0, 1], [2, 0]])
    # two H are enough for H–H
    assert canon([1, 2], [[1, 1], [2, 0]], counts=[2, 5]) == ([1, 2], [[1, 1], [2, 0]])
    # counts=None behaves as every type having >= 2 robots
    assert canon([1, 2], [[1, 1], [2, 1]]) == canon([1, 2], [[1, 1], [2, 1]], counts=[2, 2])


def test_inputs_are_not_modified():
    b, o = np.array([4, 2]), np.array([[9, 1], [1, 1]])
    canonical(b, o)
    assert b.tolist() == [4, 2] and o.tolist() == [[9, 1], [1, 1]]


# --------------------------------------------------------------------------------------------
# Whole-space properties
# --------------------------------------------------------------------------------------------


def test_idempotent_lowering_and_in_range_for_every_s2_setting():
    for b, o in all_raw_settings(2, 4):
        cb, co = canonical(b, o)
        assert np.all(cb <= b) and np.all(co <= o) and cb.min() >= 1 and co.min() >= 0
        cb2, co2 = canonical(cb, co)
        assert np.array_equal(cb2, cb) and np.array_equal(co2, co)
        # the fixed-point characterisation used by count_classes
        assert np.all(co <= cb[:, None])
        assert np.array_equal(co > 0, co.T > 0)
        assert np.all(cb <= co.sum(axis=1) + 1)


def test_idempotent_on_random_three_type_settings_with_counts():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        b = rng.integers(1, 6, 3)
        o = rng.integers(0, 7, (3, 3))
        counts = rng.integers(0, 4, 3)
        for c in (None, counts):
            cb, co = canonical(b, o, c)
            cb2, co2 = canonical(cb, co, c)
            assert np.array_equal(cb2, cb) and np.array_equal(co2, co)


def test_class_count_s2_max_bond_4():
    # 4 * 4 bounds x 5^4 orbital matrices = 10 000 raw settings -> 1360 classes (see the
    # module docstring: 940 was the figure expected beforehand; the rules give 1360, and the
    # kernel test below finds all 1360 behaviourally distinct).
    assert sum(1 for _ in all_raw_settings(2, 4)) == 10_000
    classes = enumerate_classes(2, 4)
    assert len(classes) == 1360
    assert classes == sorted(set(classes))
    assert all(is_canonical(np.array(b), np.array(o)) for b, o in classes)
    t0 = time.perf_counter()
    assert count_classes(2, 4) == 1360
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("S, max_bond", [(1, 1), (1, 4), (2, 1), (2, 2), (2, 3), (3, 1)])
def test_count_classes_equals_enumeration(S, max_bond):
    assert count_classes(S, max_bond) == len(enumerate_classes(S, max_bond))


def test_small_class_counts_by_hand():
    # S = 1, max_bond = 1: orbital 0 (bound 1) or 1 (bound 1) -> 2 classes.
    assert enumerate_classes(1, 1) == [((1,), ((0,),)), ((1,), ((1,),))]
    # S = 1, max_bond = 2: o = 0 -> b 1; o = 1 -> b 1, 2; o = 2 -> b 2 (o <= b) -> 4 classes.
    assert count_classes(1, 2) == 4


@pytest.mark.parametrize("counts", [[5, 0], [0, 3], [1, 1], [1, 7], [2, 2]])
def test_count_classes_with_counts(counts):
    assert count_classes(2, 3, counts) == len(enumerate_classes(2, 3, counts))
    assert count_classes(2, 3, counts) <= count_classes(2, 3)


def test_count_classes_with_absent_type_by_hand():
    # O absent: O is always bound 1, orbitals 0; H has only H–H left: orbital 0 -> bound 1;
    # orbital h >= 1 -> bounds h .. min(4, h + 1): h = 1: 2, h = 2: 2, h = 3: 2, h = 4: 1 -> 7;
    # total 1 + 7 = 8.
    assert count_classes(2, 4, counts=[5, 0]) == 8


def test_class_key():
    k = class_key([1, 2], [[3, 1], [2, 0]])
    assert k == ((1, 2), ((1, 1), (2, 0)))
    assert hash(k) == hash(class_key([1, 2], [[1, 1], [2, 0]]))
    assert class_key([4, 2], [[1, 1], [1, 1]]) == class_key([3, 2], [[1, 1], [1, 1]])
    assert class_key([2, 2], [[1, 1], [1, 1]]) != class_key([3, 2], [[1, 1], [1, 1]])


# --------------------------------------------------------------------------------------------
# Action encoding
# --------------------------------------------------------------------------------------------


def test_action_nvec():
    assert action_nvec(2, 4).tolist() == [4, 5, 5, 4, 5, 5]
    assert action_nvec(1, 3).tolist() == [3, 4]
    assert action_nvec(3, 2).shape == (12,)


def test_encode_decode_round_trip():
    a = encode_action([1, 2], [[1, 1], [2, 0]])
    assert a.tolist() == [0, 1, 1, 1, 2, 0]
    b, o = decode_action(a, 2, max_bond=4)
    assert b.tolist() == [1, 2] and o.tolist() == [[1, 1], [2, 0]]
    rng = np.random.default_rng(0)
    nvec = action_nvec(3, 4)
    for _ in range(200):
        act = rng.integers(0, nvec)
        assert np.array_equal(encode_action(*decode_action(act, 3, 4)), act)


def test_class_id_by_hand():
    # water action [0, 1, 1, 1, 2, 0] with radices [4, 5, 5, 4, 5, 5]:
    # ((((0 * 5 + 1) * 5 + 1) * 4 + 1) * 5 + 2) * 5 + 0 = 635
    assert class_id([1, 2], [[1, 1], [2, 0]], 4) == 635
    assert np.ravel_multi_index([0, 1, 1, 1, 2, 0], [4, 5, 5, 4, 5, 5]) == 635
    # an equivalent raw setting has the same id
    assert class_id([1, 2], [[3, 1], [4, 0]], 4) == 635


def test_class_ids_distinguish_the_classes():
    ids = {class_id(np.array(b), np.array(o), 4) for b, o in enumerate_classes(2, 4)}
    assert len(ids) == 1360
    assert max(ids) < int(np.prod(action_nvec(2, 4)))


def test_encoding_errors():
    with pytest.raises(ValueError, match=r"S·\(S \+ 1\) = 6 entries"):
        decode_action([0, 1, 1, 1, 2], 2)
    with pytest.raises(ValueError, match=r"entry 1 in \[0, 4\], found 5"):
        decode_action([0, 5, 1, 1, 2, 0], 2, max_bond=4)
    with pytest.raises(ValueError, match=r"entry 0 in \[0, 3\], found 4"):
        decode_action([4, 1, 1, 1, 2, 0], 2, max_bond=4)
    with pytest.raises(ValueError, match=r"entry 2 in >= 0, found -1"):
        decode_action([0, 1, -1, 1, 2, 0], 2)
    with pytest.raises(ValueError, match="integers"):
        decode_action([0.5, 1, 1, 1, 2, 0], 2)
    with pytest.raises(ValueError, match="<= max_bond = 2"):
        encode_action([3, 1], [[1, 1], [1, 1]], max_bond=2)
    # the canonical form of bound 6 with usable 5 + 5 keeps 6 > max_bond 4
    with pytest.raises(ValueError, match="<= max_bond = 4"):
        class_id([6, 6], [[5, 5], [5, 5]], 4)
    with pytest.raises(ValueError, match="integer >= 1"):
        action_nvec(0, 4)
    with pytest.raises(ValueError, match="integer >= 1"):
        action_nvec(2, True)


def test_setting_errors():
    with pytest.raises(ValueError, match="every valence >= 1"):
        canonical([0, 2], [[1, 1], [2, 0]])
    with pytest.raises(ValueError, match="capacities >= 0"):
        canonical([1, 2], [[1, -1], [2, 0]])
    with pytest.raises(ValueError, match=r"shape \(S, S\) = \(2, 2\)"):
        canonical([1, 2], [[1, 1, 1], [2, 0, 0]])
    with pytest.raises(ValueError, match="1-D array of S >= 1"):
        canonical([[1, 2]], [[1, 1], [2, 0]])
    with pytest.raises(ValueError, match="whole numbers"):
        canonical([1.5, 2], [[1, 1], [2, 0]])
    with pytest.raises(ValueError, match="2 robot counts >= 0"):
        canonical([1, 2], [[1, 1], [2, 0]], counts=[3])
    with pytest.raises(ValueError, match="2 robot counts >= 0"):
        canonical([1, 2], [[1, 1], [2, 0]], counts=[3, -1])
    with pytest.raises(ValueError, match="orbital matrices"):
        count_classes(4, 4)


# --------------------------------------------------------------------------------------------
# Exactness on the simulator's bond kernel
# --------------------------------------------------------------------------------------------


def _kernel():
    try:
        from swarm_chem_env.physics.bonds import bond_partition_kernel
        from swarm_chem_env.physics.neighbours import neighbour_lists
    except ImportError:
        try:
            from swarm_chem_env.bonds import bond_partition_kernel
            from swarm_chem_env.neighbours import neighbour_lists
        except ImportError:
            pytest.skip("the simulator's bond kernel is not importable")
    return bond_partition_kernel, neighbour_lists


def _scenarios(S, n_scen, seed=0):
    """Random swarms (every type with >= 2 robots) moving at random for 6 steps."""
    _, neighbour_lists = _kernel()
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_scen):
        n = int(rng.integers(2 * S, 14))
        sp = rng.integers(0, S, n).astype(np.int64)
        sp[: 2 * S] = np.repeat(np.arange(S), 2)
        pos = rng.uniform(-1, 1, (n, 2)) * rng.uniform(0.3, 1.5)
        steps = []
        for _ in range(6):
            pos = pos + rng.normal(0, 0.15, pos.shape)
            steps.append(neighbour_lists(np.ascontiguousarray(pos), 0.8)[:2])
        out.append((sp, steps))
    return out


def _behaviour(bound, orbitals, scenarios, width):
    """Every step's bond lists and saturation flags, from empty bonds, as one bytes string."""
    kernel, _ = _kernel()
    S = orbitals.shape[0]
    prec = np.arange(S - 1, -1, -1, dtype=np.int64)
    parts = []
    for sp, steps in scenarios:
        n = sp.shape[0]
        bonds = np.full((n, S, width), -1, np.int32)
        counts = np.zeros((n, S), np.int32)
        for start, index in steps:
            bonds, counts, bounded = kernel(sp, orbitals.astype(np.int64),
                                            bound.astype(np.int64), prec, bonds, counts,
                                            start, index)
            parts += [bonds.tobytes(), counts.tobytes(), bounded.tobytes()]
    return b"".join(parts)


def test_raw_settings_behave_as_their_canonical_form_on_the_kernel():
    scen = _scenarios(2, 20)
    rng = np.random.default_rng(1)
    for _ in range(400):
        b = rng.integers(1, 5, 2)
        o = rng.integers(0, 5, (2, 2))
        cb, co = canonical(b, o)
        assert _behaviour(b, o, scen, 4) == _behaviour(cb, co, scen, 4), (b, o)


def test_the_1360_classes_are_behaviourally_distinct_on_the_kernel():
    # So no further exact merging is possible for S = 2, max_bond = 4: 1360 is the true number.
    scen = _scenarios(2, 20)
    seen = {}
    for b, o in enumerate_classes(2, 4):
        key = _behaviour(np.array(b), np.array(o), scen, 4)
        assert key not in seen, (seen.get(key), (b, o))
        seen[key] = (b, o)
    assert len(seen) == 1360


def test_rule2b_is_not_exact_with_three_types():
    # Types A 0, B 1, C 2 (precedence C > B > A). B -> A 1 but A -> B 0 (one-sided, zeroed by
    # rule 2b); A–C and B–C mutual. Robot 0 (A); robot 1 (B) at 0.1 m; robot 2 (C) at 0.3 m,
    # already bonded to robot 1. Raw: robot 1 has room for A, so it becomes robot 0's candidate
    # (though A takes no B); robot 2 then fails the cycle check (its partner 1 is a candidate)
    # and robot 0 stays unbonded. Canonical: robot 1 has no room, robot 0 bonds robot 2.
    kernel, neighbour_lists = _kernel()
    bound = np.array([1, 2, 2])
    orbitals = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 0]])
    cb, co = canonical(bound, orbitals)
    assert co.tolist() == [[0, 0, 1], [0, 0, 1], [1, 1, 0]] and cb.tolist() == [1, 2, 2]
    sp = np.array([0, 1, 2], np.int64)
    pos = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.0]])
    start, index, _ = neighbour_lists(pos, 0.8)
    prev = np.full((3, 3, 2), -1, np.int32)
    prev_counts = np.zeros((3, 3), np.int32)
    prev[1, 2, 0], prev_counts[1, 2] = 2, 1
    prev[2, 1, 0], prev_counts[2, 1] = 1, 1
    prec = np.array([2, 1, 0], np.int64)
    _, raw_counts, _ = kernel(sp, orbitals, bound, prec, prev, prev_counts, start, index)
    _, can_counts, _ = kernel(sp, co, cb, prec, prev, prev_counts, start, index)
    assert raw_counts[0].tolist() == [0, 0, 0]
    assert can_counts[0].tolist() == [0, 0, 1]


def test_design_modules_import_only_numpy_networkx_and_the_stdlib():
    # the targets and the canonical classes are leaf modules: besides numpy, networkx and the
    # stdlib they may use only the package's own leaf modules (formulas, argument checks, the
    # Constraints value, the design molecules), which import the stdlib (and numpy) alone
    import ast
    import sys
    from pathlib import Path

    import swarm_chem_env._checks as checks_module
    import swarm_chem_env.chemistry as chemistry_module
    import swarm_chem_env.design.canonical as canonical_module
    import swarm_chem_env.design.molecules as molecules_module
    import swarm_chem_env.design.targets as targets_module
    import swarm_chem_env.physics.constraints as constraints_module

    leaves = {2: {"chemistry", "_checks", "physics.constraints"}, 1: {"molecules"}}
    for mod, allowed in ((canonical_module, {"numpy", "networkx"}),
                         (targets_module, {"numpy", "networkx"}),
                         (molecules_module, {"numpy", "networkx"}),
                         (chemistry_module, set()), (checks_module, {"numpy"}),
                         (constraints_module, {"numpy"})):
        tree = ast.parse(Path(mod.__file__).read_text())
        roots = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                roots |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level:
                names = {node.module} if node.module else {a.name for a in node.names}
                assert names <= leaves.get(node.level, set()), (mod.__name__, node.module)
            elif isinstance(node, ast.ImportFrom):
                roots.add(node.module.split(".")[0])
        third_party = roots - set(sys.stdlib_module_names) - {"__future__"}
        assert third_party <= allowed, (mod.__name__, third_party)
