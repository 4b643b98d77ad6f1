"""The bridge scenario (paper Sec. IV-C, spec §5): differential-drive kinematics and the heading
controllers, ray-cast walls and line of sight, anchors (fixed, scheduled, bonding only with C-like
robots), the bridge metrics on hand-built bond graphs, a seeded run that connects, the env's
native / holonomic action modes, and the bridge report of ``swarm-chem reproduce``."""

from __future__ import annotations

import csv
import math
import warnings

import numpy as np
import pytest

with warnings.catch_warnings():  # PettingZoo's example envs warn on import (nothing of ours)
    warnings.filterwarnings("ignore", "The old environment creation API", DeprecationWarning)
    from pettingzoo.test import parallel_api_test

from swarm_chem_env import Simulator, load_config
from swarm_chem_env.agents import GibbsPolicy
from swarm_chem_env.configs.schema import AnchorMove
from swarm_chem_env.envs import parallel as P
from swarm_chem_env.metrics import anchor_path_kernel
from swarm_chem_env.physics.arena import (
    POLYGON,
    PolygonArena,
    arena_for,
    cast_ray,
    polygon_edges,
    visible_neighbours,
    wall_features,
)
from swarm_chem_env.physics.kinematics import (
    UNICYCLE_GAZEBO,
    UNICYCLE_REAL,
    heading_command,
    kinematics_params,
    move,
    move_native,
    wrap,
)
from swarm_chem_env.physics.neighbours import neighbour_lists
from swarm_chem_env.physics.observation import ObsLayout
from swarm_chem_env.physics.records import Motion, StepArena, StepState
from swarm_chem_env.reproduce import bridge as B

KP = kinematics_params()
GZ, RL = KP[UNICYCLE_GAZEBO], KP[UNICYCLE_REAL]
O_LIKE, C_LIKE, ANCHOR = 0, 1, 2


# ---- kinematics and heading controllers --------------------------------------------------------
def test_wrap_and_heading_error_across_pi():
    assert wrap(math.pi) == pytest.approx(-math.pi)
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap(-3 * math.pi / 2) == pytest.approx(math.pi / 2)
    # heading just below +π, command just past −π: the error is +0.2 rad, not −2π + 0.2
    th = math.pi - 0.1
    cmd = (math.cos(-math.pi + 0.1), math.sin(-math.pi + 0.1))
    lin, ang = heading_command(0.05 * cmd[0], 0.05 * cmd[1], th, GZ)
    assert ang == pytest.approx(4.5 * 0.2) and lin == pytest.approx(0.05)
    # and the other way round: heading just above −π, command just below +π: −0.2 rad
    lin, ang = heading_command(0.05 * cmd[0], -0.05 * cmd[1], -th, GZ)
    assert ang == pytest.approx(-4.5 * 0.2)


def test_gazebo_controller_limits():
    # linear = min(|v|, 0.08) whatever the heading error; angular = 4.5 * error, unbounded
    assert heading_command(0.05, 0.0, 0.0, GZ) == pytest.approx((0.05, 0.0))
    assert heading_command(0.3, 0.0, 0.0, GZ) == pytest.approx((0.08, 0.0))
    lin, ang = heading_command(0.0, 0.3, 0.0, GZ)
    assert lin == pytest.approx(0.08) and ang == pytest.approx(4.5 * math.pi / 2)
    lin, ang = heading_command(-0.3, -1e-12, 0.0, GZ)  # error -> -π: the largest turn rate
    assert ang == pytest.approx(-4.5 * math.pi)


def test_real_controller_limits():
    # linear 0.25·|v| clamped to [0.045, 0.075]; 0.045 when the error exceeds 5°; angular = error
    assert heading_command(0.1, 0.0, 0.0, RL) == pytest.approx((0.045, 0.0))  # 0.025 -> 0.045
    assert heading_command(0.24, 0.0, 0.0, RL) == pytest.approx((0.06, 0.0))
    assert heading_command(1.0, 0.0, 0.0, RL) == pytest.approx((0.075, 0.0))
    small = math.radians(4.0)
    lin, ang = heading_command(math.cos(small), math.sin(small), 0.0, RL)
    assert lin == pytest.approx(0.075) and ang == pytest.approx(small)
    big = math.radians(6.0)
    lin, ang = heading_command(math.cos(big), math.sin(big), 0.0, RL)
    assert lin == pytest.approx(0.045) and ang == pytest.approx(big)


def _one_robot(kind, theta=0.3, anchor=False):
    """One robot's (state, arena) records (:mod:`swarm_chem_env.physics.records`)."""
    z = np.zeros((1, 1, 1), np.int32)
    state = StepState(np.array([[0.1, -0.2]]), np.zeros((1, 2)), np.array([theta]),
                      np.zeros(1, np.int64), np.array([anchor]), z, z[0], np.zeros(1, bool))
    return state, StepArena(np.zeros(1), np.array([kind], np.int64), KP)


MOTION = Motion(0.01, 0.12, False)


def test_unicycle_step_zero_command_and_anchor():
    for kind in (UNICYCLE_GAZEBO, UNICYCLE_REAL):
        st, arena = _one_robot(kind)
        move(st, arena, np.zeros((1, 2)), MOTION)
        # the heading is re-wrapped (θ + 0), which may round it by an ulp or two
        assert st.heading[0] == pytest.approx(0.3, abs=1e-15)
        assert np.array_equal(st.pos, [[0.1, -0.2]]) and not st.vel.any()
    # one Gazebo step: the bound sat(v, v_max) first (per-axis, 0.12), then the controller
    st, arena = _one_robot(UNICYCLE_GAZEBO, theta=0.0)
    move(st, arena, np.array([[1.0, 1.0]]), MOTION)
    err = math.pi / 4  # sat keeps the direction
    np.testing.assert_allclose(st.pos, [[0.1 + 0.08 * 0.01, -0.2]])
    np.testing.assert_allclose(st.vel, [[0.08, 0.0]])
    assert st.heading[0] == pytest.approx(4.5 * err * 0.01)
    # native (linear, angular), as given; the heading wraps across ±π
    st, arena = _one_robot(UNICYCLE_GAZEBO, theta=math.pi - 0.01)
    move_native(st, arena, np.array([[0.05, 2.0]]), MOTION)
    assert st.heading[0] == pytest.approx(-math.pi + 0.01)
    np.testing.assert_allclose(st.vel[0], 0.05 * np.array([math.cos(math.pi - 0.01),
                                                           math.sin(math.pi - 0.01)]))
    # anchors keep position, velocity and heading whatever they are commanded
    for fn in (move, move_native):
        st, arena = _one_robot(UNICYCLE_GAZEBO, anchor=True)
        fn(st, arena, np.array([[0.05, 1.0]]), MOTION)
        assert np.array_equal(st.pos, [[0.1, -0.2]]) and not st.vel.any() and \
            st.heading[0] == 0.3


# ---- walls: rays and line of sight -------------------------------------------------------------
SQUARE = ((-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0))
OBSTACLE = ((0.4, -0.5), (0.6, -0.5), (0.6, -0.1), (0.4, -0.1))


def _rays(polys, x, y, n_rays=4, step=math.pi / 2, rng=5.0):
    arena = PolygonArena(polygon_edges(polys), rng, 0.3, n_rays, step)
    out = np.zeros(n_rays)
    wall_features(POLYGON, arena.params, np.array([x, y]), out, 0)
    return out, arena


def test_rays_to_square_walls_and_an_obstacle():
    r, arena = _rays([SQUARE], 0.2, -0.3)
    np.testing.assert_allclose(r, [0.8, 1.3, 1.2, 0.7])  # east, north, west, south
    r, _ = _rays([SQUARE], 0.2, -0.3, rng=0.75)
    np.testing.assert_allclose(r, [0.75, 0.75, 0.75, 0.7])  # no hit within range: the range
    r, _ = _rays([SQUARE, OBSTACLE], 0.2, -0.3)
    np.testing.assert_allclose(r, [0.2, 1.3, 1.2, 0.7])  # the obstacle's west face
    # a diagonal ray, through cast_ray itself: to the corner region x = 1 at 45°
    p = arena.params
    d = cast_ray(0.0, 0.0, math.cos(math.pi / 4), math.sin(math.pi / 4), 5.0, p, 5 + 2 * 4,
                 int(p[0]))
    assert d == pytest.approx(math.sqrt(2.0))


def _two_o_swarm(obstacle: bool):
    walls = (((-1.95, -1.95), (1.95, -1.95), (1.95, 1.95), (-1.95, 1.95)),)
    if obstacle:
        walls += (((0.65, 0.3), (0.66, 0.3), (0.66, 0.7), (0.65, 0.7)),)
    cfg = load_config("bridge").with_counts(o_like=2, c_like=1).replace(walls=walls)
    sim = Simulator(cfg, seed=1)
    st = sim.state
    o = np.flatnonzero(st.species == O_LIKE)
    c = np.flatnonzero(st.species == C_LIKE)
    st.positions[o] = [(0.5, 0.5), (0.8, 0.5)]
    st.positions[c] = [(-1.5, 1.5)]
    sim.set_state(st)
    return sim, o


@pytest.mark.parametrize("obstacle", [False, True])
def test_line_of_sight(obstacle):
    sim, (i, j) = _two_o_swarm(obstacle)
    pos = sim.state.positions
    start, index, _ = neighbour_lists(pos, sim.config.world.sensing)
    assert j in index[start[i]:start[i + 1]]  # within λ either way
    arena = arena_for(sim.config)
    vs, vi = visible_neighbours(arena.kind, arena.params, pos, start, index)
    assert (j in vi[vs[i]:vs[i + 1]]) is not obstacle
    s = sim.sense()
    assert (j in s.nbr_index[s.nbr_start[i]:s.nbr_start[i + 1]]) is not obstacle
    lay = sim.obs_layout(8)
    row = sim.observations(8)[i]
    assert int(lay.neighbours(row)[:, 0].sum()) == (0 if obstacle else 1)  # neighbour masks
    sim.step()
    st = sim.state
    bonded = j in st.bonds[i, O_LIKE, :st.bond_counts[i, O_LIKE]]
    assert bonded is not obstacle and (i in st.bonds[j, O_LIKE, :st.bond_counts[j, O_LIKE]]) \
        is not obstacle


# ---- anchors ------------------------------------------------------------------------------
def test_anchors_stay_unless_moved_and_bond_only_with_c_like_and_seed_2_connects():
    sim = Simulator("bridge", seed=2)
    a = sim.anchor_ids
    assert list(a) == [0, 1]
    p0 = sim.state.positions[a].copy()
    np.testing.assert_array_equal(p0, [(-1.28, -1.01), (-0.89, -0.75)])
    first = None
    for t in range(3000):
        m = sim.step()
        st = sim.state
        if t % 10 == 0 or m.extra["connected"]:
            assert np.array_equal(st.positions[a], p0) and not st.velocities[a].any()
            for k in a:  # an anchor's own list holds C-like robots only ...
                for s in range(3):
                    partners = st.bonds[k, s, :st.bond_counts[k, s]]
                    assert (st.species[partners] == C_LIKE).all()
            # ... and only C-like robots list an anchor
            lists_anchor = st.bond_counts[:, ANCHOR] > 0
            assert (st.species[lists_anchor] == C_LIKE).all()
        if m.extra["connected"] and first is None:
            first = t
            assert m.extra["chain_length"] >= 3  # anchor – C – O ... O – C – anchor
            break
    assert first is not None and first < 3000  # the probe: seed 2 connects at 16.5 s


def test_scheduled_position_and_velocity_moves():
    cfg = load_config("bridge").replace(anchor_schedule=(
        AnchorMove(t=0.5, anchor=0, velocity=(0.1, 0.0), until=1.0),
        AnchorMove(t=1.2, anchor=1, position=(0.5, 0.5)),
    ))
    sim = Simulator(cfg, seed=3)
    a = sim.anchor_ids
    x0 = sim.state.positions[a].copy()
    for _ in range(49):
        sim.step()
    assert sim.state.step == 49 and np.array_equal(sim.state.positions[a], x0)
    sim.step()  # step 50 = t 0.5 s: the first velocity step has moved anchor 0
    assert sim.state.positions[a[0], 0] == pytest.approx(x0[0, 0] + 0.001)
    np.testing.assert_array_equal(sim.state.velocities[a[0]], [0.1, 0.0])
    for _ in range(50):
        sim.step()
    assert sim.state.step == 100  # until 1.0 s: 50 steps of 0.1 m/s · 0.01 s, then at rest
    assert sim.state.positions[a[0], 0] == pytest.approx(x0[0, 0] + 0.05)
    assert sim.state.positions[a[0], 1] == x0[0, 1] and not sim.state.velocities[a[0]].any()
    for _ in range(19):
        sim.step()
    assert np.array_equal(sim.state.positions[a[1]], x0[1])  # step 119: not yet
    sim.step()
    assert np.array_equal(sim.state.positions[a[1]], [0.5, 0.5])  # step 120 = t 1.2 s
    p = sim.state.positions[a].copy()
    for _ in range(50):
        sim.step()
    assert np.array_equal(sim.state.positions[a], p)
    sim.move_anchor(0, (1.0, -1.0))  # by hand
    assert np.array_equal(sim.state.positions[a[0]], [1.0, -1.0])


# ---- the bridge metrics on hand-built bond graphs --------------------------------------------
def _graph(n, edges, one_sided=()):
    """Bond lists (n, S=3, M=2) of mutual ``edges`` plus directed ``one_sided`` (i lists j)."""
    species = np.zeros(n, np.int32)
    bonds = np.full((n, 3, 2), -1, np.int32)
    counts = np.zeros((n, 3), np.int32)

    def add(i, j):
        s = 0  # slot row: any; the kernel reads every row
        bonds[i, s, counts[i, s]] = j
        counts[i, s] += 1

    for i, j in edges:
        add(i, j)
        add(j, i)
    for i, j in one_sided:
        add(i, j)
    return species, bonds, counts


def test_anchor_path_on_hand_built_graphs():
    # 0 anchor – 1 C – 2 O – 3 C – 4 anchor, all mutual: connected, 3 robots between
    _, b, c = _graph(5, [(0, 1), (1, 2), (2, 3), (3, 4)])
    assert anchor_path_kernel(b, c, 0, 4) == 3
    # 2 lists 3 but 3 does not list 2: the path is broken
    _, b, c = _graph(5, [(0, 1), (1, 2), (3, 4)], one_sided=[(2, 3)])
    assert anchor_path_kernel(b, c, 0, 4) == -1
    # two separate chains anchor–C–O and O–C–anchor
    _, b, c = _graph(6, [(0, 1), (1, 2), (3, 4), (4, 5)])
    assert anchor_path_kernel(b, c, 0, 5) == -1
    # the shortest of two paths counts
    _, b, c = _graph(7, [(0, 1), (1, 2), (2, 6), (0, 3), (3, 4), (4, 5), (5, 6)])
    assert anchor_path_kernel(b, c, 0, 6) == 2


def test_connected_and_chain_length_columns_of_a_hand_built_state():
    cfg = load_config("bridge").with_counts(o_like=1, c_like=2)
    sim = Simulator(cfg, seed=1)
    st = sim.state
    a0, a1 = sim.anchor_ids
    c1, c2 = np.flatnonzero(st.species == C_LIKE)
    (o,) = np.flatnonzero(st.species == O_LIKE)
    st.bonds[:] = -1
    st.bond_counts[:] = 0

    def link(i, j):
        for u, v in ((i, j), (j, i)):
            s = st.species[v]
            st.bonds[u, s, st.bond_counts[u, s]] = v
            st.bond_counts[u, s] += 1

    for i, j in ((a0, c1), (c1, o), (o, c2), (c2, a1)):
        link(i, j)
    sim.set_state(st)
    m = sim.metrics()
    assert m.extra == {"connected": 1, "chain_length": 3}
    st.bond_counts[c2, O_LIKE] = 0  # c2 forgets o: one-sided
    sim.set_state(st)
    assert sim.metrics().extra == {"connected": 0, "chain_length": 0}


# ---- the env ------------------------------------------------------------------------------
def test_env_native_actions_pass_the_api_test():
    env = P.parallel_env("bridge", max_cycles=30)
    assert env.action_mode == "native" and env.observe_heading
    sp = env.action_space("c_like_0")
    np.testing.assert_allclose(sp.low, [0.0, -4.5 * math.pi], rtol=1e-6)
    np.testing.assert_allclose(sp.high, [0.08, 4.5 * math.pi], rtol=1e-6)
    real = P.parallel_env("bridge-real")
    np.testing.assert_allclose(real.action_space("o_like_0").high, [0.075, math.pi], rtol=1e-6)
    S = env.config.n_species
    assert env.observation_space("o_like_0").shape == (ObsLayout(S, 48, 32).size + 2,)
    parallel_api_test(env, num_cycles=40)


def test_env_native_commands_heading_anchors_and_validation():
    env = P.parallel_env("bridge", max_cycles=100)
    obs, _ = env.reset(seed=4, options={"anchors": [[0.2, 0.3], None]})
    st = env.sim.state
    np.testing.assert_array_equal(st.positions[:2], [(0.2, 0.3), (-0.89, -0.75)])
    i = env.possible_agents.index("o_like_0")
    np.testing.assert_allclose(obs["o_like_0"][-2:], [math.cos(st.heading[i]),
                                                     math.sin(st.heading[i])], rtol=1e-6)
    th, p = st.heading[i], st.positions[i].copy()
    acts = {a: np.zeros(2, np.float32) for a in env.agents}
    acts["o_like_0"] = np.array([0.05, 1.0])
    acts["anchor_0"] = np.array([0.08, 3.0])  # ignored
    env.step(acts)
    np.testing.assert_allclose(st.positions[i], p + 0.05 * 0.01 * np.array([np.cos(th),
                                                                             np.sin(th)]))
    assert st.heading[i] == pytest.approx(wrap(th + 0.01))
    np.testing.assert_array_equal(st.positions[0], [0.2, 0.3])
    env.move_anchor(1, (0.0, 0.0))
    env.step({a: np.zeros(2) for a in env.agents})
    np.testing.assert_array_equal(st.positions[1], [0.0, 0.0])
    for bad in ([-0.01, 0.0], [0.09, 0.0], [0.0, 15.0]):
        with pytest.raises(ValueError, match="linear m/s, angular rad/s"):
            env.step({**acts, "c_like_1": np.array(bad)})
    with pytest.raises(ValueError, match="anchors"):
        env.reset(options={"anchors": [[0.0, 0.0]]})
    assert env.anchor_agents == ["anchor_0", "anchor_1"]


def test_env_holonomic_gibbs_policy_equals_simulator_step():
    env = P.parallel_env("bridge", action_mode="holonomic", max_cycles=1000)
    assert not env.observe_heading
    obs, _ = env.reset(seed=2)
    pol = GibbsPolicy(env.config, seed=2)
    sim = Simulator("bridge", seed=2)
    for t in range(300):
        obs, *_ = env.step(pol(obs))
        sim.step()
        a, b = env.sim.state, sim.state
        assert np.array_equal(a.positions, b.positions), t
        assert np.array_equal(a.velocities, b.velocities), t
        assert np.array_equal(a.heading, b.heading), t
        assert np.array_equal(a.bonds, b.bonds) and np.array_equal(a.bond_counts, b.bond_counts)


# ---- the bridge report ----------------------------------------------------------------------
def test_default_steps_and_events():
    assert B.default_steps("bridge") == 50000
    assert B.default_steps("bridge-real") == 34000
    assert B.default_steps("water") == 20000
    ev = B.bridge_events("bridge", 50000)
    assert [(e.key, e.start, e.end) for e in ev] == [
        ("connect", 0, 20000), ("move1", 20000, 30000), ("move2", 30000, 40000),
        ("move3", 40000, 50000)]
    assert [e.key for e in B.bridge_events("bridge", 25000)] == ["connect", "move1"]


def test_analyse_run_on_a_synthetic_column():
    ev = [B.BridgeEvent("connect", "connect", 0, 10, 0.0, 200.0),
          B.BridgeEvent("move1", "m1", 10, 20, 1.0, 60.0),
          B.BridgeEvent("move2", "m2", 20, 30, 2.0, 60.0),
          B.BridgeEvent("move3", "m3", 30, 40, 3.0, 60.0)]
    c = np.zeros(40)
    c[4:10] = 1  # connects at iteration 4
    c[13:20] = 1  # move 1 breaks it, back 3 iterations later
    c[20:25] = 1  # move 2 does not break it
    chain = c * 5  # move 3: never reconnected
    r = B.analyse_run(c, chain, ev, 0.5)
    assert (r[0].reached, r[0].iteration, r[0].time_s, r[0].chain_end) == (True, 4, 2.0, 5)
    assert (r[1].before, r[1].broken, r[1].time_s) == (True, True, 1.5)
    assert (r[2].before, r[2].broken, r[2].time_s, r[2].chain_end) == (True, False, 0.0, 0)
    assert (r[3].before, r[3].broken, r[3].reached) == (False, False, False)
    assert math.isnan(r[3].time_s) and r[2].connected_fraction == 0.5


@pytest.mark.heavy
def test_reproduce_bridge_writes_the_bridge_report(tmp_path, monkeypatch):
    import functools

    from swarm_chem_env.reproduce import run_sweep, store, summarize

    # the report's gif at 25 frames instead of 250 (encoding them was most of this test)
    monkeypatch.setattr(B, "write_bridge_gif", functools.partial(B.write_bridge_gif, frames=25))

    cfg = load_config("bridge").replace(
        name="bridge-short", anchor_schedule=(AnchorMove(t=15.0, anchor=1,
                                                         position=(-0.5, -0.6)),))
    assert B.default_steps(cfg) == 11500  # 15 s + 100 s
    out = tmp_path / "sweep"
    quiet = {"workers": 0, "progress": False, "log": lambda m: None}
    res = run_sweep([("bridge-short", cfg)], runs=2, steps=2500, out=out, **quiet)
    assert res.steps_for("bridge-short") == 2500
    run_sweep(["water"], runs=2, steps=50, out=out, **quiet)
    rep = summarize(out, figures=True, log=lambda m: None)
    # the paper's table holds water only; the bridge table the bridge experiment
    assert [r.experiment for r in rep.rows] == ["water"]
    assert "bridge-short" not in (out / "summary.md").read_text()
    assert "move 1: anchor 1 to (-0.5, -0.6)" in rep.table and "connect" in rep.table
    with open(out / "bridge_summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["event"] for r in rows] == ["connect", "move1"]
    assert all(int(r["n_runs"]) == 2 for r in rows)
    per_run = B.analyse_experiment(store.load_experiment(out, "bridge-short"))
    n_conn = sum(pr[0].reached for pr in per_run.per_run)
    assert int(rows[0]["n_reached"]) == n_conn
    for name in ("bridge_summary.md", "bridge_runs.csv", "fig_bridge.png",
                 "fig_bridge_connected.png", "bridge_run0.gif", "fig_metrics.png"):
        assert (out / name).is_file(), name
    import imageio.v3 as iio

    # run 0 re-simulated: its first state, then one frame every 2500 / 25 iterations
    assert iio.imread(out / "bridge_run0.gif", index=None).shape[:3] == (26, 480, 480)
