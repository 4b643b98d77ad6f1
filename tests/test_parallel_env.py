"""The ``swarm_chem_v0`` ParallelEnv: PettingZoo's checkers, seeding, spaces, locality, the
Gibbs-policy equivalence with the core, the baseline's outcome, SuperSuit + SB3, validation."""

from __future__ import annotations

import os
import warnings

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # render_mode="human" without a display
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from gymnasium.utils.env_checker import data_equivalence  # noqa: E402

with warnings.catch_warnings():  # pettingzoo.test imports PettingZoo's own example envs, which
    # warn about their old creation API on import; nothing of ours is involved
    warnings.filterwarnings("ignore", "The old environment creation API", DeprecationWarning)
    from pettingzoo.test import (  # noqa: E402
        api_test,
        parallel_api_test,
        parallel_seed_test,
        render_test,
    )

from swarm_chem_env.agents import GibbsPolicy, RandomPolicy  # noqa: E402
from swarm_chem_env import Simulator, load_config  # noqa: E402
from swarm_chem_env.envs import parallel as P  # noqa: E402
from swarm_chem_env.envs.rewards import (  # noqa: E402
    BondSatisfactionReward,
    MoleculeCountReward,
)
from swarm_chem_env.metrics import census as slow_census  # noqa: E402
from swarm_chem_env.physics.observation import ObsLayout  # noqa: E402

# Small swarms in a 3 m arena: fast, crowded enough to bond, and with initial velocities up to
# 0.9 * 1.5 = 1.35 m/s > v_max, so the unclipped start is inside the tests.
SMALL = {
    "water": load_config("water").with_counts(hydrogen=8, oxygen=4).replace(half_width=1.5),
    "methane": load_config("methane").with_counts(hydrogen=8, carbon=2).replace(half_width=1.5),
    "oxocarbon": load_config("oxocarbon").with_counts(oxygen=8, carbon=4)
    .replace(half_width=1.5),
}
# ... and, for the API checkers only, the bridge (20 differential-drive robots with native
# (linear, angular) actions, two anchors, a polygon arena sensed by rays)
CONFIGS = {**SMALL, "bridge": load_config("bridge"),
           "bridge-holonomic": load_config("bridge")}
REWARDS = {"delta": lambda: MoleculeCountReward("delta"),
           "count": lambda: MoleculeCountReward("count"),
           "bond": BondSatisfactionReward}
GRID = [("water", 4, "delta"), ("water", 48, "bond"), ("methane", 48, "delta"),
        ("methane", 4, "bond"), ("oxocarbon", 4, "count"), ("oxocarbon", 48, "bond"),
        ("bridge", 48, "delta"), ("bridge-holonomic", 8, "bond")]
GRID_IDS = [f"{c}-K{k}-{r}" for c, k, r in GRID]


def _mode(preset: str) -> dict:
    return {"action_mode": "holonomic"} if preset == "bridge-holonomic" else {}


def make(preset="water", k=4, reward="delta", **kw):
    return P.parallel_env(CONFIGS[preset], k_neighbours=k, reward_fn=REWARDS[reward](),
                          **_mode(preset), **kw)


@pytest.fixture
def no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# ---- PettingZoo's checkers ------------------------------------------------------------------
@pytest.mark.parametrize("preset,k,reward", GRID, ids=GRID_IDS)
def test_parallel_api(preset, k, reward, no_warnings):
    parallel_api_test(make(preset, k, reward), num_cycles=400)  # truncates at 400, twice


@pytest.mark.heavy
@pytest.mark.parametrize("preset,k,reward", GRID, ids=GRID_IDS)
def test_parallel_seed(preset, k, reward, no_warnings):
    # 40 cycles, not PettingZoo's default 500: every observation, reward and info of two
    # same-seed envs compared over 40 steps (the long same-seed runs are pinned elsewhere; the
    # checker's own per-agent comparisons and action draws are most of this test's time)
    parallel_seed_test(lambda: make(preset, k, reward), num_cycles=40)


@pytest.mark.parametrize("preset,k,reward", GRID, ids=GRID_IDS)
def test_aec_api(preset, k, reward, no_warnings):
    if preset.startswith("bridge"):
        # the bridge species are named "o_like" / "c_like", so agents "o_like_0" do not match
        # PettingZoo's recommended "<letters>_<number>" (a recommendation, not an API rule)
        warnings.filterwarnings("ignore", "We recommend agents to be named", UserWarning)
    env = P.env(CONFIGS[preset], k_neighbours=k, reward_fn=REWARDS[reward](), max_cycles=150,
                **_mode(preset))
    api_test(env, num_cycles=200)  # play_test runs into the truncation at 150


@pytest.mark.parametrize("preset", ["water", "oxocarbon"])
def test_render(preset, no_warnings):
    render_test(lambda render_mode=None: P.env(SMALL[preset], render_mode=render_mode))


# ---- names, spaces, state -------------------------------------------------------------------
def test_agent_names_follow_robot_ids():
    names = P.agent_names("water")
    assert names[:2] == ["hydrogen_0", "hydrogen_1"] and names[119] == "hydrogen_119"
    assert names[120] == "oxygen_0" and names[-1] == "oxygen_59" and len(names) == 180
    sim = Simulator("water", seed=1)
    # robot-id order = simulator rows: the first 120 rows are hydrogen (type 0)
    assert (sim.state.species[:120] == 0).all() and (sim.state.species[120:] == 1).all()
    env = P.parallel_env("water")
    assert env.possible_agents == names and env.config == load_config("water")
    assert isinstance(env.sim, Simulator)


def test_spaces_and_repr():
    env = make("water", 48, "bond", max_cycles=77)
    S = env.config.n_species
    a = env.possible_agents[3]
    assert env.observation_space(a).shape == (ObsLayout(S, 48).size,)
    assert env.observation_space(a) is env.observation_space(a)
    assert env.action_space(a) is env.action_space(a)
    assert env.observation_space(a) == env.observation_space(env.possible_agents[0])
    act = env.action_space(a)
    assert act.shape == (2,) and act.dtype == np.float32
    np.testing.assert_array_equal(act.high, [1.0, 1.0])
    M = env.config.max_bond
    assert env.state_space.shape == (12 * (4 + S + S * M),)
    assert env.metadata == {"name": "swarm_chem_v0", "render_modes": ["human", "rgb_array"],
                            "render_fps": 30, "is_parallelizable": True}
    r = repr(env)
    assert "BondSatisfactionReward()" in r and "k_neighbours=48" in r and "max_cycles=77" in r
    assert "MoleculeCountReward(mode='delta')" in repr(P.parallel_env("water"))
    with pytest.raises(KeyError, match="unknown agent"):
        env.observation_space("helium_0")
    assert P.raw_env is P.SwarmChemParallelEnv


def _rollout_obs(env, policy, steps, seed):
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset(seed)
    yield obs
    for _ in range(steps):
        obs, *_ = env.step(policy(obs))
        yield obs


@pytest.mark.parametrize("preset", sorted(SMALL))
@pytest.mark.parametrize("policy", ["gibbs", "random"])
def test_observations_inside_space(preset, policy):
    env = make(preset, 48, "delta")
    pol = (GibbsPolicy(env.config) if policy == "gibbs" else RandomPolicy(env.config, seed=3))
    space = env.observation_space(env.possible_agents[0])
    vmax = env.config.world.v_max
    for t, obs in enumerate(_rollout_obs(env, pol, 300, seed=11)):
        rows = np.stack(list(obs.values()))
        assert rows.dtype == np.float32
        assert (rows >= space.low).all() and (rows <= space.high).all(), f"step {t}"
        assert env.state_space.contains(env.state())
        if t == 0:  # the unclipped initial velocities exceed v_max: the bound must cover them
            assert np.abs(rows[:, :2]).max() > vmax
            assert all(space.contains(o) for o in obs.values())


def test_state_layout():
    env = make("water", 4)
    env.reset(seed=2)
    pol = GibbsPolicy(env.config, seed=2)
    obs = env.reset(seed=2)[0]
    for _ in range(150):
        obs = env.step(pol(obs))[0]
    st = env.sim.state
    S, M = env.config.n_species, env.config.max_bond
    rows = env.state().reshape(12, 4 + S + S * M)
    np.testing.assert_array_equal(rows[:, :2], st.positions.astype(np.float32))
    np.testing.assert_array_equal(rows[:, 2:4], st.velocities.astype(np.float32))
    np.testing.assert_array_equal(rows[:, 4:4 + S].argmax(1), st.species)
    ids = rows[:, 4 + S:].reshape(12, S, M)
    np.testing.assert_array_equal((ids >= 0).sum(2), st.bond_counts)
    assert st.bond_counts.sum() > 0  # bonds exist, so the id block was exercised
    for i in range(12):
        for k in range(S):
            np.testing.assert_array_equal(ids[i, k, :st.bond_counts[i, k]],
                                          st.bonds[i, k, :st.bond_counts[i, k]])


# ---- reset, infos, seeding ------------------------------------------------------------------
def test_reset_infos_and_step_infos():
    env = make("water", 4)
    obs, infos = env.reset(seed=4)
    assert set(obs) == set(infos) == set(env.possible_agents) == set(env.agents)
    info = infos["oxygen_0"]
    bound_total = 8 * 1 + 4 * 2
    assert info == {"molecules": 0, "remaining_bonds": bound_total, "velocity_error": 0.0,
                    "iteration": -1}
    assert env.census() == {}
    assert all(v is info for v in infos.values())  # one shared dict
    dtypes = {"molecules": np.int64, "remaining_bonds": np.int64, "velocity_error": np.float64,
              "iteration": np.int64}
    # opt-in census counts: a fixed list of formulas, one int64 array of that length
    formulas = ("H2O", "H2", "HO")
    env2 = make("water", 4, info_census=formulas)
    obs2, infos2 = env2.reset(seed=4)
    assert env2.info_census == formulas
    np.testing.assert_array_equal(infos2["oxygen_0"]["census_counts"], [0, 0, 0])
    pol, pol2 = GibbsPolicy(env.config, seed=4), GibbsPolicy(env.config, seed=4)
    seen = set()
    for t in range(200):
        obs, rew, term, trunc, infos = env.step(pol(obs))
        info = infos["hydrogen_0"]
        assert {k: type(v) for k, v in info.items()} == dtypes  # fixed keys, numpy scalars
        assert info["iteration"] == t
        census = env.census()
        assert sum(census.values()) == info["molecules"]
        assert census == env.sim.census() and list(census) == list(env.sim.census())
        m = env.sim.metrics()
        assert (info["molecules"], info["remaining_bonds"], info["velocity_error"]) == (
            m.molecules, m.remaining_bonds, m.velocity_error)
        assert not any(term.values()) and not any(trunc.values())
        obs2, _, _, _, infos2 = env2.step(pol2(obs2))
        counts = infos2["oxygen_0"]["census_counts"]
        assert counts.dtype == np.int64 and counts.shape == (3,)
        np.testing.assert_array_equal(counts, [census.get(f, 0) for f in formulas])
        seen |= {f for f in census if census[f]}
    assert info["molecules"] > 0
    assert "H2O" in seen
    with pytest.raises(ValueError, match="Hill order.*'H2O'"):
        make("water", 4, info_census=("OH2",))
    with pytest.raises(ValueError, match="not a formula"):
        make("water", 4, info_census=("Xe2",))
    with pytest.raises(ValueError, match="tuple of formulas"):
        make("water", 4, info_census="H2O")
    with pytest.raises(RuntimeError, match="reset"):
        make("water", 4).census()


@pytest.mark.parametrize("preset", ["water", "methane", "polyamines", "oxocarbon"])
def test_fast_census_equals_metrics_census(preset):
    from swarm_chem_env.envs._census import CensusCounter
    from swarm_chem_env.metrics import _census_by_groups

    cfg = load_config(preset)
    sim = Simulator(cfg, seed=5)
    count = CensusCounter(cfg.symbols, cfg.n_robots)
    seen = set()
    for t in range(600):
        sim.step()
        if t % 20 == 0 or t < 3:
            st = sim.state
            c = count(st)
            assert c == slow_census(st.species, st.bonds, st.bond_counts, st.bounded,
                                    cfg.symbols)
            # ... and the group-by-group Python tally, which shares no code with the kernel
            assert list(c.items()) == list(_census_by_groups(
                st.species, st.bonds, st.bond_counts, st.bounded, cfg.symbols).items())
            assert list(c) == list(sim.census())  # same order
            seen.update(c)
    assert seen  # molecules were counted
    # pooled symbols: two types sharing "H" are counted together, as metrics.census does
    pooled = CensusCounter(("H", "O", "H", "C"), cfg.n_robots)
    st = sim.state
    assert pooled(st) == slow_census(st.species, st.bonds, st.bond_counts, st.bounded,
                                     ("H", "O", "H", "C"))


def test_truncation_and_terminal_infos():
    env = make("water", 4, max_cycles=5)
    obs, _ = env.reset(seed=1)
    pol = RandomPolicy(env.config, seed=1)
    for t in range(5):
        obs, rew, term, trunc, infos = env.step(pol(obs))
        assert not any(term.values())
        assert all(trunc.values()) == (t == 4)
    assert env.agents == []
    a, b = env.possible_agents[:2]
    assert infos[a] == infos[b] and infos[a] is not infos[b]  # own dicts at the last step
    with pytest.raises(RuntimeError, match="reset"):
        env.step(pol(obs))
    env.reset()
    assert env.agents == env.possible_agents


def test_seeding_conventions():
    cfg = SMALL["water"].replace(seed=9)
    e1, e2 = P.parallel_env(cfg), P.parallel_env(cfg)
    o1, _ = e1.reset()  # first unseeded reset: the config's seed
    o2, _ = e2.reset(seed=9)
    assert e1.episode_seed == 9 and data_equivalence(o1, o2)
    # later unseeded resets: fresh episodes, reproducible from the last explicit seed
    o1b, _ = e1.reset()
    o2b, _ = e2.reset()
    assert e1.episode_seed != 9 and e1.episode_seed == e2.episode_seed
    assert data_equivalence(o1b, o2b) and not data_equivalence(o1, o1b)
    with pytest.raises(ValueError, match="seed"):
        e1.reset(seed=-1)


@pytest.mark.parametrize("preset", ["water", "oxocarbon"])
def test_same_seed_same_rollout_multistep(preset):
    def rollout(seed):
        env = make(preset, 48, "bond")
        obs, infos = env.reset(seed=seed)
        pol = GibbsPolicy(env.config, seed=seed)
        out = [(obs, infos)]
        for _ in range(200):
            obs, rew, term, trunc, infos = env.step(pol(obs))
            out.append((obs, rew, infos))
        return out

    a, b, c = rollout(21), rollout(21), rollout(22)
    assert all(data_equivalence(x, y) for x, y in zip(a, b, strict=True))
    assert not data_equivalence(a[-1], c[-1])
    assert not data_equivalence(a[0][0], c[0][0])


# ---- the Gibbs policy: locality, equivalence with the core, outcome -------------------------
def _settled_water(steps=150, seed=3, k=48):
    env = P.parallel_env("water", k_neighbours=k)
    obs, _ = env.reset(seed=seed)
    pol = GibbsPolicy(env.config, seed=seed)
    for _ in range(steps):
        obs = env.step(pol(obs))[0]
    return env, pol, obs


def test_policy_action_depends_on_own_row_only():
    env, pol, obs = _settled_water()
    rows = np.stack(list(obs.values()))
    ids = np.arange(env.sim.n)
    base = pol.act(rows, ids, pol.step)
    rng = np.random.default_rng(0)
    nb = np.diff(env.sim.sense().nbr_start)
    for i in (int(np.argmax(nb)), 0, 150):
        scrambled = rng.uniform(-3, 3, rows.shape).astype(np.float32)
        scrambled[i] = rows[i]
        np.testing.assert_array_equal(pol.act(scrambled, ids, pol.step)[i], base[i])
        # the dict interface: other agents' observations replaced, own action unchanged
        d = {a: scrambled[k] for k, a in enumerate(env.agents)}
        saved_step = pol.step
        np.testing.assert_array_equal(pol(d)[env.agents[i]], base[i])
        pol.step = saved_step
    assert nb.max() > 10  # robot argmax really has neighbours whose rows were scrambled


def test_far_robot_does_not_change_action():
    env, pol, _ = _settled_water()
    st = env.sim.state.copy()
    lam = env.config.world.sensing
    pos = st.positions
    i = int(np.argmax(np.diff(env.sim.sense().nbr_start)))
    d = np.linalg.norm(pos - pos[i], axis=1)
    j = int(np.argmax(d))
    moved = st.copy()
    moved.positions[j] = moved.positions[j] + np.array([0.5, -0.5])
    assert d[j] > 3 * lam and np.linalg.norm(moved.positions[j] - pos[i]) > 3 * lam
    rows = []
    for s in (st, moved):
        sim = Simulator(env.config, seed=st.seed)
        sim.set_state(s)
        rows.append(sim.observations(48))
    np.testing.assert_array_equal(rows[0][i], rows[1][i])
    assert not np.array_equal(rows[0], rows[1])  # the move is seen (by j at least)
    ids = np.arange(env.sim.n)
    a0 = pol.act(rows[0], ids, st.step)[i]
    a1 = pol.act(rows[1], ids, st.step)[i]
    np.testing.assert_array_equal(a0, a1)


def test_env_with_gibbs_policy_equals_builtin_controller():
    """Bit for bit, 300 steps of the full water preset, K = 64 >= every neighbourhood."""
    seed = 5
    env = P.parallel_env("water", k_neighbours=64)
    obs, _ = env.reset(seed=seed)
    pol = GibbsPolicy(env.config, seed=seed)
    sim = Simulator(env.config, seed=seed)
    max_nbrs = 0
    for t in range(300):
        max_nbrs = max(max_nbrs, env.sim.sense().max_neighbours)
        obs, rew, term, trunc, infos = env.step(pol(obs))
        m = sim.step()
        a, b = env.sim.state, sim.state
        for f in ("positions", "velocities", "bonds", "bond_counts", "bounded"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), f"{f} differs at step {t}"
        assert infos["hydrogen_0"]["molecules"] == m.molecules
    assert 10 < max_nbrs <= 64
    assert m.molecules > 30


def test_gibbs_policy_forms_water():
    env = P.parallel_env("water")
    obs, _ = env.reset(seed=1)
    pol = GibbsPolicy(env.config, seed=1)
    for _ in range(3000):
        obs, rew, term, trunc, infos = env.step(pol(obs))
    info = infos["oxygen_0"]
    assert info["molecules"] >= 55, info
    assert env.census().get("H2O", 0) >= 50


# ---- rewards --------------------------------------------------------------------------------
def test_rewards():
    cfg = SMALL["water"]
    seed = 6
    envs = {k: P.parallel_env(cfg, k_neighbours=4, reward_fn=f()) for k, f in REWARDS.items()}
    pols = {k: GibbsPolicy(cfg, seed=seed) for k in envs}
    obs = {k: e.reset(seed=seed)[0] for k, e in envs.items()}
    total = 0.0
    for _ in range(200):
        out = {k: envs[k].step(pols[k](obs[k])) for k in envs}
        obs = {k: o[0] for k, o in out.items()}
        rew = {k: o[1] for k, o in out.items()}
        info = out["delta"][4]["hydrogen_0"]
        assert len(set(rew["delta"].values())) == 1  # team reward
        total += rew["delta"]["hydrogen_0"]
        assert rew["count"]["oxygen_1"] == info["molecules"] / (12 // 2)
        st = envs["bond"].sim.state
        expect = st.bond_counts.sum(1) / np.where(st.species == 0, 1.0, 2.0)
        got = np.array([rew["bond"][a] for a in envs["bond"].possible_agents])
        np.testing.assert_array_equal(got, expect)
        assert ((got >= 0) & (got <= 1)).all()
        assert all(type(r) is float for r in rew["bond"].values())
    assert total == info["molecules"]  # the delta rewards telescope
    assert got.max() == 1.0


def test_reward_fn_validation():
    with pytest.raises(ValueError, match="mode"):
        MoleculeCountReward("sum")
    with pytest.raises(TypeError, match="reward_fn"):
        P.parallel_env("water", reward_fn=3)
    env = P.parallel_env(SMALL["water"], reward_fn=lambda sim, m, p: np.zeros(3))
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(RandomPolicy(env.config, seed=0)(obs))

    class Stateful:
        resets = 0

        def reset(self, sim):
            self.resets += 1

        def __call__(self, sim, m, p):
            return np.full(sim.n, float(m.iteration))

    fn = Stateful()
    env = P.parallel_env(SMALL["water"], reward_fn=fn)
    obs, _ = env.reset(seed=0)
    env.reset(seed=1)
    assert fn.resets == 2
    rew = env.step(RandomPolicy(env.config, seed=0)(obs))[1]
    assert set(rew.values()) == {0.0}


# ---- action validation ----------------------------------------------------------------------
def test_action_validation():
    env = make("water", 4)
    obs, _ = env.reset(seed=0)
    good = RandomPolicy(env.config, seed=0)(obs)
    missing = dict(good)
    del missing["oxygen_2"]
    with pytest.raises(KeyError, match="oxygen_2"):
        env.step(missing)
    with pytest.raises(KeyError, match="unknown agent"):
        env.step({**good, "helium_0": np.zeros(2)})
    for bad in (np.array([1.5, 0.0]), np.array([np.nan, 0.0]), np.array([0.0, -np.inf]),
                np.zeros(3), np.zeros((1, 2)), "fast"):
        with pytest.raises(ValueError, match=r"expected .*found"):
            env.step({**good, "hydrogen_5": bad})
    assert env.sim.state.step == 0  # nothing was applied
    # the box's edges (and a hair beyond, float rounding) are accepted, as float64 or lists
    edge = {**good, "hydrogen_0": np.array([1.0, -1.0]), "hydrogen_1": [1.0 + 1e-7, 0.0]}
    env.step(edge)
    assert env.sim.state.step == 1
    np.testing.assert_array_equal(env.sim.state.velocities[0], [1.0, -1.0])
    with pytest.raises(ValueError, match="k_neighbours"):
        P.parallel_env("water", k_neighbours=-1)
    with pytest.raises(ValueError, match="render_mode"):
        P.parallel_env("water", render_mode="ansi")
    with pytest.raises(TypeError, match="valid options"):
        P.parallel_env("water", k_neighbors=4)
    with pytest.raises(RuntimeError, match="reset"):
        P.parallel_env("water").step({})


# ---- rendering ------------------------------------------------------------------------------
def test_rgb_array_headless_and_record_episode(tmp_path, no_warnings):
    env = make("water", 4, render_mode="rgb_array")
    with pytest.raises(RuntimeError, match="reset"):
        env.render()
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (600, 600, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3  # walls, robots, text
    iio = pytest.importorskip("imageio.v3")
    path = P.record_episode(P.parallel_env(SMALL["water"]), GibbsPolicy(SMALL["water"]),
                            tmp_path / "water.gif", steps=20, every=5, seed=0)
    frames = iio.imread(path, index=None)
    assert frames.shape[0] == 5 and frames.shape[-1] in (3, 4)


def test_render_without_mode_warns():
    env = make("water", 4)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render mode"):
        assert env.render() is None


# ---- vectorised training --------------------------------------------------------------------
def test_supersuit_sb3_ppo_smoke():
    ss = pytest.importorskip("supersuit")
    sb3 = pytest.importorskip("stable_baselines3")
    penv = P.parallel_env(SMALL["water"], k_neighbours=4, max_cycles=40,
                          reward_fn=BondSatisfactionReward())
    venv = ss.pettingzoo_env_to_vec_env_v1(penv)
    venv = ss.concat_vec_envs_v1(venv, num_vec_envs=1, num_cpus=0,
                                 base_class="stable_baselines3")
    assert venv.num_envs == 12
    # no PPO(seed=...): SB3 then calls venv.seed(), which SuperSuit 3.11's ConcatVecEnv lacks
    model = sb3.PPO("MlpPolicy", venv, n_steps=16, batch_size=48, n_epochs=1, device="cpu",
                    verbose=0)
    model.learn(total_timesteps=256)  # 2 rollouts of 16 x 12, across a truncation at 40
    obs = venv.reset()
    assert obs.shape == (12, penv.observation_space("hydrogen_0").shape[0])
    act, _ = model.predict(obs, deterministic=True)
    assert act.shape == (12, 2)
    venv.close()


# ---- batched dicts --------------------------------------------------------------------------
def test_batched_dict_is_a_dict_and_forgets_its_batch_when_modified():
    import pickle

    from swarm_chem_env.batch import BatchedDict, batch_of

    names = ["a_0", "a_1", "a_2"]
    arr = np.arange(6.0).reshape(3, 2)
    d = BatchedDict(names, arr)
    assert isinstance(d, dict) and list(d) == names
    assert all(np.shares_memory(d[k], arr) and np.array_equal(d[k], arr[i])
               for i, k in enumerate(names))
    assert batch_of(d, names) is arr and batch_of(d, names[::-1]) is None
    assert batch_of(dict(d), names) is None  # a plain dict is stacked by the consumer
    assert type(pickle.loads(pickle.dumps(d))) is dict
    for mutate in (lambda x: x.__setitem__("a_0", np.zeros(2)), lambda x: x.pop("a_1"),
                   lambda x: x.update(a_3=np.zeros(2)), lambda x: x.__delitem__("a_2"),
                   lambda x: x.popitem(), lambda x: x.clear(), lambda x: x.setdefault("z", 0)):
        e = BatchedDict(names, arr.copy())
        mutate(e)
        assert batch_of(e, names) is None


def test_policies_give_the_same_actions_from_plain_and_batched_observations():
    env = P.parallel_env(SMALL["water"], k_neighbours=8)
    obs, _ = env.reset(seed=5)
    for _ in range(30):
        obs, *_ = env.step(GibbsPolicy(env.config, seed=5)(obs))
    a = GibbsPolicy(env.config, seed=5)(obs)
    b = GibbsPolicy(env.config, seed=5)(dict(obs))  # plain dict: the stacking path
    shuffled = dict(reversed(list(obs.items())))  # any order of agents
    c = GibbsPolicy(env.config, seed=5)(shuffled)
    for k in env.agents:
        assert np.array_equal(a[k], b[k]) and np.array_equal(a[k], c[k])
    # the env accepts both an actions BatchedDict and a plain dict, with the same result
    env2 = P.parallel_env(SMALL["water"], k_neighbours=8)
    env2.reset(seed=5)
    env.reset(seed=5)
    o1 = env.step(a)[0]
    o2 = env2.step(dict(a))[0]
    assert all(np.array_equal(o1[k], o2[k]) for k in env.agents)


def test_last_metrics_is_the_row_the_infos_report():
    env = P.parallel_env(SMALL["water"])
    assert env.last_metrics is None
    _, infos = env.reset(seed=2)
    m = env.last_metrics
    first = infos[env.agents[0]]
    assert m.molecules == first["molecules"] and m.remaining_bonds == first["remaining_bonds"]
    _, _, _, _, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
    assert env.last_metrics.iteration == m.iteration + 1
