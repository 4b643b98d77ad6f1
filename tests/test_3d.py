"""3-D swarms (``world.dim: 3``): hand-built golden cases for the neighbour grid and the cube's
walls, the same invariants as in 2-D, and every layer above the physics on a 3-D config.

The 3-D pins live with the 2-D ones in ``tests/test_pinned_trajectories.py`` (and so run under
every dispatch switch of ``tests/dispatch_knobs.py``).
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from swarm_chem_env import ConfigError, Simulator, SwarmBatch, load_config, parallel_env
from swarm_chem_env.agents import GibbsPolicy
from swarm_chem_env.configs import presets
from swarm_chem_env.physics.arena import SQUARE, WallTerm, _disc_energy, wall_features
from swarm_chem_env.physics.kinematics import saturate3, saturate_rows
from swarm_chem_env.physics.neighbours import neighbour_lists
from swarm_chem_env.physics.observation import ObsLayout
from swarm_chem_env.physics.sampler import proposal_energies
from swarm_chem_env.physics.tables import SpeciesTables

WATER3 = presets.water_3d()


def small_3d(h=16, o=8, **world):
    """A 24-robot water swarm in the cube of the 3-D presets' density."""
    c = presets.in_3d(presets.water().with_counts(hydrogen=h, oxygen=o))
    world.setdefault("half_width", presets.half_width_3d(h + o))
    return dataclasses.replace(c, world=dataclasses.replace(c.world, **world))


def brute_force_lists(pos, lam):
    d = np.sqrt(((pos[:, None, :] - pos[None, :, :]) ** 2).sum(-1)) + 1e-9
    out = []
    for i in range(pos.shape[0]):
        js = [j for j in range(pos.shape[0]) if j != i and d[i, j] <= lam]
        out.append(sorted(js, key=lambda j: (d[i, j], j)))
    return out


# ---- the neighbour grid ---------------------------------------------------------------------

def test_neighbour_lists_3d_hand_built():
    pos = np.array([
        [0.0, 0.0, 0.0],  # 0
        [0.0, 0.0, 0.5],  # 1: 0.5 from 0 (straight up: only z differs)
        [0.3, 0.4, 0.0],  # 2: 0.5 from 0 too: the tie breaks by id
        [0.5, 0.5, 0.5],  # 3: 0.866 from 0, beyond λ = 0.8
        [0.0, 0.0, -0.8],  # 4: exactly λ from 0: ‖·‖ + 1e-9 > λ, not a neighbour
        [0.0, 0.0, -0.7],  # 5: 0.7 from 0
    ])
    start, index, dist = neighbour_lists(pos, 0.8)
    lists = [list(index[start[i]:start[i + 1]]) for i in range(6)]
    assert lists[0] == [1, 2, 5]
    np.testing.assert_allclose(dist[start[0]:start[1]], [0.5, 0.5, 0.7], atol=2e-9)
    assert lists[4] == [5]  # 0.1 apart; 0 is exactly λ away
    assert lists[3] == [2, 1]  # 0.548 and 0.707 away, nearest first
    assert lists == brute_force_lists(pos, 0.8)


@pytest.mark.parametrize("n, lam, spread", [(300, 0.8, 2.0), (50, 0.5, 0.6), (200, 1.3, 40.0)])
def test_neighbour_lists_3d_match_brute_force(n, lam, spread):
    rng = np.random.default_rng(n)
    pos = rng.uniform(-spread, spread, (n, 3))
    pos[: n // 4] = pos[0] + rng.normal(0.0, 0.2, (n // 4, 3))  # a dense clump as well
    start, index, _ = neighbour_lists(np.ascontiguousarray(pos), lam)
    got = [list(index[start[i]:start[i + 1]]) for i in range(n)]
    assert got == brute_force_lists(pos, lam)


# ---- the cube's walls -----------------------------------------------------------------------

def test_cube_wall_features_hand_built():
    W, rng = 2.0, 0.8
    out = np.zeros(12)
    wall_features(SQUARE, np.array([W, rng]), np.array([W - 0.3, 0.1, -W + 0.5]), out, 0)
    # offsets to x=−W, x=+W, y=−W, y=+W, z=−W, z=+W (within range only), then the masks
    np.testing.assert_allclose(out[:6], [0.0, 0.3, 0.0, 0.0, -0.5, 0.0], atol=1e-15)
    np.testing.assert_array_equal(out[6:], [0, 1, 0, 0, 1, 0])


def test_disc_wall_term_counts_the_hand_counted_points():
    # with Φ ≡ 1 (A = 1, B = C = Q = 0) the term counts its points. h = 0.2 and a sphere of
    # radius √(0.2² + 0.33²) give a disc of radius s = 0.33: the rows t = ±0.33 (1 point each)
    # and t = −0.23, −0.13, −0.03, 0.07, 0.17, 0.27 with chords of half-length
    # 0.237, 0.303, 0.329, 0.322, 0.283, 0.190, which hold 6, 8, 8, 8, 7, 5 points (both ends,
    # then every 0.1 from −s' + 0.1 below s'): 2 + 42 = 44
    r = math.sqrt(0.2 ** 2 + 0.33 ** 2)
    E = np.zeros(1)
    _disc_energy(0.2, np.zeros(1), WallTerm(0.02, r, 0.1, 1.0, 0.0, 0.0, 0.0, 0.5), E)
    assert E[0] == 44.0
    E[0] = 0.0  # beyond the sphere: nothing
    _disc_energy(r + 1e-6, np.zeros(1), WallTerm(0.02, r, 0.1, 1.0, 0.0, 0.0, 0.0, 0.5), E)
    assert E[0] == 0.0


def test_disc_wall_term_is_the_2d_rule_across_the_disc():
    # the real constants: the sum over the disc's rows of the 2-D chord sums, in Python
    c = WATER3.controller
    from swarm_chem_env.physics.potential import buckingham_coefficients, phi
    A, B, C, K = buckingham_coefficients(c.epsilon, c.epsilon0, c.r0, c.alpha)
    r, step, ws, qk = c.wall_radius_factor * WATER3.world.safezone, c.wall_step, \
        c.wall_scale, c.wall_charge * K
    f = phi.py_func

    def chord(h2, s):
        acc = 2.0 * f((math.sqrt(h2 + s * s) + 1e-9) * ws, qk, A, B, C, 1.0)
        t = -s + step
        while t < s:
            acc += f((math.sqrt(h2 + t * t) + 1e-9) * ws, qk, A, B, C, 1.0)
            t += step
        return acc

    for h in (0.05, 0.31, 0.6):
        s = math.sqrt(r * r - h * h)
        want = 2.0 * f((math.sqrt(h * h + s * s) + 1e-9) * ws, qk, A, B, C, 1.0)
        t = -s + step
        while t < s:
            want += chord(h * h + t * t, math.sqrt(s * s - t * t))
            t += step
        E = np.zeros(1)
        _disc_energy(h, np.zeros(1), WallTerm(0.02, r, step, A, B, C, qk, ws), E)
        assert E[0] == pytest.approx(want, rel=1e-13)


def test_the_wall_term_acts_along_the_sensed_walls_normal():
    # a lone robot 0.3 m below the wall z = +W: candidates that differ in x/y only (same
    # speed) have the same energy; moving away from the wall (−z) costs less than towards it
    cfg = small_3d(h=2, o=1, half_width=2.0)
    W = cfg.world.half_width
    sim = Simulator(cfg, seed=1)
    st = sim.state.copy()
    st.positions[:] = [[0.0, 0.0, W - 0.3], [-1.5, -1.5, -1.5], [1.5, -1.5, -1.5]]
    st.velocities[:] = 0.0
    sim.set_state(st)
    row = sim.observations(None)[0]
    lay = sim.obs_layout(0)
    np.testing.assert_array_equal(row[lay.slices()["wall_mask"]], [0, 0, 0, 0, 0, 1])
    E = proposal_energies(row, [[0.3, 0.0, 0.0], [0.0, 0.3, 0.0], [-0.3, 0.0, 0.0],
                                [0.0, 0.0, 0.3], [0.0, 0.0, -0.3]], cfg)
    assert E[0] == E[1] == E[2]
    assert E[4] < E[0] < E[3]


def test_saturate3_is_the_2d_rule_and_idempotent():
    assert saturate3(3.0, -1.5, 0.75, 1.0, False) == (1.0, -0.5, 0.25)
    assert saturate3(0.2, -0.3, 0.9, 1.0, False) == (0.2, -0.3, 0.9)  # inside: unchanged
    assert saturate3(0.0, 2.0, 2.0, 1.0, False) == (0.0, 1.0, 1.0)  # tie: the first axis
    x, y, z = saturate3(2.0, 2.0, 1.0, 1.0, True)
    assert math.isclose(math.sqrt(x * x + y * y + z * z), 1.0)
    rng = np.random.default_rng(0)
    v = rng.normal(0.0, 2.0, (500, 3))
    once = saturate_rows(v, 1.0, False)
    assert np.array_equal(saturate_rows(once, 1.0, False), once)
    assert np.abs(once).max() <= 1.0
    # the 2-D rule and the 3-D one agree on (x, y, 0)
    flat = np.column_stack([v[:, :2], np.zeros(500)])
    for l2 in (False, True):
        np.testing.assert_array_equal(saturate_rows(flat, 1.0, l2)[:, :2],
                                      saturate_rows(np.ascontiguousarray(v[:, :2]), 1.0, l2))
    assert np.linalg.norm(saturate_rows(v, 1.0, True), axis=1).max() <= 1.0 + 1e-15


# ---- the same invariants as in 2-D ----------------------------------------------------------

@pytest.mark.parametrize("preset", ["water-3d", "methane-3d", "polyamines-3d"])
def test_3d_runs_keep_the_invariants(preset):
    cfg = load_config(preset)
    sim = Simulator(cfg, seed=2)
    t = SpeciesTables.from_config(cfg)
    for _ in range(6):
        sim.run(50)
        st = sim.state
        sp = st.species
        assert st.positions.shape == st.velocities.shape == (cfg.n_robots, 3)
        assert np.abs(st.velocities).max() <= cfg.world.v_max  # the L∞ bound
        assert np.all(st.bond_counts <= t.orbitals[sp]) and np.all(
            st.bond_counts.sum(1) <= t.bound[sp])
        assert np.array_equal(st.bounded, st.bond_counts.sum(1) == t.bound[sp])
        for i in range(cfg.n_robots):
            for k in range(cfg.n_species):
                part = st.bonds[i, k, :st.bond_counts[i, k]]
                assert np.all(sp[part] == k) and i not in part
                # a partner was within λ when the partition was taken (one step ago, moves
                # of at most v_max·dt·√3 per robot since)
                d = np.linalg.norm(st.positions[part] - st.positions[i], axis=1)
                assert np.all(d <= cfg.world.sensing + 2 * math.sqrt(3) * 0.02 + 1e-9)
    # the swarm bonds: most robots saturated after 300 iterations
    assert st.bounded.mean() > 0.5


def test_3d_fused_step_equals_the_step_by_step_path_and_resumes(tmp_path):
    cfg = small_3d()
    a, b = Simulator(cfg, seed=4), Simulator(cfg, seed=4)
    for _ in range(150):
        ma = a.step()
        b.sense()
        assert ma == b.step(b.controller_velocities())
    assert a.state.equals(b.state)
    path = a.save(tmp_path / "s.npz")
    a.run(100)
    c = Simulator.load(path)
    assert c.config == cfg
    c.run(100)
    assert c.state.equals(a.state)


def test_3d_batch_equals_one_swarm_at_a_time():
    cfg = small_3d()
    batch = SwarmBatch(cfg, [3, 8])
    batch.advance(120)
    for b, seed in enumerate((3, 8)):
        sim = Simulator(cfg, seed=seed)
        sim.run(120)
        assert batch.state(b).equals(sim.state)


def test_3d_config_errors_are_one_clear_line():
    w = presets.water().world
    with pytest.raises(ConfigError, match=r"world.dim: expected 2 \(the plane\) or 3"):
        dataclasses.replace(w, dim=4)
    with pytest.raises(ConfigError, match=r"world.arena: expected 'square' in 3-D.*2-D only"):
        dataclasses.replace(w, dim=3, arena="polygon")
    with pytest.raises(ConfigError, match=r"world.kinematics: expected 'holonomic' in 3-D"):
        dataclasses.replace(w, dim=3, kinematics="unicycle-gazebo")
    sp = list(WATER3.species)
    sp[0] = dataclasses.replace(sp[0], kinematics="unicycle-real")
    with pytest.raises(ConfigError, match=r"species 'hydrogen': kinematics: expected "
                                          r"'holonomic' or null in 3-D"):
        dataclasses.replace(WATER3, species=tuple(sp))
    br = presets.bridge_numerical()
    with pytest.raises(ConfigError, match=r"anchor_positions: expected 2 \(x, y, z\) triples"):
        presets.in_3d(br)
    with pytest.raises(ValueError, match=r"velocities: expected shape \(24, 3\)"):
        Simulator(small_3d()).step(np.zeros((24, 2)))


# ---- the layers above the physics -----------------------------------------------------------

def test_parallel_env_3d_passes_the_api_test_and_follows_the_core_with_gibbs():
    with warnings.catch_warnings():  # pettingzoo.test imports its deprecated modules
        warnings.filterwarnings("ignore", "The old environment creation API", DeprecationWarning)
        from pettingzoo.test import parallel_api_test

    env = parallel_env(small_3d(), max_cycles=25)
    a0 = env.possible_agents[0]
    lay = ObsLayout(4, 192, 12, 3)
    assert env.action_space(a0).shape == (3,)
    assert env.observation_space(a0).shape == (lay.size,) == (16 + 12 + 192 * 13,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=25)
    env = parallel_env("water-3d", max_cycles=200)
    obs, _ = env.reset(seed=7)
    pol = GibbsPolicy(env.config, seed=7)
    while env.agents:
        obs, *_ = env.step(pol(obs))
    sim = Simulator("water-3d", seed=7)
    sim.run(200)
    assert sim.state.equals(env.sim.state)
    assert env.state().shape == (180 * (6 + 4 + 4 * 4),)


def test_design_env_and_exhaustive_search_in_3d():
    from gymnasium.utils.env_checker import check_env

    from swarm_chem_env.design.canonical import class_id, count_classes
    from swarm_chem_env.design.env import BondDesignEnv
    from swarm_chem_env.design.search import search

    env = BondDesignEnv("H2O", "hydrogen=8,oxygen=4", iterations=50, dim=3)
    assert env.config.world.dim == 3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
    res = search("H2O", "hydrogen=8,oxygen=4", method="exhaustive", seeds=1, iterations=200,
                 max_bond=2, progress=False, dim=3)
    assert res.classes_evaluated == count_classes(2, 2, [8, 4]) == 80
    paper = {class_id(b, o, 2, [8, 4]) for b, o in (
        ((1, 2), ((0, 1), (2, 0))), ((1, 2), ((1, 1), (2, 0))))}
    # the best class is one of the paper's (H→H 0; at 200 iterations the H→H 1 class still
    # leaves an H₂ in 3-D, so only one of them scores 1.0 here)
    assert res.best_score == 1.0 and res.best_class_id in paper


# ---- the result scripts, at a tiny size -----------------------------------------------------

def test_figure_3d_script_writes_the_gif_and_the_snapshot(tmp_path):
    import json

    from conftest import run_script
    from PIL import Image

    proc = run_script("benchmarks/figure_3d.py", "--steps", "30", "--every", "10", "--size",
                      "96", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = json.loads(proc.stdout.strip().splitlines()[-1])
    assert last["steps"] == 30 and sum(last["census"].values()) == last["molecules"]
    with Image.open(tmp_path / "water_3d.gif") as gif:
        assert gif.size == (96, 96) and gif.n_frames == 4  # steps 0, 10, 20, 30
    assert (tmp_path / "water_3d.png").stat().st_size > 0


def test_bench_3d_script_prints_both_dimensions(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, str(repo / "benchmarks" / "bench_3d.py"), "--sizes",
                           "60", "--warmup", "20", "--steps", "10", "--json"],
                          capture_output=True, text=True, timeout=600, cwd=repo)
    assert proc.returncode == 0, proc.stderr[-2000:]
    row = json.loads(proc.stdout.strip().splitlines()[-1])["sizes"]["60"]
    assert row["2d"]["us_per_robot_step"] > 0 and row["3d"]["us_per_robot_step"] > 0
    assert row["ratio_3d_vs_2d"] == pytest.approx(
        row["3d"]["us_per_robot_step"] / row["2d"]["us_per_robot_step"])


def test_the_marl_batch_refuses_a_3d_task_with_one_line():
    from swarm_chem_env.marl.batch import SwarmBatchEnv
    from swarm_chem_env.marl.tasks import get_task

    task = dataclasses.replace(get_task("water-mini"), name="water-3d-task", preset="water-3d",
                               counts=())
    with pytest.raises(ValueError, match=r"expected a 2-D swarm, found world.dim 3"):
        SwarmBatchEnv(task, num_envs=2)


def test_three_d_results_script_compares_with_the_2d_summary(tmp_path):
    import json

    from conftest import run_script

    from swarm_chem_env.cli import main as cli

    store = tmp_path / "store"
    assert cli(["reproduce", "water-3d", "--runs", "2", "--steps", "40", "--out", str(store),
                "--workers", "1", "--no-figures"]) == 0
    ref = tmp_path / "summary.csv"
    ref.write_text("experiment,n_runs,velocity_error_mean,velocity_error_ci,"
                   "remaining_bonds_mean,remaining_bonds_ci,molecules_mean,molecules_ci\n"
                   "water,100,0.18,0.01,0.16,0.14,59.92,0.07\n")
    proc = run_script("benchmarks/three_d_results.py", store, "--reference", ref, "--out",
                      tmp_path / "out")
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads((tmp_path / "out" / "results.json").read_text())
    (row,) = res["rows"]
    finals = [json.loads((store / "water-3d" / f"run_00{r}" / "final.json").read_text())
              for r in (0, 1)]
    assert row["runs"] == 2 and row["ideal"] == 60 and row["target"] == "H2O"
    assert row["molecules"] == pytest.approx(
        sum(f["final"]["molecules"] for f in finals) / 2)
    assert row["target_complete"] == pytest.approx(
        sum(f["census"].get("H2O", 0) for f in finals) / 2)
    assert row["ref_molecules_fraction"] == pytest.approx(59.92 / 60)
    assert "| water-3d | 2 |" in (tmp_path / "out" / "table.md").read_text()


# ---- seeing it ------------------------------------------------------------------------------

def test_view3d_projection_hand_built():
    from swarm_chem_env.render.projection import View3D, cube_edges

    xy, depth = View3D(0.0, 0.0).project(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(xy, [1.0, 3.0])  # seen from −y: x right, z up
    assert depth == pytest.approx(-2.0)  # +y is away from the viewer
    xy, depth = View3D(math.pi / 2, 0.0).project(np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(xy, [0.0, 0.0], atol=1e-15)  # +x turned to point away
    assert depth == pytest.approx(-1.0)
    xy, depth = View3D(0.0, math.pi / 2).project(np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(xy, [0.0, 1.0], atol=1e-15)  # from above: +y is up
    assert depth == pytest.approx(0.0, abs=1e-15)
    edges = cube_edges(2.0)
    assert edges.shape == (12, 2, 3)
    assert np.all(np.count_nonzero(edges[:, 0] != edges[:, 1], axis=1) == 1)
    assert View3D.at(0) == View3D.at(3600) and View3D.at(1800).azimuth == pytest.approx(
        View3D.at(0).azimuth + math.pi)


def test_a_3d_frame_draws_the_near_robot_over_the_far_one_and_larger():
    from swarm_chem_env.render import Scene
    from swarm_chem_env.render.projection import View3D

    scene = Scene.from_arrays(2.0, [0.2, 0.2], ["hydrogen", "oxygen"], dim=3)
    bonds = -np.ones((2, 2, 1), np.int32)
    counts = np.zeros((2, 2), np.int32)
    # both robots on the line of sight through the frame's centre: 0 far (+y), 1 near (−y)
    pos = np.array([[0.0, 1.5, 0.0], [0.0, -1.5, 0.0]])
    frame = scene.frame(pos, np.array([0, 1]), bonds, counts, size=(200, 200),
                        view=View3D(0.0, 0.0), legend=False)
    px = frame[100, 100].astype(float)  # oxygen (near, faded a little) covers hydrogen
    d = [np.abs(px - scene.colors[k]).sum() for k in (0, 1)]
    assert d[1] < d[0] and px[0] > px[1] + 80
    # drawn alone, the far robot is smaller and fainter than the near one
    alone = [scene.frame(pos[[k]], np.array([k]), bonds[:1], counts[:1], size=(200, 200),
                         view=View3D(0.0, 0.0), legend=False) for k in (0, 1)]
    area = [int(np.any(a[20:180] != 255, axis=-1).sum()) for a in alone]
    assert area[0] < area[1]
    with pytest.raises(ValueError, match=r"positions: expected shape \(n, 3\)"):
        scene.frame(pos[:, :2], np.array([0, 1]), bonds, counts)
