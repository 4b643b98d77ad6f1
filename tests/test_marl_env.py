"""The batched multi-agent env: bit-identical to swarm_chem_v0, TorchRL's spec checker, the task
registry, rewards, bad input, and a learned controller that beats RandomPolicy."""

from __future__ import annotations

import numpy as np
import pytest

import swarm_chem_env
from swarm_chem_env.agents import GibbsPolicy
from swarm_chem_env.marl import TASKS, SwarmBatchEnv, get_task
from swarm_chem_env.marl.evaluate import final_seeds, rollout, training_seeds
from swarm_chem_env.marl.tasks import Task, target_counts

SMALL = get_task("water-mini")


def _parallel(task, seed, **kw):
    env = swarm_chem_env.parallel_env(task.config(), k_neighbours=task.k_neighbours,
                                      info_census=(task.target,), **kw)
    obs, _ = env.reset(seed=seed)
    return env, obs


def _rows(env, obs):
    return np.stack([obs[a] for a in env.possible_agents])


def test_batched_env_follows_parallel_env_bit_for_bit():
    B, seeds = 3, [11, 12, 13]
    core = SwarmBatchEnv(SMALL, B)
    obs = core.reset(seeds=seeds)
    pes = [_parallel(SMALL, s) for s in seeds]
    for b, (pe, o) in enumerate(pes):
        assert np.array_equal(_rows(pe, o), obs[b])
    rng = np.random.default_rng(5)
    for _ in range(60):
        a = rng.uniform(-1.0, 1.0, size=(B, core.n_agents, 2))
        obs, reward, done = core.step(a)
        for b, (pe, _) in enumerate(pes):
            o, rew, term, trunc, info = pe.step(dict(zip(pe.possible_agents, a[b], strict=True)))
            assert np.array_equal(_rows(pe, o), obs[b])
            i0 = info[pe.possible_agents[0]]
            assert core.complete[b] == i0["census_counts"][0] == pe.census().get("H2O", 0)
            assert core.molecules[b] == i0["molecules"]
            assert core.metrics[b, 1] == i0["remaining_bonds"]
            assert core.metrics[b, 0] == i0["velocity_error"]
        # the census reward marks exactly the robots of complete molecules
        assert np.array_equal(reward.sum(axis=1), 3.0 * core.complete)
    assert not done.any()


def test_gibbs_on_the_batched_env_is_gibbs_on_swarm_chem_v0():
    task = SMALL.with_options(k_neighbours=SMALL.gibbs_k)
    res = rollout("gibbs", SMALL, [21, 22], steps=40)
    for b, seed in enumerate([21, 22]):
        pe, obs = _parallel(task, seed)
        pol = GibbsPolicy(pe.config, seed=seed)
        for t in range(40):
            obs, _, _, _, info = pe.step(pol(obs))
            assert res["complete"][b, t] == info[pe.possible_agents[0]]["census_counts"][0]


@pytest.mark.parametrize("group_by", ["all", "species"])
def test_torchrl_env_passes_check_env_specs(group_by):
    pytest.importorskip("torchrl")
    from torchrl.envs.utils import check_env_specs

    from swarm_chem_env.marl.torchrl_env import SwarmChemTorchRLEnv

    env = SwarmChemTorchRLEnv("water-mini", num_envs=3, seed=4, group_by=group_by)
    check_env_specs(env)
    td = env.rollout(5)
    assert td.batch_size == (3, 5)
    if group_by == "species":
        assert set(env.group_map) == {"hydrogen", "oxygen"}
        assert td["hydrogen", "observation"].shape == (3, 5, 24, env.core.obs_dim)


def test_torchrl_env_steps_like_the_core():
    pytest.importorskip("torchrl")
    import torch
    from tensordict import TensorDict

    from swarm_chem_env.marl.torchrl_env import SwarmChemTorchRLEnv

    env = SwarmChemTorchRLEnv("water-mini", num_envs=2, seed=30)
    core = SwarmBatchEnv("water-mini", 2, seed=30)
    td = env.reset()
    assert np.array_equal(td["agents", "observation"].numpy(), core.reset())
    a = np.random.default_rng(1).uniform(-1, 1, size=(2, 36, 2)).astype(np.float32)
    out = env.step(td.update(TensorDict({"agents": TensorDict(
        {"action": torch.from_numpy(a)}, batch_size=(2, 36))}, batch_size=(2,))))
    core.step(a.astype(np.float64))
    assert np.array_equal(out["next", "agents", "observation"].numpy(), core.obs)
    assert np.array_equal(out["next", "complete"].numpy()[:, 0], core.complete)


def test_tasks_registry():
    assert {"water-mini", "methane-mini", "polyamines-mini", "water", "methane"} <= set(TASKS)
    for name, n, most in (("water-mini", 36, 12), ("methane-mini", 30, 6),
                          ("polyamines-mini", 36, 3), ("water", 180, 60), ("methane", 180, 36)):
        t = get_task(name)
        assert t.n_robots == n and t.max_target == most
        c = t.config()
        assert c.n_species == 4  # the same row layout on every task
        assert c.world.half_width == pytest.approx(5.0 * np.sqrt(n / 180))
    assert target_counts(get_task("polyamines-mini").config(), "C2H8N2") == (8, 0, 2, 2)
    with pytest.raises(ValueError, match="expected one of"):
        get_task("water-max")


@pytest.mark.parametrize("reward", ["census_delta", "molecules_delta", "bond_satisfaction"])
def test_other_rewards(reward):
    task = SMALL.with_options(reward=reward)
    core = SwarmBatchEnv(task, 2, seed=3)
    core.reset()
    prev_c, prev_m = core.complete.copy(), core.molecules.copy()
    a = np.random.default_rng(0).uniform(-1, 1, size=(2, 36, 2))
    _, r, _ = core.step(a)
    if reward == "census_delta":
        assert np.array_equal(r[:, 0], core.complete - prev_c)
    elif reward == "molecules_delta":
        assert np.array_equal(r[:, 0], core.molecules - prev_m)
    else:
        bound = core._bound_r.astype(float)
        assert np.allclose(r, core.counts.sum(axis=2) / bound)


def test_horizon_and_masked_reset():
    core = SwarmBatchEnv(SMALL.with_options(horizon=3), 2, seed=0)
    core.reset()
    a = np.zeros((2, 36, 2))
    for _ in range(3):
        _, _, done = core.step(a)
    assert done.all()
    with pytest.raises(RuntimeError, match="reset them first"):
        core.step(a)
    core.reset(mask=np.array([True, False]))
    assert list(core.t) == [0, 3] and list(core.episode_seeds) == [2, 1]


def test_bad_input_one_clear_error():
    core = SwarmBatchEnv(SMALL, 2)
    core.reset()
    with pytest.raises(ValueError, match=r"expected shape \(2, 36, 2\)"):
        core.step(np.zeros((2, 35, 2)))
    with pytest.raises(ValueError, match="not clipped"):
        core.step(np.full((2, 36, 2), 1.5))
    with pytest.raises(ValueError, match="not clipped"):
        core.step(np.full((2, 36, 2), np.nan))
    with pytest.raises(ValueError, match="num_envs: expected an integer >= 1"):
        SwarmBatchEnv(SMALL, 0)
    with pytest.raises(ValueError, match="reward expected one of"):
        from swarm_chem_env.marl import register_task

        register_task(Task("x-mini", "water", (("hydrogen", 4), ("oxygen", 2)), 10, 4, "H2O", 1,
                           reward="speed"))


def test_evaluation_seeds_are_fresh():
    from swarm_chem_env.experiments.seeds import MARL_EVAL

    assert all(s in MARL_EVAL for s in final_seeds(16))
    first = training_seeds(3)
    assert first not in MARL_EVAL and first + 10**6 - 1 not in MARL_EVAL


@pytest.mark.heavy
def test_a_short_imitation_run_beats_random_policy():
    """Behaviour cloning of GibbsPolicy on a tiny budget (8 swarms x 150 steps, ~3 s) must hold
    more complete H2O than RandomPolicy on the same 8 fresh swarms (measured: 6.1 against 4.75;
    an untrained network or a broken pipeline sits at or below the random level)."""
    pytest.importorskip("torch")
    from swarm_chem_env.marl.imitation import BCConfig, clone
    from swarm_chem_env.marl.models import load_policy

    task = SMALL.with_options(horizon=150)
    cfg = BCConfig(task=task, encoder="mlp", num_envs=8, steps=150, epochs=6, batch=512,
                   dagger_rounds=0, eval_seeds=2)
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        clone(cfg, Path(d), log=lambda s: None)
        net, ck = load_policy(Path(d) / "policy.pt")
    assert ck["meta"]["frames"] == 1200
    seeds = final_seeds(8)
    learned = rollout(net, task, seeds)["complete"][:, -1].mean()
    random = rollout("random", task, seeds)["complete"][:, -1].mean()
    assert learned > random + 0.75, (learned, random)
