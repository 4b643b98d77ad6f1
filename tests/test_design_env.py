"""``swarm_chem_env/BondDesign-v0``: API checkers, determinism, the paper's water setting, mid-run
constraint changes, legality of every action, the hydrogen rule and option errors.

Small swarms and few iterations keep the file fast; the two paper-setting tests use the sizes
the assertions need (24 H + 12 O for 2000 iterations; 12 H + 6 O for the two-decision run).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import swarm_chem_env  # noqa: F401 - registers the env id
from swarm_chem_env.design.env import BondDesignEnv

ENV_ID = "swarm_chem_env/BondDesign-v0"
SMALL = "hydrogen=8,oxygen=4"
#: the paper's water constraints for S = 2 (types H, O): H bound 1, capacities [H 1, O 1];
#: O bound 2, capacities [H 2, O 0]
PAPER_WATER = np.array([0, 1, 1, 1, 2, 0])
#: the same with an O-O capacity: peroxide (H2O2) and H2 instead of water
OXYGEN_PAIRS = np.array([0, 1, 1, 1, 1, 1])


def make(**kw):
    kw.setdefault("target", "H2O")
    return gym.make(ENV_ID, **kw)


# ---- API checkers -------------------------------------------------------------------------------

@pytest.mark.parametrize("kw", [
    {"target": "H2O", "species": SMALL},
    {"target": ["H2O", "H2O2"], "species": "hydrogen=12,oxygen=6"},
    {"target": "H2O", "species": SMALL, "decisions": 3},
], ids=["single", "goal-list", "decisions3"])
def test_env_checkers_pass_without_warnings(kw):
    from gymnasium.utils.env_checker import check_env as gym_check

    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker",
                                      reason="stable-baselines3 (the rl extra) is not installed")
    env = make(iterations=10, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check(env.unwrapped)
        sb3_checker.check_env(env.unwrapped, warn=True)
    env.close()


def test_spaces_layout():
    env = make(species=SMALL, iterations=5)
    u = env.unwrapped
    S = 2
    assert env.action_space.nvec.tolist() == [4, 5, 5] * S
    assert env.observation_space.shape == (S + 5 + 1 + S + S + S * S + 12 + 1 + 2 + 1,)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert info["iterations"] == 0 and info["census"] == {} and "class_id" not in info
    assert u.symbols == ("H", "O")


# ---- determinism ---------------------------------------------------------------------------------

def _episode(seed, actions, **kw):
    env = make(species=SMALL, iterations=60, decisions=len(actions), **kw)
    obs, info = env.reset(seed=seed)
    trace = [(obs, None, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        trace.append((obs, r, info))
    positions = env.unwrapped.sim.state.positions.copy()
    env.close()
    return trace, term, positions


def test_same_seed_same_episode_different_seed_differs():
    actions = [PAPER_WATER, OXYGEN_PAIRS, PAPER_WATER]
    a, term_a, pos_a = _episode(3, actions)
    b, term_b, pos_b = _episode(3, actions)
    assert term_a and term_b
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
        assert ia == ib
    np.testing.assert_array_equal(pos_a, pos_b)
    _, _, pos_c = _episode(4, actions)
    assert not np.array_equal(pos_a, pos_c)


def test_goal_list_draws_targets_from_the_seed_and_reset_option_picks_one():
    env = make(target=["H2O", "H2O2"], species="hydrogen=12,oxygen=6", iterations=5)
    drawn = []
    env.reset(seed=11)
    for _ in range(12):
        _, info = env.reset()
        drawn.append(info["target"])
    assert set(drawn) == {"H2O", "H2O2"}
    env.reset(seed=11)
    again = [env.reset()[1]["target"] for _ in range(12)]
    assert again == drawn
    o1, i1 = env.reset(options={"target": "H2O"})
    o2, i2 = env.reset(options={"target": "H2O2"})
    assert (i1["target"], i2["target"]) == ("H2O", "H2O2")
    assert not np.array_equal(o1, o2)  # the target descriptor is observed
    env.close()


# ---- the paper's settings ------------------------------------------------------------------------

def test_paper_water_setting_makes_water_and_oxygen_pairs_do_not():
    env = make(species="hydrogen=24,oxygen=12", iterations=2000)
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(PAPER_WATER)
    assert term and not trunc
    assert r == info["graded"] == 1.0
    assert info["exact"] == 1.0 and info["census"] == {"H2O": 12}
    assert info["bound"] == [1, 2] and info["orbitals"] == [[1, 1], [2, 0]]
    assert info["iterations"] == 2000
    env.reset(seed=0)
    _, r, _, _, info = env.step(OXYGEN_PAIRS)
    assert r < 1.0 and info["exact"] < 1.0
    assert "H2O2" in info["census"] and "H2" in info["census"]
    env.close()


def test_mid_run_constraint_change():
    env = make(species="hydrogen=12,oxygen=6", iterations=1000, decisions=2)
    obs0, _ = env.reset(seed=0)
    obs1, r1, term1, _, info1 = env.step(OXYGEN_PAIRS)
    assert not term1 and info1["decision"] == 1
    assert "H2O2" in info1["census"]
    obs2, r2, term2, _, info2 = env.step(PAPER_WATER)
    assert term2 and info2["decision"] == 2
    assert info2["census"] != info1["census"]
    assert r2 != r1 and r2 > r1
    assert info2["class_id"] != info1["class_id"]
    assert obs1[-1] == pytest.approx(0.5) and obs2[-1] == pytest.approx(1.0)  # progress
    with pytest.raises(RuntimeError, match="episode has ended"):
        env.step(PAPER_WATER)
    env.close()


# ---- every action is legal -----------------------------------------------------------------------

def test_random_actions_are_legal_and_canonicalised():
    env = make(species=SMALL, iterations=5)
    u = env.unwrapped
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(50):
        a = env.action_space.sample()
        env.reset()
        _, r, term, _, info = env.step(a)
        assert term and 0.0 <= r <= 1.0
        bound, orb = u.canonical(a)
        assert info["bound"] == bound.tolist() and info["orbitals"] == orb.tolist()
        assert info["class_id"] == u.class_id(a)
        # the canonical form is what the simulator runs and a fixed point of canonicalisation
        cb, co = u.canonical(np.concatenate([(bound - 1)[:, None], orb], axis=1).ravel())
        assert cb.tolist() == bound.tolist() and co.tolist() == orb.tolist()
    env.close()


def test_species_without_usable_partner_does_not_crash():
    # H: no capacity at all; O: capacity towards H only -> inert (H has none back): nothing bonds
    env = make(species=SMALL, iterations=50)
    env.reset(seed=0)
    _, r, term, _, info = env.step(np.array([0, 0, 0, 1, 2, 0]))
    assert term and r == 0.0 and info["census"] == {}
    env.close()
    # carbon has no usable partner in a three-species swarm; H and O still make water
    env = make(species="hydrogen=8,oxygen=4,carbon=2", iterations=50)
    env.reset(seed=0)
    a = np.array([0, 1, 1, 0, 1, 2, 0, 0, 3, 0, 0, 0])
    _, r, term, _, info = env.step(a)
    assert term and 0.0 <= r <= 1.0
    assert info["orbitals"][2] == [0, 0, 0]
    env.close()


# ---- the hydrogen rule ---------------------------------------------------------------------------

@pytest.mark.parametrize(("species", "target", "expected"), [
    ("hydrogen=8,oxygen=4", "H2O", 0),
    ("hydrogen=8,carbon=2", "CH4", 0),
    ("oxygen=8,carbon=4", "CO2", None),
])
def test_hydrogen_rule_follows_the_hydrogen_species(species, target, expected):
    env = make(target=target, species=species, iterations=5)
    u = env.unwrapped
    assert u.config.controller.hydrogen_type == expected
    if expected is not None:
        assert u.symbols[expected] == "H"
    env.close()


# ---- bad options ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("kw", "match"), [
    ({"reward": "bogus"}, r"reward: expected 'graded' or 'exact'"),
    ({"iterations": 0}, r"iterations: expected an integer >= 1"),
    ({"species": "hydrogen=4,unobtainium=2"}, r"species: unknown species \['unobtainium'\]"),
    ({"target": "H2O2", "species": "hydrogen=2,oxygen=1"}, r"more than the swarm's 3"),
    ({"target": ["H2O", "H2O2"]}, r"species: a list of targets needs one swarm"),
    ({"target": "CH4", "species": SMALL}, r"unknown symbol 'C'"),
])
def test_bad_options_raise_one_clear_value_error(kw, match):
    with pytest.raises(ValueError, match=match):
        make(**kw)


# ---- composition design ------------------------------------------------------------------


def test_composition_counts_apportion_the_budget():
    from swarm_chem_env.design.env import composition_counts

    assert composition_counts([0, 0], 36) == (18, 18)  # all zero: equal shares
    assert composition_counts([4, 2], 36) == (24, 12)  # 1 + 34·(2/3, 1/3): 22.67 → 23, 11.33 → 11
    assert composition_counts([1, 0], 36) == (35, 1)  # every species keeps one robot
    assert composition_counts([1, 1, 1], 10) == (4, 3, 3)  # ties to the earlier species
    assert sum(composition_counts([3, 1, 4], 50)) == 50
    with pytest.raises(ValueError, match="at least|>= 3"):
        composition_counts([1, 1, 1], 2)


def test_composition_env_builds_the_chosen_swarm_and_is_deterministic():
    import warnings

    from gymnasium.utils.env_checker import check_env

    from swarm_chem_env.design.canonical import encode_action
    from swarm_chem_env.design.swarm import design_swarm, run_episodes

    env = BondDesignEnv("ring:6", "oxygen=1,carbon=1", composition=36, iterations=150)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
    assert list(env.action_space.nvec[:2]) == [5, 5] and env.action_space.shape == (8,)
    setting = ((2, 2), ((2, 2), (2, 0)))
    act = np.concatenate([[4, 1], encode_action(*setting, 4)])
    out = []
    for _ in range(2):
        _, info0 = env.reset(seed=9)
        assert info0["composition"] == {"oxygen": 18, "carbon": 18}  # equal until chosen
        seed = env.sim.state.seed
        _, r, term, _, info = env.step(act)
        out.append((r, info["census"]))
    assert out[0] == out[1] and term
    assert info["composition"] == {"oxygen": 28, "carbon": 8}  # 1 + 34·(4/5, 1/5)
    assert env.sim.config.n_robots == 36 and info["action"] == act.tolist()
    # the episode is the plain episode of that swarm, setting and swarm seed
    cfg = design_swarm("ring:6", "oxygen=28,carbon=8")
    res = run_episodes(cfg, "ring:6", [(*setting, seed)], iterations=150)[0]
    assert (res.graded, res.exact) == (info["graded"], info["exact"])


def test_composition_needs_species_and_a_sequential_vector_env():
    from swarm_chem_env.design.make import design_vector_env
    from swarm_chem_env.design.vector import BondDesignVectorEnv, SequentialDesignVectorEnv

    with pytest.raises(ValueError, match="needs species"):
        BondDesignEnv("ring:6", composition=36)
    with pytest.raises(ValueError, match="at least one robot per species"):
        BondDesignEnv("ring:6", "oxygen=1,carbon=1", composition=1)
    with pytest.raises(ValueError, match="design_vector_env"):
        BondDesignVectorEnv(2, target="ring:6", species="oxygen=1,carbon=1", composition=36)
    vec = design_vector_env(2, target="ring:6", species="oxygen=1,carbon=1", composition=36,
                            iterations=50)
    assert isinstance(vec, SequentialDesignVectorEnv)
    vec.reset(seed=[3, 3])
    a = vec.single_action_space.sample()
    res = vec.decide(np.stack([a, a]))
    assert res[0][1] == res[1][1] and res[0][4]["composition"] == res[1][4]["composition"]
