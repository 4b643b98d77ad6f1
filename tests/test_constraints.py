"""Bond constraints swapped mid-run: the species tables, ``Simulator.set_constraints``, and the
bond-slot width ``max_bond``."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_chem_env import (
    ConfigError,
    Constraints,
    Simulator,
    StateFileError,
    SwarmState,
    load_config,
)
from swarm_chem_env.physics.bonds import empty_bonds
from swarm_chem_env.physics.step import advance
from swarm_chem_env.physics.tables import SpeciesTables

H, O = 0, 1
WATER = load_config("water")


def _triad(config=WATER):
    """One O at the origin with an H at 0.20 m and another at 0.30 m, at rest."""
    pos = np.array([(0.0, 0.0), (0.20, 0.0), (-0.30, 0.0)])
    S, M = config.n_species, config.max_bond
    b, c = empty_bonds(3, S, M)
    st = SwarmState(positions=pos, velocities=np.zeros((3, 2)), species=np.array([O, H, H]),
                    bonds=b, bond_counts=c, bounded=np.zeros(3, bool),
                    anchor=np.zeros(3, bool), step=0, seed=1)
    sim = Simulator(config, seed=1)
    sim.set_state(st)
    return sim


def _hold(sim, steps=1):
    """Partition steps with the robots held in place (zero velocity commands)."""
    for _ in range(steps):
        sim.step(np.zeros((sim.n, 2)))


def _list(sim, i, k):
    st = sim.state
    return st.bonds[i, k, :st.bond_counts[i, k]].tolist()


def test_tables_are_built_once_from_the_config_and_frozen():
    t = SpeciesTables.from_config(WATER)
    assert t.orbitals.tolist() == [list(s.orbitals) for s in WATER.species]
    assert t.bound.tolist() == [1, 2, 3, 4] and t.max_bond == 4
    assert t.interaction.shape == (3, 4, 4) and t.pair.shape[1:] == (4, 4)
    assert t.interaction[0, H, O] == 7.0 and t.interaction[0, O, O] == -0.5  # the H rule
    assert t.interaction[1, H, O] == 5.0 * 15.0 * 5.0 / 3.0 and t.interaction[2, H, O] == 75.0
    with pytest.raises(ValueError, match="read-only"):
        t.orbitals[0, 0] = 3


def test_lowered_capacity_drops_the_extra_bond_by_the_rule():
    sim = _triad()
    _hold(sim)
    assert _list(sim, 0, H) == [1, 2] and sim.state.bounded.all()  # one H2O
    orb = np.array(sim.constraints.orbitals)
    orb[O, H] = 1
    bound = np.array(sim.constraints.bound)
    bound[O] = 1
    sim.set_constraints(orbitals=orb, bound=bound)
    _hold(sim)
    # the O keeps only its nearest H; the far H still lists the O this step (it was in the O's
    # previous partition: "connected"), and loses it at the next one (no room, not connected)
    assert _list(sim, 0, H) == [1] and _list(sim, 2, O) == [0]
    _hold(sim)
    assert _list(sim, 0, H) == [1] and _list(sim, 1, O) == [0] and _list(sim, 2, O) == []
    assert sim.state.bounded.tolist() == [True, True, False]
    assert sim.census() == {"HO": 1}


def test_raised_capacity_mid_run_changes_the_census_without_recompiling():
    sim = Simulator("water", seed=2)
    sim.run(1500)
    before = sim.census()
    assert before.get("H2O", 0) >= 50
    n_sigs = len(advance.signatures)
    orb = np.array(sim.constraints.orbitals)
    orb[O, H] = 3
    bound = np.array(sim.constraints.bound)
    bound[O] = 3
    sim.set_constraints(orbitals=orb, bound=bound)
    sim.run(1500)
    after = sim.census()
    # an O with two H is no longer saturated (bound 3): the H2O are gone, H3O forms (slowly:
    # seed 2 reaches 10 by then, 26 of at most 40 by iteration 7500)
    assert "H2O" not in after and after.get("H3O", 0) >= 5
    assert set(after) == {"H3O"}
    assert len(advance.signatures) == n_sigs  # same array types: no new compilation
    assert sim.state.bonds.shape == (180, 4, 4)


def test_set_constraints_keeps_the_others_and_runs_like_a_fresh_config():
    # constraints set at step 0 give exactly the run of a config built with them
    orb = [[1, 1, 1, 1], [2, 0, 0, 0], [3, 0, 0, 1], [4, 0, 0, 0]]
    changed = tuple(s.__class__(**{**s.__dict__, "orbitals": tuple(o)})
                    for s, o in zip(WATER.species, [[1, 1, 1, 1], [2, 1, 0, 0], [3, 0, 0, 1],
                                                     [4, 0, 0, 0]], strict=True))
    cfg = WATER.replace(species=changed)
    a = Simulator(cfg, seed=4)
    b = Simulator(WATER, seed=4)
    orb[O] = [2, 1, 0, 0]
    b.set_constraints(orbitals=orb)
    a.run(300)
    b.run(300)
    assert a.state.equals(b.state)


@pytest.mark.parametrize("kw, match", [
    (dict(orbitals=np.full((4, 4), 5)), r"orbitals: expected capacities in \[0, 4\] \(max_bond"),
    (dict(orbitals=np.ones((3, 4), int)),
     r"orbitals: expected shape \(S, S\) = \(4, 4\), found \(3, 4\)"),
    (dict(bound=[1, 0, 1, 1]), r"bound: expected every valence >= 1"),
    (dict(bound=[1, 1.5, 1, 1]), r"bound: expected integers"),
    (dict(orbitals=-np.ones((4, 4), int)), r"orbitals: expected capacities in \[0, 4\]"),
])
def test_bad_constraints_raise_one_clear_error_and_change_nothing(kw, match):
    sim = Simulator("water", seed=1)
    before = sim.constraints
    with pytest.raises(ValueError, match=match):
        sim.set_constraints(**kw)
    assert sim.constraints == before


def test_max_bond_is_a_config_field_with_a_checked_default():
    assert WATER.max_bond == 4 and load_config("oxocarbon").max_bond == 4
    wide = WATER.replace(max_bond=6)
    sim = Simulator(wide, seed=1)
    assert sim.state.bonds.shape == (180, 4, 6)
    orb = np.array(sim.constraints.orbitals)
    orb[O, H] = 6
    sim.set_constraints(orbitals=orb)  # fits the wider slots
    with pytest.raises(ConfigError, match=r"max_bond: expected an integer >= 4"):
        load_config("methane").replace(max_bond=3)
    assert load_config(WATER.to_dict()) == WATER  # round trip keeps it


def test_state_with_narrower_bond_slots_is_padded():
    sim = _triad()
    _hold(sim)
    st = sim.state.copy()
    st.bonds = st.bonds[:, :, :2]  # as saved by a version whose slot width was the largest orbital
    other = Simulator(WATER, seed=1)
    other.set_state(st)
    assert other.state.bonds.shape == (3, 4, 4) and _list(other, 0, H) == [1, 2]


def test_env_constraints_by_reset_option_and_mid_episode():
    import swarm_chem_env
    from agents import GibbsPolicy

    small = WATER.with_counts(hydrogen=16, oxygen=8).replace(half_width=1.5)
    env = swarm_chem_env.parallel_env(small, k_neighbours=23, max_cycles=400)  # nothing cut
    orb = np.array(env.constraints.orbitals)
    orb[O, H], orb[O, O], orb[H, O] = 3, 1, 1
    bound = np.array(env.constraints.bound)
    bound[O] = 3
    obs, _ = env.reset(seed=5, options={"constraints": {"orbitals": orb, "bound": bound}})
    assert env.constraints.orbitals[O, H] == 3 and env.constraints.bound[O] == 3
    # the same episode as a simulator with those constraints from the start
    sim = Simulator(small, seed=5)
    sim.set_constraints(bound=bound, orbitals=orb)
    policy = GibbsPolicy(env.config, seed=5)
    for _ in range(200):
        obs, *_ = env.step(policy(obs))
        sim.step()
    assert env.sim.state.equals(sim.state)
    env.set_constraints(bound=np.array([1, 2, 3, 4]))  # mid-episode
    assert env.constraints.bound[O] == 2
    env.reset(seed=5)  # no option: back to the config's constraints
    assert np.array_equal(env.constraints.orbitals, SpeciesTables.from_config(small).orbitals)
    with pytest.raises(ValueError, match="expected a mapping with keys 'orbitals'"):
        env.reset(seed=5, options={"constraints": {"orbital": orb}})
    with pytest.raises(ValueError, match=r"orbitals: expected capacities in \[0, 4\]"):
        env.reset(seed=5, options={"constraints": {"orbitals": np.full((4, 4), 9)}})


def test_saved_state_resumes_exactly_across_a_constraint_change(tmp_path):
    small = WATER.with_counts(hydrogen=16, oxygen=8).replace(half_width=1.5)
    orb = np.array(SpeciesTables.from_config(small).orbitals)
    orb[O, O] = 1
    bound = np.array([1, 3, 3, 4])

    straight = Simulator(small, seed=6)
    straight.run(100)
    straight.set_constraints(bound=bound, orbitals=orb)
    straight.run(300)

    first = Simulator(small, seed=6)
    first.run(100)
    first.set_constraints(bound=bound, orbitals=orb)
    first.run(120)
    path = first.save(tmp_path / "changed.npz")
    resumed = Simulator.load(path)
    assert np.array_equal(resumed.constraints.orbitals, orb)
    assert np.array_equal(resumed.constraints.bound, bound)
    resumed.run(180)
    assert resumed.state.equals(straight.state)


# ---- the Constraints value ------------------------------------------------------------------

@pytest.mark.parametrize("bound, orbitals, match", [
    ([0, 2], [[0, 1], [2, 0]], r"bound: expected every valence >= 1, found \[0, 2\]; fix: "),
    ([1, 2], [[0, -1], [2, 0]], r"orbitals: expected capacities >= 0, found .*; fix: use 0"),
    ([1, 2], [[0, 1, 1], [2, 0, 0]], r"orbitals: expected shape \(S, S\) = \(2, 2\), found "
                                     r"\(2, 3\); fix: "),
    ([[1, 2]], [[0, 1], [2, 0]], r"bound: expected a 1-D array of S >= 1 valences, .*; fix: "),
    ([1.5, 2], [[0, 1], [2, 0]], r"bound: expected integers, found \[1.5, 2.0\]; fix: pass "
                                 r"whole numbers"),
    ([1, 2], [[0, 1], [2]], r"orbitals: expected a rectangular array .*; fix: "),
    (np.array([True, True]), [[0, 1], [2, 0]], r"bound: expected integers"),
])
def test_constraints_are_checked_once_with_one_line_errors(bound, orbitals, match):
    with pytest.raises(ValueError, match=match) as exc:
        Constraints(bound, orbitals)
    assert "\n" not in str(exc.value)


def test_constraints_are_a_frozen_value():
    c = Constraints([1, 2], [[0, 1], [2, 0]])
    same = Constraints(np.array([1.0, 2.0]), (np.array([0, 1]), [2, 0]))
    assert c == same and hash(c) == hash(same) and len({c, same}) == 1
    assert c != Constraints([1, 2], [[0, 1], [1, 0]]) and c != (c.bound, c.orbitals)
    assert c.bound.dtype == np.int64 and c.orbitals.shape == (2, 2) and c.n_species == 2
    with pytest.raises(ValueError, match="read-only"):
        c.bound[0] = 3
    with pytest.raises(AttributeError):
        c.bound = np.array([3, 3])
    assert c.key == ((1, 2), ((0, 1), (2, 0)))
    assert repr(c) == "Constraints(bound=[1, 2], orbitals=[[0, 1], [2, 0]])"
    assert c.text(["H", "O"]) == "H:1[H0 O1] O:2[H2 O0]"
    with pytest.raises(ValueError, match=r"symbols: expected 2 .*; fix: "):
        c.text(["H"])


def test_constraints_round_trip_through_json_and_pickle():
    import copy
    import json
    import pickle

    c = Constraints([1, 3, 2], [[0, 1, 0], [3, 0, 1], [0, 2, 2]])
    d = json.loads(json.dumps(c.to_dict()))
    assert d == {"bound": [1, 3, 2], "orbitals": [[0, 1, 0], [3, 0, 1], [0, 2, 2]]}
    assert Constraints.from_dict(d) == c
    back = pickle.loads(pickle.dumps(c))
    assert back == c and not back.bound.flags.writeable
    assert copy.deepcopy(c) == c
    with pytest.raises(ValueError, match=r"expected a mapping with keys 'bound' and "
                                         r"'orbitals'.*; fix: "):
        Constraints.from_dict({"bound": [1]})
    with pytest.raises(ValueError, match="every valence >= 1"):
        Constraints.from_dict({"bound": [0, 1], "orbitals": [[0, 0], [0, 0]]})


def test_set_constraints_takes_a_value_bit_for_bit_as_the_keywords():
    orb = np.array(SpeciesTables.from_config(WATER).orbitals)
    orb[O, H], orb[O, O] = 3, 1
    bound = np.array([1, 3, 3, 4])
    by_kw, by_value = Simulator(WATER, seed=7), Simulator(WATER, seed=7)
    by_kw.run(40)
    by_value.run(40)
    by_kw.set_constraints(orbitals=orb, bound=bound)
    c = Constraints(bound, orb)
    by_value.set_constraints(c)
    assert by_value.bond_constraints == c
    assert by_value.constraints == c  # one value, (bound, orbitals)
    assert np.array_equal(by_value.constraints.bound, bound)
    assert np.array_equal(by_value.constraints.orbitals, orb)
    by_kw.run(60)
    by_value.run(60)
    assert by_kw.state.equals(by_value.state)
    # the tables take the value or the arrays by name; positional arrays get one clear error
    t = SpeciesTables.from_config(WATER)
    assert t.with_constraints(c).bond_constraints == t.with_constraints(
        bound=bound, orbitals=orb).bond_constraints == c
    with pytest.raises(TypeError, match=r"expected a Constraints as the first argument, found "
                                        r"ndarray; fix: pass arrays by name"):
        by_kw.set_constraints(orb)


def test_a_value_is_checked_against_the_swarm_only():
    sim = Simulator("water", seed=1)
    before = sim.bond_constraints
    with pytest.raises(ValueError, match=r"orbitals: expected capacities in \[0, 4\] "
                                         r"\(max_bond.*; fix: "):
        sim.set_constraints(Constraints([1, 2, 3, 4], np.full((4, 4), 5)))
    with pytest.raises(ValueError, match=r"bound: expected shape \(4,\), found \(2,\)"):
        sim.set_constraints(Constraints([1, 2], [[0, 1], [2, 0]]))
    with pytest.raises(TypeError, match="a Constraints alone"):
        sim.set_constraints(before, bound=[1, 2, 3, 4])
    assert sim.bond_constraints == before


def test_saved_state_holds_the_value(tmp_path):
    from swarm_chem_env.state import load_constraints, load_state, save_state

    small = WATER.with_counts(hydrogen=16, oxygen=8).replace(half_width=1.5)
    sim = Simulator(small, seed=3)
    sim.run(20)
    c = Constraints([1, 3, 3, 4], [[1, 1, 1, 1], [3, 1, 0, 0], [3, 0, 0, 1], [4, 0, 0, 0]])
    sim.set_constraints(c)
    path = sim.save(tmp_path / "c.npz")
    assert load_constraints(path) == c
    resumed = Simulator.load(path)
    assert resumed.bond_constraints == c
    resumed.run(30)
    sim.run(30)
    assert resumed.state.equals(sim.state)
    # no constraints saved: none read back; only half of them: one clear error
    st, _ = load_state(path)
    assert load_constraints(save_state(st, tmp_path / "none.npz", small)) is None
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if k != "constraint_orbitals"}
    half = tmp_path / "half.npz"
    np.savez(half, **arrays)
    with pytest.raises(StateFileError, match="constraint_orbitals is missing"):
        Simulator.load(half)


def test_the_design_path_speaks_the_value():
    from swarm_chem_env.design.canonical import (
        action_constraints,
        action_id,
        canonical,
        class_id,
        class_key,
        decode_action,
        encode_action,
        is_canonical,
    )
    from swarm_chem_env.design.env import BondDesignEnv

    counts = [24, 12]
    c = Constraints([4, 3], [[4, 0], [4, 1]])
    cb, co = canonical(c.bound, c.orbitals, counts)
    cc = canonical(c, counts)
    assert isinstance(cc, Constraints) and cc == Constraints(cb, co)
    assert canonical(c, counts=counts) == cc and is_canonical(cc, counts)
    assert class_id(c, 4, counts) == class_id(c.bound, c.orbitals, 4, counts) \
        == class_id(c, 4, counts=counts) == action_id(cc, 4)
    assert class_key(c, counts) == cc.key
    a = encode_action(c, 4)
    assert np.array_equal(a, encode_action(c.bound, c.orbitals, 4))
    assert action_constraints(a, 2, 4) == Constraints(*decode_action(a, 2, 4)) == c
    env = BondDesignEnv(target="H2O", iterations=50)
    env.reset(seed=0)
    assert env.applied is None
    _, _, _, _, info = env.step(a)
    assert env.applied == env.constraints_of(a) == cc
    assert info["class_id"] == env.class_id(a) == action_id(cc, 4)
    assert (info["bound"], info["orbitals"]) == (cc.bound.tolist(), cc.orbitals.tolist())
    assert env.sim.bond_constraints == cc


def test_a_swarm_batch_takes_values():
    from swarm_chem_env import SwarmBatch

    small = WATER.with_counts(hydrogen=8, oxygen=4).replace(half_width=1.0)
    c = Constraints([1, 3, 3, 4], [[1, 1, 1, 1], [3, 1, 0, 0], [3, 0, 0, 1], [4, 0, 0, 0]])
    by_value = SwarmBatch(small, [1, 2], [c, None])
    by_tuple = SwarmBatch(small, [1, 2], [(c.bound, c.orbitals), None])
    assert by_value.bond_constraints(0) == c == by_value.slot(0).bond_constraints
    by_value.advance(30)
    by_tuple.advance(30)
    assert all(by_value.state(b).equals(by_tuple.state(b)) for b in range(2))
