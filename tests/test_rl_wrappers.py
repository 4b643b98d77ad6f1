"""``swarm_chem_v0`` under RL libraries' own PettingZoo wrappers: TorchRL's ``PettingZooWrapper``
(which BenchMARL builds on) and RLlib's ``ParallelPettingZooEnv``.

TorchRL turns every info entry into a fixed-shape tensor at construction, so the env's infos must
be numbers / fixed-shape arrays with the same keys at every step (the census is ``env.census()``;
``info_census`` puts a fixed list of formula counts into infos as ``census_counts``). Each test
skips when its library is not installed (extras ``torchrl`` and ``rllib`` in pyproject.toml).
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

from swarm_chem_env import load_config
from swarm_chem_env.envs import parallel as P

SMALL = load_config("water").with_counts(hydrogen=8, oxygen=4).replace(half_width=1.5)
FORMULAS = ("H2O", "H2")
MAX_CYCLES = 60
INFO_KEYS = {"molecules", "remaining_bonds", "velocity_error", "iteration", "census_counts"}
# the libraries' own notices (e.g. TorchRL: "PettingZoo in TorchRL is tested using version ==
# 1.24.3"), issued from their files whatever the env; everything else fails the test
THIRD_PARTY = tuple(os.sep + name + os.sep for name in ("torchrl", "tensordict", "ray", "torch"))


def make(**kw) -> P.SwarmChemParallelEnv:
    return P.parallel_env(SMALL, k_neighbours=4, max_cycles=MAX_CYCLES, info_census=FORMULAS,
                          **kw)


@pytest.fixture
def no_warnings_from_us():
    """Record every warning; fail on any not issued from TorchRL/tensordict/Ray/torch's own
    files (ours, gymnasium's or pettingzoo's checkers about our env, numpy's, ...)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    ours = [f"{w.category.__name__} at {w.filename}:{w.lineno}: {w.message}" for w in caught
            if not any(part in w.filename for part in THIRD_PARTY)]
    assert not ours, "\n".join(ours)


def test_torchrl_pettingzoo_wrapper(no_warnings_from_us):
    pytest.importorskip("torchrl", reason="needs TorchRL: pip install -e '.[torchrl]'")
    import torch
    from torchrl.envs import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    env = make()
    wrapped = PettingZooWrapper(env=env, use_mask=False, return_state=True, seed=3)
    # TorchRL's default parallel grouping, "<group>_<int>": one group per species
    groups = {"hydrogen": 8, "oxygen": 4}
    assert {g: len(a) for g, a in wrapped.group_map.items()} == groups
    assert sum(wrapped.group_map.values(), []) == env.possible_agents
    check_env_specs(wrapped)

    D = env.observation_space("hydrogen_0").shape[0]
    T = 50
    td = wrapped.rollout(T)
    assert td.batch_size == (T,)
    assert td["state"].shape == (T, *env.state_space.shape)
    for g, n in groups.items():
        assert td[g, "observation"].shape == (T, n, D)
        assert td[g, "action"].shape == (T, n, 2)
        nxt = td["next", g]
        assert nxt["observation"].shape == (T, n, D)
        assert nxt["reward"].shape == nxt["done"].shape == (T, n, 1)
        info = nxt["info"]
        assert set(info.keys()) == INFO_KEYS
        for k in INFO_KEYS - {"census_counts"}:
            assert info[k].shape == (T, n)
        assert info["census_counts"].shape == (T, n, len(FORMULAS))
        np.testing.assert_array_equal(info["iteration"][:, 0].numpy(), np.arange(T))
        assert not nxt["done"].any()
    # the last step's infos are the env's metrics and census (no reset in 50 < max_cycles steps)
    last = td["next", "oxygen", "info"][-1, 0]
    m, census = env.sim.metrics(), env.census()
    assert last["molecules"].item() == m.molecules
    assert last["remaining_bonds"].item() == m.remaining_bonds
    assert last["velocity_error"].item() == pytest.approx(m.velocity_error, rel=1e-6)
    np.testing.assert_array_equal(last["census_counts"].numpy(),
                                  [census.get(f, 0) for f in FORMULAS])
    # the delta rewards telescope to the final molecule count (team reward, shared)
    rew = td["next", "hydrogen", "reward"]
    assert torch.equal(rew, rew[:, :1].expand_as(rew))
    assert rew[:, 0].sum().item() == m.molecules

    # truncation after max_cycles: a rollout stops at the done step
    td = wrapped.rollout(2 * MAX_CYCLES)
    assert td.batch_size == (MAX_CYCLES,)
    assert td["next", "done"][-1].item() and td["next", "truncated"][-1].item()
    assert not td["next", "terminated"].any()
    assert td["next", "hydrogen", "truncated"][-1].all()


def test_rllib_parallel_pettingzoo_env(no_warnings_from_us):
    pytest.importorskip("ray.rllib", reason="needs RLlib: pip install -e '.[rllib]'")
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    env = make()
    wrapped = ParallelPettingZooEnv(env)
    agents = env.possible_agents
    assert set(wrapped.possible_agents) == set(agents)
    assert set(wrapped.observation_space.spaces) == set(wrapped.action_space.spaces) == set(agents)
    for a in agents:
        assert wrapped.observation_space[a] == env.observation_space(a)
        assert wrapped.action_space[a] == env.action_space(a)

    obs, infos = wrapped.reset(seed=2)
    assert wrapped.observation_space.contains(dict(obs))
    assert set(infos) == set(agents) and set(infos[agents[0]]) == INFO_KEYS
    wrapped.action_space.seed(2)
    for t in range(MAX_CYCLES):
        obs, rew, term, trunc, infos = wrapped.step(wrapped.action_space.sample())
        assert set(obs) == set(rew) == set(agents)
        assert set(term) == set(trunc) == {*agents, "__all__"}
        assert wrapped.observation_space.contains(dict(obs))
        info = infos[agents[-1]]
        assert set(info) == INFO_KEYS and info["iteration"] == t
        assert info["census_counts"].shape == (len(FORMULAS),)
        assert term["__all__"] is False
        assert trunc["__all__"] is (t == MAX_CYCLES - 1)
    assert env.agents == []
