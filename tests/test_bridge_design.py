"""Bridge targets in the design stack: the probe, the scores, the swarm, the env, the search."""

from __future__ import annotations

import contextlib
import io
import json
import math
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import swarm_chem_env  # noqa: F401  (registers the envs)
from swarm_chem_env import Simulator
from swarm_chem_env.design.bridge import (
    BridgeProbe,
    anchor_places,
    bridge_probe,
    max_distance,
    score_checks,
)
from swarm_chem_env.design.bridge_env import BridgeDesignEnv, BridgeDesignVectorEnv
from swarm_chem_env.design.canonical import encode_action
from swarm_chem_env.design.search import search
from swarm_chem_env.design.swarm import design_swarm, run_episodes
from swarm_chem_env.design.targets import BRIDGE_SYMBOLS, BridgeTarget, parse_target, score

REPO = Path(__file__).resolve().parents[1]
#: the paper's bridge rules (spec §5): O-like [O 2, C 1, anchor 0]/2, C-like [2, 0, 1]/2,
#: anchor [1, 1, 0]/1
PAPER = ((2, 2, 1), ((2, 1, 0), (2, 0, 1), (1, 1, 0)))


def _chain_state(n=5, S=1, M=2):
    """Robots 0..n-1 on the x axis 0.2 m apart, each listing its neighbours (a mutual chain)."""
    bonds = np.full((n, S, M), -1, np.int32)
    counts = np.zeros((n, S), np.int32)
    for i in range(n):
        for j in (i - 1, i + 1):
            if 0 <= j < n:
                bonds[i, 0, counts[i, 0]] = j
                counts[i, 0] += 1
    pos = np.column_stack([0.2 * np.arange(n), np.zeros(n)])
    return bonds, counts, pos


def _drop(bonds, counts, i, j):
    """Robot i stops listing j (the bond i–j becomes one-sided: j → i only)."""
    row = [int(x) for x in bonds[i, 0, :counts[i, 0]] if x != j]
    bonds[i, 0, :] = -1
    bonds[i, 0, :len(row)] = row
    counts[i, 0] = len(row)


def test_probe_on_hand_built_chains():
    bonds, counts, pos = _chain_state()
    assert bridge_probe(bonds, counts, pos, 0, 4) == (True, 0.0)
    _drop(bonds, counts, 2, 3)  # 3 still lists 2: one-sided, so no mutual path
    connected, gap = bridge_probe(bonds, counts, pos, 0, 4)
    assert not connected
    assert gap == pytest.approx(0.2)  # components {0, 1, 2} and {3, 4}: 2 to 3
    _drop(bonds, counts, 0, 1)  # anchor 0 alone now: its component is itself
    connected, gap = bridge_probe(bonds, counts, pos, 0, 4)
    assert not connected and gap == pytest.approx(0.6)  # 0 to 3
    # anchors bonded to each other span nothing: a direct 0–1 bond is not a bridge
    bonds, counts, pos = _chain_state(n=2)
    assert bridge_probe(bonds, counts, pos, 0, 1) == (False, pytest.approx(0.2))
    bonds, counts, pos = _chain_state(n=3)  # 0–1–2 plus a direct 0–2 bond: bridged via 1
    for i, j in ((0, 2), (2, 0)):
        bonds[i, 0, counts[i, 0]] = j
        counts[i, 0] += 1
    assert bridge_probe(bonds, counts, pos, 0, 2) == (True, 0.0)


def test_scores_of_hand_made_checks():
    p = BridgeProbe(np.array([False, True, True, False]), np.array([0.4, 1.0, 1.0, 0.2]),
                    dt=0.01, every=10, chain_end=0)
    exact, graded = score_checks(p)
    assert exact == 0.5
    assert graded == pytest.approx((0.2 + 1 + 1 + 0.1) / 4)
    assert p.first_connected_s == pytest.approx(0.2)  # the second check, at 20 iterations
    none = BridgeProbe(np.zeros(3, bool), np.zeros(3), 0.01, 10, 0)
    assert score_checks(none) == (0.0, 0.0) and none.first_connected_s is None


def test_bridge_specs_parse_and_refuse_what_they_should():
    t = parse_target("bridge:1.50", BRIDGE_SYMBOLS)
    assert t == BridgeTarget("bridge", 1.5) and t.spec == "bridge:1.5"
    assert parse_target(t.spec, BRIDGE_SYMBOLS) == t
    assert parse_target("bridge-real:moves", BRIDGE_SYMBOLS).moves
    for bad, needle in (("bridge:-1", "distance > 0"), ("bridge:far", "anchors' distance"),
                        ("bridge:nan", "distance > 0")):
        with pytest.raises(ValueError, match=needle):
            parse_target(bad, BRIDGE_SYMBOLS)
    with pytest.raises(ValueError, match="needs the bridge swarm"):
        parse_target("bridge:1", ("H", "O"))
    st = Simulator(design_swarm("bridge:1")).state
    with pytest.raises(ValueError, match="scored over a run"):
        score("bridge:1", st.species, st.bonds, st.bond_counts, st.bounded, BRIDGE_SYMBOLS)


def test_bridge_swarm_places_the_anchors_and_keeps_the_physics():
    c = design_swarm("bridge:1.5")
    base = swarm_chem_env.load_config("bridge")
    (x0, y0), (x1, y1) = c.anchor_positions
    assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(1.5)
    assert c.anchor_schedule == () and c.world == base.world and c.controller == base.controller
    sim = Simulator(c, seed=3)
    a = sim.anchor_ids
    assert np.allclose(sim.state.positions[a], c.anchor_positions)
    moved = design_swarm("bridge:moves")
    assert moved.anchor_schedule == base.anchor_schedule
    assert moved.anchor_positions == base.anchor_positions
    # the free width: the Gazebo square of 3.9 m less (safezone 0.15 + anchor radius 0.06) twice
    assert max_distance(c) == pytest.approx(3.9 - 2 * 0.21)
    with pytest.raises(ValueError, match="free width"):
        anchor_places(c, 3.6)
    with pytest.raises(ValueError, match="fixes its swarm"):
        design_swarm("bridge:1", "o_like=3")


def test_chunked_advance_is_the_step_by_step_trajectory_on_a_bridge():
    # the bridge's Python metric columns no longer force one step at a time: same bits
    a, b, c = (Simulator("bridge-real", seed=5) for _ in range(3))
    for _ in range(300):
        m = a.step()
    mb = b.advance(300)
    c.advance(300, python_metrics=False)
    for f in ("positions", "velocities", "heading", "bonds", "bond_counts", "bounded"):
        x, y, z = (getattr(s.state, f) for s in (a, b, c))
        assert np.array_equal(x, y) and np.array_equal(x, z), f
    assert mb == m  # the last iteration's metrics, the bridge columns included


def test_env_passes_the_checker_and_matches_run_episodes():
    env = BridgeDesignEnv("bridge-real:0.8", iterations=400)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
    env.reset(seed=11)
    seed = env.sim.state.seed
    _, reward, term, trunc, info = env.step(encode_action(*PAPER, 4))
    assert term and not trunc and reward == info["graded"]
    res = run_episodes(design_swarm("bridge-real:0.8"), "bridge-real:0.8",
                       [(*PAPER, seed)], iterations=400)[0]
    assert (res.exact, res.graded) == (info["exact"], info["graded"])
    assert res.details == {k: info[k] for k in ("first_connected_s", "connected_end",
                                                "chain_end")}
    assert info["class_id"] == res.class_id


def test_decisions_change_the_rules_during_the_run_and_score_each_phase():
    env = gym.make("swarm_chem_env/BridgeDesign-v0", target=["bridge-real:0.6",
                                                                "bridge-real:1"],
                   iterations=300, decisions=2).unwrapped
    obs, _ = env.reset(seed=2, options={"target": "bridge-real:1"})
    assert env.target.spec == "bridge-real:1" and obs[0] == pytest.approx(1 / max_distance(
        env.config))
    none = encode_action((1, 1, 1), ((0, 0, 0),) * 3, 4)  # nothing may bond
    _, _, term, _, i1 = env.step(encode_action(*PAPER, 4))
    assert not term and i1["decision"] == 1
    _, r2, term, _, i2 = env.step(none)
    assert term and i2["bound"] == [1, 1, 1]
    assert i2["exact"] == 0.0  # no bonds, no bridge in the second phase
    n1 = 300 // 10
    assert i2["run_exact"] == pytest.approx(i1["exact"] * n1 / (2 * n1))
    with pytest.raises(RuntimeError, match="ended"):
        env.step(none)


def test_decisions_at_the_moves_run_the_bridge_report_windows():
    # one decision at the start and one at each anchor move, each to the next move: the
    # windows of the bridge report, and the same run as a simulator switched by hand
    from swarm_chem_env.design.bridge import CHECK, run_bridge
    from swarm_chem_env.reproduce.bridge import bridge_events, default_steps

    env = gym.make("swarm_chem_env/BridgeDesign-v0", target="bridge-real:moves",
                   decisions="moves").unwrapped
    cfg = env.config
    events = bridge_events(cfg, default_steps(cfg))
    dt = cfg.world.dt
    moves = [round(m.t / dt) for m in cfg.anchor_schedule]
    assert [e.start for e in events] == [0, *moves]
    assert env.decisions == len(moves) + 1
    windows = [env.decision_iterations(t) for t in range(env.decisions)]
    assert windows == [e.end - e.start for e in events]
    assert sum(windows) == default_steps(cfg)
    none = ((1, 1, 1), ((0, 0, 0),) * 3)
    plan = [PAPER, none, PAPER][:env.decisions]
    env.reset(seed=5)
    seed = env.sim.state.seed
    infos = [env.step(encode_action(*p, 4))[4] for p in plan]
    assert [i["iterations"] for i in infos] == windows
    sim, probe = Simulator(cfg, seed=seed), None
    for (b, o), n in zip(plan, windows, strict=True):
        sim.set_constraints(bound=b, orbitals=o)
        probe = run_bridge(sim, n, CHECK, probe)
    assert infos[-1]["run_exact"] == score_checks(probe)[0]
    assert np.array_equal(env.sim.state.positions, sim.state.positions)
    assert infos[1]["exact"] == 0.0  # nothing bonds after the first move


@pytest.mark.parametrize("kwargs, needle", [
    (dict(target="bridge:1", decisions="moves"), "anchors move"),
    (dict(target="bridge:moves", decisions="moves", iterations=500), "leave iterations unset"),
    (dict(target="bridge:moves", decisions="often"), "or 'moves'"),
    (dict(target="H2O"), "bridge targets"),
    (dict(target=["bridge:1", "bridge-real:1"]), "one preset"),
    (dict(target="bridge:1", early_stop=50), "every iteration"),
    (dict(target="bridge:5"), "free width"),
    (dict(target="bridge:1", species="o_like=4"), "fixes its swarm"),
])
def test_bad_env_arguments_one_clear_error(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        BridgeDesignEnv(**kwargs)


def test_vector_env_decides_like_its_sub_envs():
    vec = BridgeDesignVectorEnv(2, target="bridge-real:0.8", iterations=200)
    vec.reset(seed=[4, 4])
    res = vec.decide(np.array([encode_action(*PAPER, 4)] * 2))
    assert res[0][4]["graded"] == res[1][4]["graded"]  # the same seed, the same episode
    one = BridgeDesignEnv("bridge-real:0.8", iterations=200)
    one.reset(seed=4)
    assert one.step(encode_action(*PAPER, 4))[1] == res[0][1]


def test_search_runs_on_a_bridge_target_and_caches_it(tmp_path):
    kw = dict(method="tpe", budget=4, seeds=2, iterations=200, out=tmp_path, progress=False)
    a = search("bridge-real:0.8", **kw)
    b = search("bridge-real:0.8", **kw)
    assert a.episodes == 4 and b.episodes == 0 and b.cache_hits == 4
    assert (a.best_class_id, a.best_score) == (b.best_class_id, b.best_score)
    assert 0.0 <= a.best_exact <= a.best_score <= 1.0


def test_rspg_learner_designs_a_bridge_unchanged(tmp_path):
    pytest.importorskip("torch", reason="torch (the rl extra) is not installed")
    from swarm_chem_env.design.learners import rspg

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        s = rspg.main(["--target", "bridge-real:0.8", "--iterations", "200", "--budget", "8",
                       "--batch", "4", "--out", str(tmp_path)])
    assert json.loads(buf.getvalue().strip().splitlines()[-1])["episodes"] == 8
    assert s["iterations"] == 8 * 200
    p = s["proposal"]
    assert 0.0 <= p["exact"] <= p["graded"] <= 1.0 and len(p["bound"]) == 3
