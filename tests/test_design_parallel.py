"""The per-species PettingZoo ParallelEnv over BondDesign-v0."""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from swarm_chem_env.design.env import BondDesignEnv
from swarm_chem_env.design.parallel import BondDesignParallelEnv

KW = dict(target="C2H8N2", species="hydrogen=8,nitrogen=2,carbon=2", iterations=40)
THIRD_PARTY = tuple(os.sep + name + os.sep for name in ("torchrl", "tensordict", "ray", "torch"))


def test_pettingzoo_parallel_api_without_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(BondDesignParallelEnv(**KW, decisions=2), num_cycles=6)
    ours = [str(w.message) for w in caught if not any(p in w.filename for p in THIRD_PARTY)]
    assert not ours, ours


def test_joined_rows_give_the_single_agent_episode_bit_for_bit():
    par = BondDesignParallelEnv(**KW, decisions=2)
    one = BondDesignEnv(**KW, decisions=2)
    assert par.possible_agents == ["hydrogen", "nitrogen", "carbon"]
    obs, _ = par.reset(seed=5)
    o1, _ = one.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(2):
        acts = {a: rng.integers(0, par.action_space(a).nvec) for a in par.agents}
        joined = np.concatenate([acts[a] for a in par.possible_agents])
        obs, rew, term, trunc, infos = par.step(acts)
        o1, r1, t1, _, i1 = one.step(joined)
        assert set(rew.values()) == {r1}
        assert all(v == t1 for v in term.values()) and not any(trunc.values())
        np.testing.assert_array_equal(par.state(), o1)
        for k, a in enumerate(par.possible_agents):
            np.testing.assert_array_equal(obs[a][:-3], o1)
            assert obs[a][-3:].tolist() == [float(j == k) for j in range(3)]
            assert infos[a]["class_id"] == i1["class_id"]
            np.testing.assert_array_equal(infos[a]["orbitals"], i1["orbitals"])
        assert par.last_info["census"] == i1["census"]
    assert par.agents == []


def test_bad_joint_actions_one_clear_error():
    env = BondDesignParallelEnv(**KW)
    env.reset(seed=0)
    good = {a: env.action_space(a).sample() for a in env.agents}
    with pytest.raises(ValueError, match="missing \\['carbon'\\]"):
        env.step({a: v for a, v in good.items() if a != "carbon"})
    with pytest.raises(ValueError, match="actions\\['hydrogen'\\]: expected an element"):
        env.step({**good, "hydrogen": np.array([9, 0, 0, 0])})
    with pytest.raises(KeyError, match="agent: expected one of"):
        env.action_space("oxygen")


# TorchRL's own notice about the PettingZoo version it was tested with, not about this env
@pytest.mark.filterwarnings("ignore:PettingZoo in TorchRL is tested:UserWarning")
def test_torchrl_and_rllib_take_it():
    pytest.importorskip("torchrl", reason="needs TorchRL: pip install -e '.[torchrl]'")
    from torchrl.envs import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    wrapped = PettingZooWrapper(env=BondDesignParallelEnv(**KW, decisions=3), use_mask=False,
                                return_state=True, seed=1)
    check_env_specs(wrapped)
    td = wrapped.rollout(3)
    assert td["next", "done"][-1].item()
    rew = td["next", "hydrogen", "reward"]
    assert rew.shape[0] == 3
    pytest.importorskip("ray.rllib", reason="needs RLlib: pip install -e '.[rllib]'")
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    env = ParallelPettingZooEnv(BondDesignParallelEnv(**KW))
    obs, infos = env.reset(seed=2)
    assert set(obs) == {"hydrogen", "nitrogen", "carbon"}
    obs, rew, term, trunc, infos = env.step(env.action_space.sample())
    assert term["__all__"] is True and len(set(rew.values())) == 1
