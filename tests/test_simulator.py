"""The simulator: determinism, resume, anchors, input checks, and the paper's outcome."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import run_script

from swarm_chem_env import Simulator, load_config, run_swarm
from swarm_chem_env.physics.rng import normals, uniforms

SMALL = load_config("water").with_counts(hydrogen=16, oxygen=8).replace(half_width=1.5)


def test_same_seed_is_bit_identical_and_seeds_differ():
    a, b, c = Simulator("water", seed=11), Simulator("water", seed=11), Simulator("water", seed=12)
    for _ in range(500):
        ma, mb, _ = a.step(), b.step(), c.step()
        assert ma == mb
    assert a.state.equals(b.state)
    assert not np.array_equal(a.state.positions, c.state.positions)


def test_fused_step_equals_step_by_step_path():
    # the fast path (one compiled call) and sense -> observe -> controller -> step(v) agree
    a, b = Simulator(SMALL, seed=2), Simulator(SMALL, seed=2)
    for _ in range(200):
        ma = a.step()
        b.sense()
        mb = b.step(b.controller_velocities())
        assert ma == mb
    assert a.state.equals(b.state)


def test_save_and_resume_equals_straight_run(tmp_path):
    straight = Simulator(SMALL, seed=5)
    straight.run(400)
    first = Simulator(SMALL, seed=5)
    first.run(150)
    path = first.save(tmp_path / "state.npz")
    resumed = Simulator.load(path)
    assert resumed.config == SMALL and resumed.state.step == 150
    res = resumed.run(250)
    assert resumed.state.equals(straight.state)
    assert res.metrics[0, 0] == 150 and res.metrics[-1, 0] == 399


def test_initial_conditions_follow_the_authors_code():
    cfg = load_config("water")
    st = Simulator(cfg, seed=3).state
    W = cfg.world.half_width
    # positions and (unclipped) velocities uniform in ±0.9 W, species blocks alphabetically:
    # carbon (0 robots), hydrogen (120), nitrogen (0), oxygen (60)
    assert np.all(np.abs(st.positions) < 0.9 * W) and np.all(np.abs(st.velocities) < 0.9 * W)
    assert np.abs(st.velocities).max() > 4.0
    assert st.species.tolist() == [0] * 120 + [1] * 60
    assert st.bond_counts.sum() == 0 and not st.bounded.any()


def test_counter_rng_is_a_pure_function_of_its_key():
    ids = np.arange(50)
    u1 = uniforms(np.uint64(9), 2, 17, ids, 8)
    u2 = uniforms(np.uint64(9), 2, 17, ids[::-1], 8)[::-1]  # order of robots is irrelevant
    assert np.array_equal(u1, u2) and 0.0 <= u1.min() and u1.max() < 1.0
    assert not np.array_equal(u1, uniforms(np.uint64(9), 2, 18, ids, 8))
    z = normals(np.uint64(1), 2, 0, np.arange(400), 500).ravel()
    assert abs(z.mean()) < 0.01 and abs(z.std() - 1.0) < 0.01  # 200k draws: 5-sigma bounds
    assert abs((np.abs(z) < 1.0).mean() - 0.682689) < 0.005


def test_vectorised_neg_log_uniforms_match_libm():
    # the sampler's accept test dE < T·(−ln U) uses a libm-free log; it must be the log of the
    # very uniforms uniform(key, d) draws, to a few ulp, with +inf for U == 0
    from swarm_chem_env.physics.rng import fill_neg_log_uniforms, uniform

    worst = 0.0
    for key in np.arange(1, 400, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15):
        out = np.empty(101)
        fill_neg_log_uniforms(key, out, np.empty(101), np.empty(101, np.int64))
        ref = -np.log([uniform(key, d) for d in range(1, 101)])
        worst = max(worst, float(np.max(np.abs(out[1:] - ref) / ref)))
        assert np.all(out[1:] > 0.0)
    assert worst < 4e-15
    # U close to 1 (−ln U ≈ 1 − U, which a naive ln(M) − 53 ln 2 would lose), tiny U, U == 0
    from swarm_chem_env.physics.rng import neg_log_inplace

    u = np.array([1.0 - 2.0**-53, 1.0 - 2.0**-40, 0.75, 0.5, 2.0**-53, 1e-300, 0.0])
    out = np.empty(u.size)
    neg_log_inplace(u.copy(), out, np.empty(u.size, np.int64), 0)
    with np.errstate(divide="ignore"):
        ref = -np.log(u)
    np.testing.assert_allclose(out[:-1], ref[:-1], rtol=4e-15, atol=0)
    assert out[-1] == np.inf


def test_anchors_never_move():
    cfg = load_config("bridge")
    sim = Simulator(cfg, seed=1)
    anchors = sim.state.anchor.copy()
    assert anchors.sum() == 2
    q0, v0 = sim.state.positions[anchors].copy(), sim.state.velocities[anchors].copy()
    sim.run(100)
    assert np.array_equal(sim.state.positions[anchors], q0)
    assert np.array_equal(sim.state.velocities[anchors], v0)
    assert not np.array_equal(sim.state.positions[~anchors], Simulator(cfg, 1).state.positions[
        ~anchors])


def test_velocity_bound_switch():
    for bound, norm in (("linf", lambda v: np.abs(v).max(1)), ("l2",
                                                                lambda v: np.hypot(*v.T))):
        sim = Simulator(SMALL.replace(velocity_bound=bound), seed=1)
        sim.run(20)
        assert norm(sim.state.velocities).max() <= SMALL.world.v_max * (1 + 1e-12)


def test_external_velocities_are_checked():
    sim = Simulator(SMALL, seed=1)
    with pytest.raises(ValueError, match=r"expected shape \(24, 2\)"):
        sim.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="NaN"):
        sim.step(np.full((24, 2), np.nan))
    with pytest.raises(ValueError, match="seed"):
        Simulator(SMALL, seed=-1)
    with pytest.raises(ValueError, match="steps"):
        sim.run(0)


def test_water_forms_molecules():
    # the paper's outcome: water forms (nearly) all of its 60 H2O molecules; the authors' code
    # reaches 57.8 on average at iteration 1000 and 58.5 at 2000 (spec §6)
    res = run_swarm("water", seed=1, steps=3000)
    assert res.final["molecules"] >= 55
    assert res.census.get("H2O", 0) >= 55
    assert res.metrics[0, 3] > 60  # iteration 0 over-counts one-step clusters (spec §6)
    assert res.metrics[:, 0].tolist() == list(range(3000))


@pytest.mark.heavy
def test_cli_is_deterministic_and_resumes(tmp_path):
    def cli(*args, own_process=False):  # the first in a new interpreter, the others here
        if own_process:
            out = subprocess.run([sys.executable, "-m", "swarm_chem_env.cli", "simulate", *args],
                                 capture_output=True, text=True, check=True).stdout
        else:
            run = run_script("swarm_chem_env.cli", "simulate", *args, module=True)
            assert run.returncode == 0, run.stderr
            out = run.stdout
        return json.loads(out.strip().splitlines()[-1])

    a = cli("water", "--steps", "300", "--seed", "4", "--csv", str(tmp_path / "m.csv"),
            own_process=True)
    b = cli("water", "--steps", "300", "--seed", "4")
    assert a == b and set(a) == {"preset", "steps", "seed", "molecules", "remaining_bonds",
                                 "velocity_error", "census"}
    cli("water", "--steps", "120", "--seed", "4", "--save-state", str(tmp_path / "s.npz"))
    c = cli("water", "--steps", "300", "--load-state", str(tmp_path / "s.npz"))
    assert c == a
    rows = np.loadtxt(tmp_path / "m.csv", delimiter=",", skiprows=1)
    assert rows.shape == (300, 4) and rows[-1, 3] == a["molecules"]


def test_float32_pair_energies_reach_the_same_metrics():
    # precision="float32" (the default) evaluates the pair terms in single precision (twice the
    # SIMD lanes); energies move by ~1e-4 of O(1e3) values while the sampler's energy gaps are
    # O(1+), so the runs' metrics agree with float64.
    f64 = run_swarm(load_config("water", precision="float64"), seed=2, steps=1500)
    f32 = run_swarm(load_config("water", precision="float32"), seed=2, steps=1500)
    assert load_config("water").controller.precision == "float32"
    assert abs(f64.final["molecules"] - f32.final["molecules"]) <= 1
    assert abs(f64.metrics[-500:, 1].mean() - f32.metrics[-500:, 1].mean()) < 0.02
    assert abs(f64.metrics[-500:, 3].mean() - f32.metrics[-500:, 3].mean()) < 1.0


def test_apply_commands_is_step_without_the_checks():
    a, b = Simulator("water", seed=4), Simulator("water", seed=4)
    v = np.full((a.n, 2), 0.01)
    ma, mb = a.step(v), b.apply_commands(np.ascontiguousarray(v))
    assert ma == mb
    assert np.array_equal(a.state.positions, b.state.positions)


def test_one_progress_rule(monkeypatch):
    from swarm_chem_env._io import show_progress

    assert show_progress(True) and not show_progress(False)
    monkeypatch.setenv("CI", "1")
    assert not show_progress()
