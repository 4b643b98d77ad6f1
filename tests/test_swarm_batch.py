"""Compiled chunks and batches give the same bits as one step at a time, one swarm at a time."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_chem_env import Simulator, SwarmBatch, SwarmConfig, load_config
from swarm_chem_env.design.env import BondDesignEnv
from swarm_chem_env.design.swarm import design_swarm, run_episode, run_episodes
from swarm_chem_env.design.vector import BondDesignVectorEnv


def same_state(a, b) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in (
        "positions", "velocities", "heading", "bonds", "bond_counts", "bounded")) and \
        a.step == b.step


def stepwise(sim: Simulator, steps: int) -> np.ndarray:
    rows = []
    for _ in range(steps):
        m = sim.step()
        rows.append((m.iteration, m.velocity_error, m.remaining_bonds, m.molecules))
    return np.array(rows, float)


def test_chunked_run_equals_step_by_step():
    cfg = design_swarm("CH4")  # 24 H + 6 C: the chunking does not depend on the size
    a, b = Simulator(cfg, seed=4), Simulator(cfg, seed=4)
    res = a.run(2500)  # three compiled chunks (1000, 1000, 500)
    assert np.array_equal(res.metrics, stepwise(b, 2500))
    assert same_state(a.state, b.state)
    a.advance(700)
    stepwise(b, 700)
    assert same_state(a.state, b.state)


def one_anchor_bridge():
    """The holonomic bridge with one anchor, moved by position and by velocity: no
    Python-computed metric columns (they need two anchors), so the run goes in chunks that the
    schedule has to cut."""
    cfg = load_config("bridge-numerical")
    dt = cfg.world.dt
    d = cfg.to_dict()
    for sp in d["species"]:
        if sp["anchor"]:
            sp["count"] = 1
    d["anchor_positions"] = [[-1.0, -1.0]]
    d["anchor_schedule"] = [{"t": dt * 37, "anchor": 0, "position": [0.5, 0.25]},
                            {"t": dt * 80, "anchor": 0, "velocity": [0.2, -0.1],
                             "until": dt * 95}]
    return SwarmConfig.from_dict(d)


def test_chunks_are_cut_where_an_anchor_move_is_due():
    cfg = one_anchor_bridge()
    a, b = Simulator(cfg, seed=2), Simulator(cfg, seed=2)
    assert len(a.metric_columns) == 4  # no Python-computed columns: the chunked path
    res = a.run(300)
    assert np.array_equal(res.metrics, stepwise(b, 300))
    assert same_state(a.state, b.state)
    i = a.anchor_ids[0]
    assert not np.allclose(a.state.positions[i], (-1.0, -1.0))  # the moves did happen


def test_batch_swarms_equal_their_simulators_with_other_seeds_and_constraints():
    cfg = design_swarm("H2O")
    cons = [None, (np.array([1, 3]), np.array([[0, 3], [3, 0]])),
            (np.array([1, 2]), np.array([[1, 1], [2, 1]]))]  # (bound, orbitals)
    seeds = [5, 6, 7]
    batch = SwarmBatch(cfg, seeds, cons)
    rows = batch.advance(400)
    new = (np.array([1, 2]), np.array([[0, 2], [1, 0]]))
    batch.set_constraints(1, bound=new[0], orbitals=new[1])  # a change mid-run in one swarm only
    active = np.array([True, True, False])
    rows2 = batch.advance(300, active)
    assert np.isnan(rows2[2]).all()
    for b, (seed, c) in enumerate(zip(seeds, cons, strict=True)):
        sim = Simulator(cfg, seed=seed)
        if c is not None:
            sim.set_constraints(bound=c[0], orbitals=c[1])
        r = sim.run(400)
        assert np.array_equal(r.metrics, rows[b])
        if active[b]:
            if b == 1:
                sim.set_constraints(bound=new[0], orbitals=new[1])
            assert np.array_equal(sim.run(300).metrics, rows2[b])
        assert same_state(sim.state, batch.state(b))
        assert sim.census() == batch.census(b)


def test_run_episodes_equals_run_episode_with_and_without_early_stop():
    cfg = design_swarm("H2O")
    tasks = [((1, 2), ((0, 1), (2, 0)), 3), ((2, 2), ((1, 1), (1, 1)), 4),
             ((1, 2), ((0, 1), (2, 0)), 9)]
    for early in (None, 100):
        batch = run_episodes(cfg, "H2O", tasks, iterations=600, early_stop=early)
        for (b, o, s), r in zip(tasks, batch, strict=True):
            one = run_episode(cfg, "H2O", b, o, seed=s, iterations=600, early_stop=early)
            assert (r.class_id, r.iterations, r.exact, r.graded, r.census) == (
                one.class_id, one.iterations, one.exact, one.graded, one.census)
        if early is not None:  # the water setting saturates and stops early, the other not
            assert batch[0].iterations < 600 and batch[1].iterations == 600


def test_batch_refuses_an_anchor_schedule_and_bad_masks():
    with pytest.raises(ValueError, match="anchor_schedule.*Simulator"):
        SwarmBatch("bridge", [1, 2])
    batch = SwarmBatch(design_swarm("H2O"), [1, 2])
    with pytest.raises(ValueError, match=r"active: expected a bool array of shape \(2,\)"):
        batch.advance(5, [1, 0])
    with pytest.raises(ValueError, match="orbitals"):
        batch.set_constraints(0, bound=np.array([1, 1]), orbitals=np.full((2, 2), 9))


KW = dict(target="H2O", iterations=150, decisions=2)


def test_vector_env_sub_envs_follow_the_single_env_and_autoreset_next_step():
    venv = BondDesignVectorEnv(3, **KW)
    obs, _ = venv.reset(seed=10)
    venv.single_action_space.seed(0)
    acts = [np.stack([venv.single_action_space.sample() for _ in range(3)]) for _ in range(2)]
    steps = [venv.step(a) for a in acts]
    for k in range(3):
        env = BondDesignEnv(**KW)
        o, _ = env.reset(seed=10 + k)
        assert np.array_equal(o, obs[k])
        for (vo, vr, vt, _, vi), a in zip(steps, acts, strict=True):
            so, sr, st, _, si = env.step(a[k])
            assert np.array_equal(so, vo[k]) and sr == vr[k] and st == vt[k]
            assert si["class_id"] == vi["class_id"][k]
    assert steps[1][2].all()  # both decisions made: terminated
    o3, r3, t3, _, i3 = venv.step(acts[0])  # next-step autoreset: reset, action ignored
    assert not t3.any() and (r3 == 0).all() and (i3["decision"] == 0).all()


def test_vector_env_from_gymnasium_make_vec_and_same_step_mode():
    import gymnasium as gym

    venv = gym.make_vec("swarm_chem_env/BondDesign-v0", num_envs=2,
                        vectorization_mode="vector_entry_point", target="H2O", iterations=100)
    assert isinstance(venv, BondDesignVectorEnv)
    venv.reset(seed=1)
    obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
    assert term.all() and obs.shape == (2,) + venv.single_observation_space.shape
    same = BondDesignVectorEnv(2, autoreset_mode="same_step", target="H2O", iterations=100)
    same.reset(seed=1)
    o, r, t, _, inf = same.step(venv.action_space.sample())
    assert t.all() and inf["final_obs"][0].shape == venv.single_observation_space.shape
    assert (inf["reset_decision"] == 0).all()
    with pytest.raises(ValueError, match="autoreset_mode: expected one of"):
        BondDesignVectorEnv(2, autoreset_mode="later", target="H2O")


def test_sb3_vec_env_equals_dummy_vec_env():
    pytest.importorskip("stable_baselines3", reason="the rl extra")
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    from swarm_chem_env.design.sb3 import BondDesignVecEnv

    ours = BondDesignVecEnv(3, **KW)
    ref = DummyVecEnv([lambda: gym.make("swarm_chem_env/BondDesign-v0", **KW)
                       for _ in range(3)])
    ours.seed(21)
    ref.seed(21)
    assert np.array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(3)
    for _ in range(5):  # 2 decisions per episode: crosses two auto-resets
        a = np.stack([np.array([rng.integers(0, n) for n in ours.action_space.nvec])
                      for _ in range(3)])
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        for x, y in zip(i1, i2, strict=True):
            assert x["census"] == y["census"]
            if "terminal_observation" in y:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])


def test_a_simulator_and_a_batch_slot_declare_the_same_one_swarm_verbs():
    from swarm_chem_env.swarm_batch import OneSwarm, SwarmSlot

    cfg = design_swarm("H2O", "hydrogen=8,oxygen=4")
    sim = Simulator(cfg, seed=1)
    slot = SwarmSlot(SwarmBatch(cfg, [1, 2]), 1)
    assert isinstance(sim, OneSwarm) and isinstance(slot, OneSwarm)
    assert not isinstance(object(), OneSwarm)
    sim.reset(2)
    slot.reset(2)
    sim.advance(20)
    slot.advance(20)
    np.testing.assert_array_equal(sim.state.positions, slot.state.positions)
    assert sim.census() == slot.census()
