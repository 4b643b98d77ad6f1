"""``swarm-chem play``: the App driven by synthetic pygame events, headless (no window opens)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
pygame = pytest.importorskip("pygame")

from swarm_chem_env import Simulator, load_config  # noqa: E402
from swarm_chem_env.cli import main  # noqa: E402
from swarm_chem_env.play import (  # noqa: E402
    BINDINGS,
    DISPATCH,
    App,
    SearchOptions,
    add_robot,
    remove_robot,
)
from swarm_chem_env.play.bindings import (  # noqa: E402
    key_event,
    keys_text,
    mouse_event,
    text_events,
)

REPO = Path(__file__).resolve().parents[1]


def orbitals_bound(sim):
    """(orbitals, bound) of the constraints in force, the order these tests compare in."""
    c = sim.constraints
    return c.orbitals, c.bound


def small_water():
    cfg = load_config("water")
    return cfg.with_counts(hydrogen=12, oxygen=6).replace(half_width=1.6)


def press(app, *keys):
    for k in keys:
        app.handle(key_event(app.pg, k))


@pytest.fixture(autouse=True)
def no_window():
    yield
    assert pygame.display.get_surface() is None  # nothing here opens a window


# ---- dragging -----------------------------------------------------------------------------


def test_drag_moves_an_anchor_and_it_stays(tmp_path):
    app = App("bridge-numerical", seed=2, speed=5, out_dir=tmp_path, background=False)
    a = int(app.sim.anchor_ids[0])
    start = app.world_to_screen(app.sim.state.positions[a])
    to = app.world_to_screen((0.5, 0.2))
    app.handle(mouse_event(app.pg, "down", start, 1))
    assert app.last_action == "grab"
    app.handle(mouse_event(app.pg, "motion", to))
    for _ in range(3):
        app.tick()
        app.frame()
    app.handle(mouse_event(app.pg, "up", to, 1))
    dropped = app.screen_to_world(to)
    np.testing.assert_array_equal(app.sim.state.positions[a], dropped)
    assert np.allclose(dropped, (0.5, 0.2), atol=1.0 / app._layout.scale)
    for _ in range(10):
        app.tick()
    np.testing.assert_array_equal(app.sim.state.positions[a], dropped)  # it stays
    assert app.sim.state.step == 65


def test_a_dragged_robot_is_held_then_released():
    app = App(small_water(), seed=1, speed=5, background=False)
    i = 3
    assert not app.sim.state.anchor[i]
    app.handle(mouse_event(app.pg, "down", app.world_to_screen(app.sim.state.positions[i]), 1))
    to = app.world_to_screen((0.4, -0.3))
    app.handle(mouse_event(app.pg, "motion", to))
    for _ in range(4):
        app.tick()
        np.testing.assert_array_equal(app.sim.state.positions[i], app.screen_to_world(to))
        np.testing.assert_array_equal(app.sim.state.velocities[i], 0.0)
    app.handle(mouse_event(app.pg, "up", to, 1))
    for _ in range(4):
        app.tick()
    assert not np.array_equal(app.sim.state.positions[i], app.screen_to_world(to))  # released


# ---- bond rules from the keyboard ----------------------------------------------------------


def test_constraint_keys_change_the_constraints_and_the_census():
    app = App("water", seed=1, speed=10, background=False)
    base = Simulator("water", seed=1)
    orb0, bound0 = (np.array(a) for a in orbitals_bound(app.sim))
    press(app, "2", "]")  # oxygen's bound 2 -> 3
    orb, bound = orbitals_bound(app.sim)
    assert app.selected == 1 and bound[1] == 3 and bound0[1] == 2
    press(app, "shift+1", "u")  # oxygen's capacity towards hydrogen 2 -> 3
    orb, bound = orbitals_bound(app.sim)
    assert app.partner == 0 and orb[1, 0] == 3 and orb0[1, 0] == 2
    press(app, "down", "up")  # and back up: arrows work too
    assert app.sim.constraints.bound[1] == 3
    for _ in range(30):
        app.tick()
    base.run(300)
    assert app.sim.state.step == 300
    assert app.sim.census() != base.census()
    assert "H3O" in app.sim.census() and "H3O" not in base.census()
    lines = [ln.text for ln in app.panel_lines()]
    assert any(t.startswith("2 O") and t.endswith("3") for t in lines)  # the matrix shows it
    press(app, "c")
    np.testing.assert_array_equal(app.sim.constraints.orbitals, orb0)


def test_speed_pause_and_single_step():
    app = App(small_water(), seed=1, speed=10, background=False)
    press(app, "+")
    assert app.speed == 20
    press(app, "-", "-")
    assert app.speed == 5
    press(app, "space")
    app.tick()
    assert app.paused and app.sim.state.step == 0
    press(app, ".")
    assert app.sim.state.step == 1
    press(app, "space")
    app.tick()
    assert app.sim.state.step == 6
    seed = app.sim.state.seed
    press(app, "r")
    assert app.sim.state.step == 0 and app.sim.state.seed != seed


# ---- save / load -----------------------------------------------------------------------------


@pytest.mark.parametrize("raise_capacity", [True, False])
def test_save_then_simulate_load_state_resumes(tmp_path, raise_capacity, capsys):
    app = App("water", seed=4, speed=10, out_dir=tmp_path, background=False)
    press(app, "2", "]")  # oxygen bound 3: with capacity 2 towards H, not a valid config
    if raise_capacity:
        press(app, "shift+1", "u")  # capacity 3: a valid config, the YAML holds the rules
    for _ in range(4):
        app.tick()
    ev = key_event(app.pg, "s")
    ev.path = str(tmp_path / "saved")
    app.handle(ev)
    yaml_path, npz_path = tmp_path / "saved.yaml", tmp_path / "saved.npz"
    assert yaml_path.is_file() and npz_path.is_file()
    saved = load_config(yaml_path)
    rules_in_yaml = [s.bound for s in saved.species] == list(app.sim.constraints.bound)
    assert rules_in_yaml == raise_capacity
    step = app.sim.state.step
    app.sim.run(5)  # the in-process continuation
    want = app.sim.metrics()
    args = ["simulate", str(yaml_path), "--load-state", str(npz_path), "--steps",
            str(step + 5), "--no-progress"]
    if raise_capacity:
        assert main(args) == 0
        out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    else:
        r = subprocess.run([sys.executable, "-m", "swarm_chem_env.cli", *args], cwd=REPO,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        assert f"resuming at iteration {step}" in r.stderr
        out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["steps"] == step + 5
    assert out["velocity_error"] == want.velocity_error
    assert out["molecules"] == want.molecules
    assert out["census"] == app.sim.census()


# ---- screenshot and recording ----------------------------------------------------------------


def test_recorded_gif_has_the_frames(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    app = App(small_water(), seed=1, speed=2, size=(480, 320), out_dir=tmp_path,
              background=True)
    ev = key_event(app.pg, "g")
    ev.path = str(tmp_path / "rec.gif")
    app.handle(ev)
    assert app.recording
    for _ in range(6):
        app.update()
    app.handle(key_event(app.pg, "g"))
    assert not app.recording
    app.close()
    frames = iio.imread(tmp_path / "rec.gif", index=None)
    assert frames.shape == (6, 160, 240, 3)
    press(app, "p")
    shots = list(tmp_path.glob("play-*.png"))
    assert len(shots) == 1
    assert iio.imread(shots[0]).shape == (320, 480, 3)


def test_a_recording_stops_at_its_limit(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    from swarm_chem_env.play.record import Recorder

    rec = Recorder(tmp_path / "x.gif", fps=10, scale=2, limit=3)
    frames = [np.full((40, 60, 3), 40 * k, np.uint8) for k in range(5)]
    assert [rec.add(f) for f in frames] == [True, True, True, False, False]
    rec.finish()
    assert rec.done and rec.error is None
    assert iio.imread(tmp_path / "x.gif", index=None).shape == (3, 20, 30, 3)
    bad = Recorder(tmp_path / "none.gif", fps=10)
    bad.finish()
    assert isinstance(bad.error, ValueError) and not (tmp_path / "none.gif").exists()


def test_headless_cli_writes_the_screenshot(tmp_path, capsys):
    iio = pytest.importorskip("imageio.v3")
    script = tmp_path / "events.json"
    script.write_text(json.dumps([
        {"frame": 0, "type": "key", "key": "space"},
        {"frame": 2, "type": "key", "key": "space"},
        {"frame": 2, "type": "click", "at": [0.0, 0.0], "button": 3},
        {"frame": 3, "type": "key", "key": "?"},
    ]))
    png = tmp_path / "shot.png"
    assert main(["play", "water", "--headless-frames", "4", "--speed", "3", "--screenshot",
                 str(png), "--events", str(script), "--size", "640x400"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["frames"] == 4 and out["step"] == 6 and out["robots"] == 181
    assert iio.imread(png).shape == (400, 640, 3)
    script.write_text(json.dumps([{"frame": 0, "type": "jump"}]))
    assert main(["play", "water", "--headless-frames", "1", "--events", str(script)]) == 2
    assert "unknown type 'jump'" in capsys.readouterr().err


# ---- the key table ---------------------------------------------------------------------------


def test_help_overlay_table_is_the_dispatch_table(tmp_path):
    app = App(small_water(), seed=1, out_dir=tmp_path, background=False)
    by_action: dict[str, list[str]] = {}
    for kid, b in DISPATCH.items():
        by_action.setdefault(b.action, []).append(kid)
    expected = [(keys_text(tuple(keys)), next(b.help for b in BINDINGS if b.action == a))
                for a, keys in by_action.items()]
    assert app.help_lines() == expected
    assert len({b.action for b in BINDINGS}) == len(BINDINGS)
    for b in BINDINGS:
        assert callable(getattr(app, "act_" + b.action))
    # every key id of the table dispatches to its action
    for kid, b in DISPATCH.items():
        if "mouse" in kid:
            continue
        app.running, app.last_action = True, None
        app.handle(key_event(app.pg, kid))
        assert app.last_action == b.action, kid
        app.typing = None
        if app.recording:
            app.stop_recording()
    # and the mouse ids
    xy = app.world_to_screen(app.sim.state.positions[0])
    for kid, button, shift in (("mouse1", 1, False), ("mouse3", 3, False),
                               ("shift+mouse1", 1, True)):
        app.last_action = None
        app.handle(mouse_event(app.pg, "down", xy, button, shift))
        app.handle(mouse_event(app.pg, "up", xy, button, shift))
        assert app.last_action == DISPATCH[kid].action
    app.close()
    # the overlay draws
    app.show_help = True
    img = app.frame()
    assert img.shape == (640, 960, 3)


def test_window_resizes():
    app = App(small_water(), seed=1, background=False)
    app.handle(pygame.event.Event(pygame.VIDEORESIZE, size=(700, 500), w=700, h=500))
    assert app.update().shape == (500, 700, 3)


def test_run_window_under_the_dummy_driver(monkeypatch):
    from swarm_chem_env.play import run_window

    app = App(small_water(), seed=1, speed=1, background=False)
    tick = app.tick

    def tick_then_quit():
        tick()
        if app.ticks >= 3:
            app.running = False

    monkeypatch.setattr(app, "tick", tick_then_quit)
    run_window(app, max_fps=0)
    assert app.ticks == 3 and app.frames == 3


# ---- adding and removing robots --------------------------------------------------------------


def _check_consistent(st, cfg):
    n = st.n
    assert [int(c) for c in np.bincount(st.species, minlength=cfg.n_species)] == [
        s.count for s in cfg.species]
    M = st.bonds.shape[2]
    valid = np.arange(M)[None, None, :] < st.bond_counts[:, :, None]
    assert np.all(st.bonds[~valid] == -1)
    assert np.all((st.bonds[valid] >= 0) & (st.bonds[valid] < n))
    for i in range(n):  # partners of type k are in the list of type k
        for k in range(cfg.n_species):
            assert np.all(st.species[st.bonds[i, k, :st.bond_counts[i, k]]] == k)
    assert int(np.count_nonzero(st.anchor)) == sum(s.count for s in cfg.species if s.anchor)


def _mutual_pairs(st):
    pairs = set()
    for i in range(st.n):
        for k in range(st.bonds.shape[1]):
            for j in st.bonds[i, k, :st.bond_counts[i, k]]:
                pairs.add((i, int(j)))
    return {(a, b) for a, b in pairs if (b, a) in pairs and a < b}


def test_remove_robot_keeps_the_state_consistent():
    sim = Simulator("water", seed=1)
    sim.run(300)
    st, cfg = sim.state, sim.config
    bonded = [i for i in range(st.n) if st.bond_counts[i].sum() == 2 and st.species[i] == 1]
    i = bonded[0]
    partners = set(st.bonds[i, 0, :st.bond_counts[i, 0]].tolist())
    new, ncfg = remove_robot(st, cfg, i)
    assert new.n == st.n - 1 and ncfg.species[1].count == cfg.species[1].count - 1
    _check_consistent(new, ncfg)
    renum = {j: j - (j > i) for j in range(st.n) if j != i}
    want = {(renum[a], renum[b]) for a, b in _mutual_pairs(st) if i not in (a, b)}
    assert _mutual_pairs(new) == want
    for j in partners:  # partners lost a bond: no longer saturated
        assert not new.bounded[renum[j]]
    assert st.n == 180  # the input is untouched
    sim2 = Simulator(ncfg, seed=st.seed)
    sim2.set_state(new)
    sim2.run(5)


def test_add_robot_keeps_the_state_consistent():
    sim = Simulator("water", seed=1)
    sim.run(50)
    new, ncfg = add_robot(sim.state, sim.config, "carbon", (0.5, -0.5))
    assert new.n == 181 and new.species[-1] == 3 and ncfg.species[3].count == 1
    np.testing.assert_array_equal(new.positions[-1], (0.5, -0.5))
    _check_consistent(new, ncfg)
    np.testing.assert_array_equal(new.bonds[:180], sim.state.bonds)
    sim2 = Simulator(ncfg, seed=new.seed)
    sim2.set_state(new)
    sim2.run(5)
    with pytest.raises(ValueError, match="species"):
        add_robot(sim.state, sim.config, 7, (0, 0))


def test_adding_and_removing_anchors_keeps_the_config_valid():
    sim = Simulator("bridge-numerical", seed=1)
    sim.run(20)
    new, cfg = add_robot(sim.state, sim.config, "anchor", (0.0, 0.8))
    assert len(cfg.anchor_positions) == 3
    _check_consistent(new, cfg)
    new2, cfg2 = remove_robot(new, cfg, int(np.flatnonzero(new.anchor)[0]))
    assert len(cfg2.anchor_positions) == 2
    _check_consistent(new2, cfg2)
    s = Simulator(cfg2, seed=1)
    s.set_state(new2)
    assert "connected" in s.step().extra


def test_app_mouse_adds_and_removes_robots_keeping_the_constraints():
    app = App("water", seed=1, speed=2, background=False)
    press(app, "2", "]")
    cons = [np.array(a) for a in orbitals_bound(app.sim)]
    press(app, "4")  # carbon
    app.handle(mouse_event(app.pg, "down", app.world_to_screen((0.1, 0.1)), 3))
    assert app.sim.n == 181 and app.sim.state.species[-1] == 3
    assert app.sim.config.species[3].count == 1
    for a, b in zip(orbitals_bound(app.sim), cons, strict=True):
        np.testing.assert_array_equal(a, b)
    app.tick()
    pos = app.world_to_screen(app.sim.state.positions[180])
    app.handle(mouse_event(app.pg, "down", pos, 1, shift=True))
    assert app.sim.n == 180 and app.sim.config.species[3].count == 0
    app.tick()
    app.frame()


# ---- pygame missing ----------------------------------------------------------------------------


def test_a_clear_error_without_pygame(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pygame", None)
    with pytest.raises(ImportError, match=r"pip install pygame"):
        App(small_water())
    assert main(["play", "water", "--headless-frames", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: swarm-chem play needs pygame") and "[media]" in err


# ---- molecule on demand -----------------------------------------------------------------------


def test_a_typed_target_gets_the_search_constraints(tmp_path):
    calls = []

    def fake_search(target, **kw):
        calls.append((target, kw))
        kw["cache"].put(("k",), SimpleNamespace(graded=0.5, exact=0.25, bound=(1, 2),
                                               orbitals=((1, 1), (2, 0))))
        return SimpleNamespace(species=dict(kw["species"]), best_bound=(1, 2),
                               best_orbitals=((1, 1), (2, 0)), best_score=0.9, best_exact=0.8)

    app = App("water", seed=1, speed=5, background=False, search_fn=fake_search,
              search_options=SearchOptions(budget=5, iterations=50))
    press(app, "1", "u", "2", "d")  # H -> H 2, O -> H 1: no water any more
    orb0, bound0 = (np.array(a) for a in orbitals_bound(app.sim))
    press(app, "t")
    for e in text_events(app.pg, "H2O"):
        app.handle(e)
    assert app.typing == "H2O"
    app.handle(key_event(app.pg, "enter"))
    target, kw = calls[0]
    assert target == "H2O" and kw["species"] == {"hydrogen": 120, "oxygen": 60}
    assert kw["budget"] == 5 and kw["iterations"] == 50
    orb, bound = orbitals_bound(app.sim)
    assert list(bound[:2]) == [1, 2] and bound[2:].tolist() == bound0[2:].tolist()
    np.testing.assert_array_equal(orb[:2, :2], [[1, 1], [2, 0]])
    np.testing.assert_array_equal(orb[2:], orb0[2:])
    assert app.job.state == "done" and app.job.done == 1
    for _ in range(20):
        app.tick()
    assert app.target_score is not None and app.target_score.graded > 0
    text = [ln.text for ln in app.panel_lines()]
    assert "H2O" in text and any(t.startswith("now graded") for t in text)


def test_a_target_search_in_the_background():
    def slow_search(target, **kw):
        return SimpleNamespace(species={"hydrogen": 12, "oxygen": 6}, best_bound=(2, 1),
                               best_orbitals=((1, 1), (1, 0)), best_score=0.1, best_exact=0.0)

    app = App(small_water(), seed=1, speed=1, background=True, search_fn=slow_search)
    assert app.request_target("H2O")
    assert app.job.join(30)
    app.tick()
    assert list(app.sim.constraints.bound[:2]) == [2, 1]
    assert not app.request_target("Xy3")  # does not parse: a message, no new request
    assert "target" in app.message
    assert not app.request_target("CH4")  # no carbon robots on screen
    assert app.message.startswith("CH4 needs carbon: press 4 and right-click")
    assert not app.request_target("ring:30")
    assert "more than the swarm's 18" in app.message


def test_a_typed_target_runs_the_real_search():
    pytest.importorskip("networkx")
    app = App(small_water(), seed=1, speed=5, background=False,
              search_options=SearchOptions(budget=2, iterations=30, early_stop=None,
                                           method="random"))
    assert app.request_target("H2O")
    job = app.job
    assert job.state == "done", job.error
    assert job.done == 2 and job.names == ["hydrogen", "oxygen"]
    orb, bound = orbitals_bound(app.sim)
    res = job._result
    np.testing.assert_array_equal(orb[:2, :2], res.best_orbitals)
    np.testing.assert_array_equal(bound[:2], res.best_bound)
    app.tick()
    assert app.target_score is not None


# ---- drawing ---------------------------------------------------------------------------------


def test_panel_text_stays_in_its_line():
    from swarm_chem_env.play.draw import LINE_H, PAD, PANEL_BG, Line, Panel
    from swarm_chem_env.render.font import font_name

    assert font_name() == "DejaVu Sans Mono"
    view = np.zeros((200, 300, 3), np.uint8)
    panel = Panel()
    panel.draw(view, [Line("")] * 3)
    empty = view.copy()
    # descenders and underscores are drawn inside the line's band (anti-aliased, in fg)...
    assert panel.draw(view, [Line(""), Line("gjpq_y Ag", fg=(30, 70, 150))]) == 1
    changed = np.any(view != empty, axis=-1)
    rows = np.nonzero(changed.any(axis=1))[0]
    assert PAD + LINE_H <= rows.min() and rows.max() < PAD + 2 * LINE_H
    assert np.any(np.all(view[changed] == (30, 70, 150), axis=-1))
    assert np.all(view[changed].astype(int) <= np.array(PANEL_BG))  # blends toward the fg
    # ...so redrawing the line as blank leaves no trace
    panel.draw(view, [Line("")] * 3)
    np.testing.assert_array_equal(view, empty)


def test_the_arena_is_render_frames_picture():
    from swarm_chem_env.render import render_frame

    app = App("water", seed=3, speed=10, size=(900, 600), background=False)
    for _ in range(20):
        app.tick()
    app.show_velocities = True
    img = app.frame()
    st, c = app.sim.state, app.sim.config
    want = render_frame(st.positions, st.species, st.bonds, st.bond_counts,
                        half_width=c.world.half_width, radii=[s.radius for s in c.species],
                        bounded=st.bounded, step=st.step, text="10 steps/frame",
                        size=(app.arena_w, 600), velocities=st.velocities,
                        species_names=c.species_names)
    np.testing.assert_array_equal(img[:, :app.arena_w], want)
    again = app.frame()  # the cached background is reused: the same picture
    np.testing.assert_array_equal(again[:, :app.arena_w], want)


def test_a_policy_is_asked_for_the_constraints(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    from swarm_chem_env.design.env import BondDesignEnv

    species = {"hydrogen": 12, "oxygen": 6}
    env = BondDesignEnv("H2O", species, iterations=10)
    model = sb3.PPO("MlpPolicy", env, n_steps=8, batch_size=8, device="cpu", seed=0)
    model.design_meta = {"species": species, "max_bond": 4, "iterations": 10, "decisions": 1}
    model.save(tmp_path / "model.zip")
    app = App(small_water(), seed=1, background=False, policy=tmp_path / "model.zip",
              search_fn=lambda *a, **k: pytest.fail("the policy replaces the search"))
    assert app.request_target("H2O")
    job = app.job
    assert job.state == "done", job.error
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    bound, orb = env.canonical(action)
    np.testing.assert_array_equal(app.sim.constraints.bound[:2], bound)
    np.testing.assert_array_equal(app.sim.constraints.orbitals[:2, :2], orb)
    assert not isinstance(app.policy, (str, Path))  # the loaded model is kept
    other = App("bridge-numerical", background=False, policy=app.policy)
    cons = [np.array(a) for a in orbitals_bound(other.sim)]
    assert other.request_target("O2")
    assert other.job.state == "failed" and "trained on the species" in other.job.error
    assert "trained on the species" in other.message
    np.testing.assert_array_equal(other.sim.constraints.orbitals, cons[0])  # nothing applied


def test_species_outside_the_design_set_are_searched_on_the_swarm_itself():
    app = App("bridge-numerical", seed=1, background=False,
              search_options=SearchOptions(budget=2, iterations=20, early_stop=None))
    assert app.request_target("chain:3")
    job = app.job
    assert job.state == "done", job.error
    assert job.method == "random" and job.done == 2
    assert job.names == list(app.sim.config.species_names)
    orb, bound = orbitals_bound(app.sim)
    np.testing.assert_array_equal(orb, job._result.best_orbitals)
    np.testing.assert_array_equal(bound, job._result.best_bound)


def test_a_new_target_cancels_the_running_request():
    import threading
    import time

    started = threading.Event()

    def endless(target, **kw):
        started.set()
        while True:  # a search asks its cache before every episode
            kw["cache"].get(("key",))
            time.sleep(0.01)

    app = App(small_water(), seed=1, background=True, search_fn=endless)
    assert app.request_target("H2O")
    first = app.job
    assert started.wait(10)
    assert app.request_target("H2")
    assert first.join(10) and first.state == "cancelled"
    app.job.cancel()
    assert app.job.join(10)
    app.close()


def test_the_docs_list_the_key_table():
    from swarm_chem_env.play import help_rows

    doc = REPO / "docs" / "play.md"
    if not doc.is_file():
        pytest.skip("docs/play.md is not in this checkout")
    text = doc.read_text(encoding="utf-8")
    for keys, what in help_rows():
        assert f"| `{keys}` | {what} |" in text


# ---- a bridge on demand ----------------------------------------------------------------------


def test_a_bridge_on_demand_follows_the_dragged_anchor(tmp_path, capsys):
    # an events script drives the headless window: ask for "bridge", then drag anchor 1 away;
    # the designed rules for the nearest designed distance are applied, then re-applied
    from swarm_chem_env.design.bridge import DESIGNED_RULES, designed_rules

    script = tmp_path / "events.json"
    script.write_text(json.dumps([
        {"frame": 0, "type": "target", "text": "bridge"},
        {"frame": 3, "type": "drag", "anchor": 1, "to": [0.62, 0.3], "hold": 2},
    ]))
    app = App("bridge-real", seed=3, speed=5, background=False)
    from swarm_chem_env.play.run import load_events, run_headless

    run_headless(app, 30, load_events(script), None)
    d = float(np.hypot(*np.subtract(*app.sim.state.positions[app.sim.anchor_ids])))
    near = min(DESIGNED_RULES["bridge-real"], key=lambda x: (abs(x - d), x))
    assert app.target.spec == f"bridge-real:{near:g}"
    bound, orbitals = designed_rules("bridge-real", d)
    orb_now, bound_now = orbitals_bound(app.sim)
    from swarm_chem_env.design.canonical import canonical

    counts = [s.count for s in app.sim.config.species]
    cb, co = canonical(bound, orbitals, counts)
    nb, no = canonical(bound_now, orb_now, counts)
    np.testing.assert_array_equal(cb, nb)
    np.testing.assert_array_equal(co, no)
    text = [ln.text for ln in app.panel_lines()]
    assert "designed rules live" in text and any(t.startswith("now ") for t in text)
    assert main(["play", "bridge-real", "--headless-frames", "30", "--events", str(script)]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["target"] == f"bridge-real:{near:g}" and out["exact"] in (0.0, 1.0)


def test_a_bridge_needs_the_bridge_swarm():
    app = App(small_water(), seed=1, background=False)
    assert not app.request_bridge()
    assert "designed rules are for the bridge" in app._message[0]
    assert app.target is None and app.bridge is None


# ---- a learned schedule, live ------------------------------------------------------------------

#: three phases on oxygen and carbon (the schedule's order), 7, 5 and 4 iterations long
SCHEDULE = {"target": "ring:6", "species": ["oxygen", "carbon"],
            "phases": [{"iterations": 7, "bound": [2, 3], "orbitals": [[1, 1], [1, 3]]},
                       {"iterations": 5, "bound": [2, 2], "orbitals": [[2, 2], [2, 2]]},
                       {"iterations": 4, "bound": [1, 2], "orbitals": [[0, 1], [2, 1]]}]}


def small_oxocarbon():
    cfg = load_config("oxocarbon")
    return cfg.with_counts(oxygen=24, carbon=12).replace(half_width=2.2)


def write_schedule(tmp_path, data=None, name="sched.json"):
    path = tmp_path / name
    path.write_text(json.dumps(SCHEDULE if data is None else data))
    return path


def mapped_phase(sim0_constraints, phase):
    """A phase put onto the H, O, N, C table by hand: O is row 1, C row 3, the rest kept."""
    orb, bound = (np.array(a) for a in sim0_constraints)
    for a, i in enumerate((1, 3)):
        bound[i] = phase["bound"][a]
        for b, k in enumerate((1, 3)):
            orb[i, k] = phase["orbitals"][a][b]
    return orb, bound


def test_a_schedule_switches_phases_at_their_iterations(tmp_path):
    from swarm_chem_env.play import Session

    path = write_schedule(tmp_path)
    s = Session(Simulator(small_oxocarbon(), seed=1), speed=1, background=False)
    base = [np.array(a) for a in orbitals_bound(s.sim)]
    for _ in range(3):
        s.step()  # the schedule starts at iteration 3, not 0
    assert s.request_schedule(path)
    assert s.target.spec == "ring:6" and s.schedule is not None
    want = [mapped_phase(base, p) for p in SCHEDULE["phases"]]
    ref = Simulator(small_oxocarbon(), seed=1)  # the same swarm, switched by hand
    ref.run(3)
    starts = {3: 0, 3 + 7: 1, 3 + 12: 2}
    while s.sim.state.step < 3 + 16 + 6:
        step = s.sim.state.step
        if step in starts:
            orb, bound = want[starts[step]]
            ref.set_constraints(bound=bound, orbitals=orb)
        k = max(v for t, v in starts.items() if t <= step)
        for got, exp in zip(orbitals_bound(s.sim), want[k], strict=True):
            np.testing.assert_array_equal(got, exp, err_msg=f"iteration {step}")
        s.step()
        ref.step()
    np.testing.assert_array_equal(s.sim.state.positions, ref.state.positions)
    assert s.schedule.status(s.sim.state.step) == "phase 3/3, last phase"
    # ticks of several steps switch inside the tick, at the boundary iteration too
    s.reset()
    s.speed = 5
    assert s.schedule.status(0) == "phase 1/3, next change in 7 it"
    s.tick()
    s.tick()
    assert s.sim.state.step == 10
    np.testing.assert_array_equal(s.sim.constraints.bound, want[1][1])
    assert s.schedule.status(10) == "phase 2/3, next change in 2 it"
    s.update_score()
    lines = [ln.text for ln in panel_of(s)]
    assert "schedule: phase 2/3" in lines and "next change in 2 it" in lines
    assert "ring:6" in lines and any(t.startswith("now graded") for t in lines)


def panel_of(session):
    from swarm_chem_env.play.panel import panel_lines

    return panel_lines(session)


def test_a_bridge_schedule_runs_on_the_bridge_swarm_and_scores_the_bridge(tmp_path):
    # a learned per-move schedule (benchmarks/bridge_design.py's schedule_<preset>.json form)
    from swarm_chem_env.play import Session
    from swarm_chem_env.play.bridge_demand import BridgeScore, bridge_score

    paper = {"bound": [2, 2, 1], "orbitals": [[2, 1, 0], [2, 0, 1], [1, 1, 0]]}
    none = {"bound": [1, 1, 1], "orbitals": [[0, 0, 0]] * 3}
    data = {"target": "bridge-real:moves", "species": ["o_like", "c_like", "anchor"],
            "phases": [{"iterations": 6, **paper}, {"iterations": 4, **none},
                       {"iterations": 5, **paper}]}
    path = write_schedule(tmp_path, data, "bridge.json")
    s = Session(Simulator(load_config("bridge-real"), seed=2), speed=1, background=False)
    assert s.request_schedule(path), s.message
    assert s.target.spec == "bridge-real:moves"
    ref = Simulator(load_config("bridge-real"), seed=2)  # switched by hand
    for step, phase in ((0, paper), (6, none), (10, paper)):
        assert s.sim.state.step == step
        ref.set_constraints(bound=phase["bound"], orbitals=phase["orbitals"])
        np.testing.assert_array_equal(s.sim.constraints.bound, ref.constraints.bound)
        n = 6 if step == 0 else 4 if step == 6 else 3
        for _ in range(n):
            s.step()
            ref.step()
    np.testing.assert_array_equal(s.sim.state.positions, ref.state.positions)
    s.update_score()
    assert isinstance(s.target_score, BridgeScore)
    assert s.target_score.graded == bridge_score(ref).graded
    # a bridge schedule needs the two anchors
    water = Session(Simulator(small_oxocarbon(), seed=1), background=False)
    assert not water.request_schedule(path)
    assert "robots of its species" in water.message


def test_a_design_schedules_job_file_is_read_in_the_design_order(tmp_path):
    from swarm_chem_env.play.schedule_demand import ScheduleDemand

    job = {"job": {"target": "ring:6", "species": "carbon=12,oxygen=24", "total": 20,
                   "decisions": 2},
           "proposal": {"schedule": [{"bound": [2, 3], "orbitals": [[1, 1], [1, 3]],
                                      "class_id": 1},
                                     {"bound": [2, 2], "orbitals": [[2, 2], [2, 2]],
                                      "class_id": 2}]}}
    d = ScheduleDemand.load(write_schedule(tmp_path, job))
    assert d.species == ["oxygen", "carbon"]  # the design swarm's type order
    assert [p.iterations for p in d.phases] == [10, 10]
    sim = Simulator(small_oxocarbon(), seed=1)
    base = orbitals_bound(sim)
    d.start(sim)
    k, cons = d.update(0)
    want = mapped_phase(base, job["proposal"]["schedule"][0])
    np.testing.assert_array_equal(cons.orbitals, want[0])
    np.testing.assert_array_equal(cons.bound, want[1])
    assert d.update(9) is None and d.update(10)[0] == 1 and d.update(500) is None


def test_a_typed_target_or_an_edit_stops_the_schedule(tmp_path):
    from swarm_chem_env.play.run import run_headless

    def fake_search(target, **kw):
        return SimpleNamespace(species=dict(kw["species"]), best_bound=(1, 1),
                               best_orbitals=((0, 1), (1, 0)), best_score=0.5, best_exact=0.0)

    path = write_schedule(tmp_path)
    app = App(small_oxocarbon(), seed=1, speed=2, background=False, search_fn=fake_search)
    run_headless(app, 5, [{"frame": 0, "type": "target", "text": f"schedule {path}"},
                          {"frame": 4, "type": "target", "text": "CO2"}])
    assert app.schedule is None and app.target.spec == "CO2"
    assert app.message.startswith("schedule stopped (new target CO2); CO2: constraints")
    np.testing.assert_array_equal(app.sim.constraints.bound[[1, 3]], [1, 1])
    assert app.sim.state.step == 10
    for _ in range(5):  # no phase comes back
        app.tick()
    np.testing.assert_array_equal(app.sim.constraints.bound[[1, 3]], [1, 1])
    # a bond-rule key stops it too, the target (and its score) kept
    assert app.request_schedule(path) and app.schedule is not None
    press(app, "2", "]")
    assert app.schedule is None and app.target.spec == "ring:6"
    assert app.message == "schedule stopped (bond rules edited)"
    assert app.request_schedule(path)
    assert app.request_target("bridge") is False  # not a bridge swarm: the schedule runs on
    assert app.schedule is not None


@pytest.mark.parametrize("data, match", [
    ({"target": "ring:6", "species": ["oxygen", "carbon"]}, r"expected the key 'phases'"),
    ({"phases": []}, r"expected the key 'target'"),
    ([1, 2], r"expected a design_schedules job JSON .* found list"),
    ({**SCHEDULE, "species": "oxygen"}, r"species: expected a list of distinct species"),
    ({**SCHEDULE, "phases": [{"iterations": 5, "bound": [2], "orbitals": [[1, 1], [1, 3]]}]},
     r"phases\[0\] bound: expected a list of 2 integers"),
    ({**SCHEDULE, "phases": [{"iterations": 5, "bound": [2, 2], "orbitals": [[1, 1]]}]},
     r"phases\[0\] orbitals: expected 2 rows of 2 integers"),
    ({**SCHEDULE, "phases": [{"bound": [2, 2], "orbitals": [[1, 1], [1, 1]]}]},
     r"phases\[0\] iterations: expected an integer >= 1, found None"),
    ({**SCHEDULE, "species": ["hydrogen", "carbon"]},
     r"expected robots of its species \['hydrogen', 'carbon'\] on screen, found no hydrogen"),
    ({**SCHEDULE, "phases": [{"iterations": 5, "bound": [2, 2], "orbitals": [[1, 9], [1, 1]]}]},
     r"phase 0: "),
    ({"job": {"target": "ring:6", "species": "oxygen=4,carbon=2", "total": 20, "decisions": 2},
      "proposal": {"schedule": [{"bound": [2, 2], "orbitals": [[1, 1], [1, 1]]}]}},
     r"proposal schedule: expected a list of 2 settings \(decisions\), found 1"),
    ({"job": {"target": "ring:6", "species": "oxygen=4", "decisions": 1},
      "proposal": {"schedule": []}}, r"job: expected the key 'total'"),
])
def test_a_bad_schedule_file_is_one_clear_line(tmp_path, data, match):
    from swarm_chem_env.play import Session
    from swarm_chem_env.play.schedule_demand import ScheduleDemand

    path = write_schedule(tmp_path, data)
    sim = Simulator(small_oxocarbon(), seed=1)
    with pytest.raises(ValueError, match=match) as info:
        ScheduleDemand.load(path).start(sim)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("schedule sched.json") and "fix: " in msg
    s = Session(sim, background=False)
    cons = [np.array(a) for a in orbitals_bound(sim)]
    assert not s.request_schedule(path)
    assert s.message == msg[:300] and s.schedule is None and s.target is None
    np.testing.assert_array_equal(sim.constraints.orbitals, cons[0])  # nothing applied


def test_a_schedule_file_that_is_not_there_or_not_json(tmp_path):
    from swarm_chem_env.play import Session

    s = Session(Simulator(small_oxocarbon(), seed=1), background=False)
    assert not s.request_target(f"schedule {tmp_path / 'none.json'}")
    assert s.message.startswith("schedule none.json: expected a readable JSON file")
    (tmp_path / "bad.json").write_text("{")
    assert not s.request_target(f"schedule {tmp_path / 'bad.json'}")
    assert s.message.startswith("schedule bad.json: expected JSON, found a parse error")
    assert not s.request_target("schedule")
    assert "expected a file after 'schedule'" in s.message


def test_play_schedule_from_the_cli(tmp_path, capsys):
    yaml_path = tmp_path / "oxo.yaml"
    small_oxocarbon().to_yaml(yaml_path)
    path = write_schedule(tmp_path)
    assert main(["play", str(yaml_path), "--headless-frames", "2", "--speed", "4",
                 "--schedule", str(path)]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["step"] == 8 and out["target"] == "ring:6"
    assert out["schedule"] == {"phase": 2, "phases": 3}
    assert main(["play", "water", "--headless-frames", "1", "--schedule", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: schedule sched.json: expected robots of its species")
    assert len(err.strip().splitlines()) == 1
