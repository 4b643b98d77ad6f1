"""The ``swarm-chem play`` app: a live swarm driven by pygame events, drawn into numpy frames.

:class:`App` is the whole loop as a function of (state, events) -> (state, frame):
``handle(event)`` takes one pygame event (or a synthetic one: :mod:`.bindings` builds them),
``tick()`` advances the swarm (``speed`` steps unless paused; dragged robots are held at the
pointer before every step) and applies finished requests, ``frame()`` draws the frame buffer
(an (H, W, 3) uint8 array, reused from frame to frame) and feeds the recorder. Nothing here
opens a window: :func:`swarm_chem_env.play.run.run_window` shows the frames,
:func:`~swarm_chem_env.play.run.run_headless` runs a scripted session.

Layout of a frame: the arena (``render_frame``'s picture of the swarm, anchors ringed in orange, the
dragged robot in blue, the help overlay over it when shown) on the left, the side panel (status,
census, metrics, the bond-rule matrix with the selection highlighted, the target) on the right.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections import deque
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..configs import ConfigError
from ..render.font import blit_text
from ..render.raster import FrameLayout
from ..render.window import PYGAME_HINT
from ..simulator import Simulator
from .bindings import DISPATCH, help_rows, key_id, mouse_id
from .bridge_demand import BridgeDemand, BridgeScore, is_bridge_request
from .draw import (
    BOUND_MARK,
    CELL_MARK,
    DIM,
    FG,
    GOOD,
    HEAD,
    ROW_MARK,
    WARN,
    ArenaRenderer,
    Line,
    Panel,
    draw_help,
    draw_rings,
    write_png,
)
from .edit import add_robot, remove_robot
from .ondemand import DesignJob, SearchOptions
from .record import Recorder

__all__ = ["App", "require_pygame", "SPEEDS"]

#: the steps-per-frame settings ``+`` and ``-`` move through
SPEEDS = (1, 2, 3, 5, 10, 20, 30, 50, 100, 200)
ANCHOR_COLOR = (255, 140, 0)
ANCHOR_TEXT = (200, 90, 0)
DRAG_COLOR = (30, 120, 255)
PANEL_W = 360
MIN_SIZE = (320, 240)
_PANEL_CHARS = (PANEL_W - 16) // 12


def require_pygame():
    """``import pygame`` (quietly), or ImportError with the install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:
        raise ImportError(f"swarm-chem play needs pygame, which could not be imported ({exc}); "
                          f"install it: {PYGAME_HINT}") from exc
    return pygame


def _first_line(exc: BaseException, width: int = 200) -> str:
    s = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return s[:width]


def _wrap(text: str, width: int = _PANEL_CHARS, limit: int = 3) -> list[str]:
    words, out, cur = text.split(), [], ""
    for w in words:
        while len(w) > width:
            if cur:
                out.append(cur)
                cur = ""
            out.append(w[:width])
            w = w[width:]
        if not cur:
            cur = w
        elif len(cur) + 1 + len(w) <= width:
            cur += " " + w
        else:
            out.append(cur)
            cur = w
    if cur:
        out.append(cur)
    return out[:limit]


class App:
    """A live swarm with the play bindings (:data:`.bindings.BINDINGS`).

    Parameters
    ----------
    config : preset name, YAML path or SwarmConfig (ignored when ``sim`` is given).
    seed : run seed (default: the config's).
    speed : steps per frame (``+``/``-`` change it).
    size : (width, height) of the frame in pixels (the window's; ``VIDEORESIZE`` changes it).
    out_dir : where ``s``, ``p`` and ``g`` write their files (``play-<step>.yaml/.npz/.png/
        .gif``) unless an event names a ``path``.
    policy : a PPO model (or its path) to ask for constraints instead of searching.
    search_fn : replaces :func:`swarm_chem_env.design.search.search` (tests inject a fake).
    search_options : :class:`.ondemand.SearchOptions` (budget, iterations, ...).
    background : run requests and video writing in threads (False: at once, in the caller;
        headless runs and tests use this for reproducible results).
    sim : a simulator to play (e.g. ``Simulator.load(path)``).
    record_fps, record_scale : the recorded video's frame rate and downscale factor (GIFs
        keep every ``record_scale``-th pixel; MP4s are full size).
    """

    def __init__(self, config="water", seed: int | None = None, *, speed: int = 10,
                 size: tuple[int, int] = (960, 640), out_dir: str | Path = ".", policy=None,
                 search_fn=None, search_options: SearchOptions | None = None,
                 background: bool = True, sim: Simulator | None = None,
                 record_fps: float = 25.0, record_scale: int = 2):
        self.pg = require_pygame()
        self.sim = sim if sim is not None else Simulator(config, seed)
        if int(speed) < 1:
            raise ValueError(f"speed: expected steps per frame >= 1, found {speed!r}")
        self.speed = int(speed)
        self.out_dir = Path(out_dir)
        self.policy = policy
        self.search_fn = search_fn
        self.search_options = search_options or SearchOptions()
        self.background = bool(background)
        self.record_fps = float(record_fps)
        self.record_scale = max(1, int(record_scale))
        self.paused = False
        self.running = True
        self.show_help = False
        self.show_velocities = False
        self.typing: str | None = None
        self.target = None
        self.target_score = None
        self.bridge: BridgeDemand | None = None
        self._score_due = False
        self.job: DesignJob | None = None
        self._job_seen = True
        self.last_action: str | None = None
        self.frames = 0
        self.ticks = 0
        counts = [s.count for s in self.sim.config.species]
        self.selected = next((k for k, c in enumerate(counts) if c > 0), 0)
        self.partner = self.selected
        self._message: tuple[str, tuple, int] | None = None
        self._drag: SimpleNamespace | None = None
        self._rng = np.random.default_rng([int(self.sim.state.seed), 7919])
        self._rec: SimpleNamespace | None = None
        self._writers: list[Recorder] = []
        self._times: deque[float] = deque(maxlen=30)
        self._fps_text = "-"
        self.panel = Panel()
        self.last_metrics = self.sim.metrics()
        self._buf = np.zeros((1, 1, 3), np.uint8)
        self._drawn = False
        self.resize(size)

    # ---- geometry -----------------------------------------------------------------------------
    def resize(self, size) -> None:
        """New frame size (width, height) in pixels (at least 320 x 240)."""
        w, h = (max(int(s), m) for s, m in zip(size, MIN_SIZE, strict=True))
        self.size = (w, h)
        pw = PANEL_W if w >= 2 * PANEL_W else w // 2
        self.arena_w = (w - pw) // 2 * 2
        self._buf = np.zeros((h, w, 3), np.uint8)
        self.panel.invalidate()
        self._drawn = False
        self._relayout()

    def _relayout(self) -> None:
        c = self.sim.config
        self._layout = FrameLayout(c.world.half_width, (self.arena_w, self.size[1]))
        self._radii = np.array(c.radii, np.float64)
        self._radius_px = np.maximum(self._radii * self._layout.scale, 1.5)
        arena = getattr(self, "_arena", None)
        if arena is None or arena.names != list(c.species_names) or arena.walls != c.world.walls:
            self._arena = ArenaRenderer(c.world.half_width, self._radii, c.species_names,
                                        c.world.walls)

    def world_to_screen(self, xy) -> tuple[int, int]:
        """The window pixel (x, y) a world point (metres) falls in."""
        rows, cols = self._layout.rows_cols(np.asarray(xy, np.float64))
        return int(math.floor(cols)), int(math.floor(rows))

    def screen_to_world(self, pos) -> np.ndarray:
        """The world point (metres) at the centre of window pixel ``pos`` = (x, y)."""
        L = self._layout
        x, y = float(pos[0]) + 0.5, float(pos[1]) + 0.5
        return np.array([(x - L.cx) / L.scale, (L.cy - y) / L.scale])

    def robot_at(self, pos) -> int | None:
        """The robot under window pixel ``pos`` (the nearest within its radius + 4 px)."""
        st = self.sim.state
        if st.n == 0 or pos[0] >= self.arena_w:
            return None
        rows, cols = self._layout.rows_cols(st.positions)
        d2 = (rows - (pos[1] + 0.5)) ** 2 + (cols - (pos[0] + 0.5)) ** 2
        i = int(np.argmin(d2))
        reach = self._radius_px[st.species[i]] + 4.0
        return i if d2[i] <= reach * reach else None

    # ---- messages -----------------------------------------------------------------------------
    def say(self, text: str, colour=FG, frames: int = 120) -> None:
        """Show ``text`` on the panel for ``frames`` frames."""
        self._message = (str(text), tuple(colour), self.frames + int(frames))

    @property
    def message(self) -> str | None:
        m = self._message
        return None if m is None or m[2] < self.frames else m[0]

    # ---- events -------------------------------------------------------------------------------
    def _mods(self) -> int:
        try:
            return int(self.pg.key.get_mods())
        except Exception:  # noqa: BLE001 - no display: no modifier state
            return 0

    def handle(self, event) -> None:
        """Take one pygame event (keys, mouse, resize, quit)."""
        pg = self.pg
        t = event.type
        if t == pg.QUIT:
            self.running = False
        elif t == pg.VIDEORESIZE:
            self.resize(getattr(event, "size", (event.w, event.h)))
        elif t == pg.KEYDOWN:
            if self.typing is not None:
                self._type(event)
                return
            kid = key_id(event, pg)
            b = DISPATCH.get(kid) if kid is not None else None
            if b is not None and "mouse" not in kid:
                self._do(b.action, kid, event)
        elif t == pg.MOUSEBUTTONDOWN:
            if event.pos[0] >= self.arena_w:
                return
            mid = mouse_id(event, pg, self._mods())
            b = DISPATCH.get(mid)
            if b is not None:
                self._do(b.action, mid, event)
        elif t == pg.MOUSEMOTION:
            if self._drag is not None:
                self._drag.xy = self._clamp(self.screen_to_world(event.pos))
                self._hold()
        elif t == pg.MOUSEBUTTONUP:
            if self._drag is not None and int(getattr(event, "button", 1)) == 1:
                self._drag.xy = self._clamp(self.screen_to_world(event.pos))
                self._hold()
                self._drag = None

    def _do(self, action: str, input_id: str, event) -> None:
        self.last_action = action
        getattr(self, "act_" + action)(input_id, event)

    def _type(self, event) -> None:
        pg = self.pg
        if event.key in (pg.K_RETURN, pg.K_KP_ENTER):
            text, self.typing = self.typing.strip(), None
            if text:
                self.request_target(text)
        elif event.key == pg.K_ESCAPE:
            self.typing = None
        elif event.key == pg.K_BACKSPACE:
            self.typing = self.typing[:-1]
        else:
            u = getattr(event, "unicode", "") or ""
            if len(u) == 1 and u.isprintable() and len(self.typing) < 40:
                self.typing += u

    # ---- stepping -----------------------------------------------------------------------------
    def _clamp(self, xy) -> np.ndarray:
        hw = self.sim.config.world.half_width
        return np.clip(np.asarray(xy, np.float64), -hw, hw)

    def _hold(self) -> None:
        """Put the dragged robot at the pointer, at rest. (The simulator caches sensing only for
        ``sense()``/``observations()`` callers, which the app is not, so writing the state
        arrays between steps is safe; anchors go through ``move_anchor``.)"""
        d = self._drag
        if d is None:
            return
        sim = self.sim
        if d.i >= sim.n:
            self._drag = None
            return
        if sim.state.anchor[d.i]:
            sim.move_anchor(int(np.searchsorted(sim.anchor_ids, d.i)), d.xy)
        else:
            sim.state.positions[d.i] = d.xy
            sim.state.velocities[d.i] = 0.0

    def _step(self) -> None:
        self._hold()
        self.last_metrics = self.sim.step()

    def tick(self) -> None:
        """One frame's worth of simulation: apply a finished request, then ``speed`` steps
        unless paused (the dragged robot held before each), then the target's score."""
        self._poll_job()
        if self._writers:
            self._poll_writers()
        if not self.paused:
            for _ in range(self.speed):
                self._step()
        self._hold()
        self.ticks += 1
        if self.bridge is not None and self.ticks % 10 == 0:
            self._apply_bridge()
        if self.target is not None and (self.ticks % 10 == 0 or self._score_due):
            self._update_score()

    def update(self, events=()) -> np.ndarray:
        """``handle`` every event, ``tick``, and return the new ``frame``."""
        for e in events:
            self.handle(e)
        self.tick()
        return self.frame()

    def _update_score(self) -> None:
        from ..design.targets import score

        self._score_due = False
        st = self.sim.state
        if self.bridge is not None:
            self.target_score = self.bridge.score(self.sim)
            return
        try:
            self.target_score = score(self.target, st.species, st.bonds, st.bond_counts,
                                      st.bounded, self.sim.config.symbols)
        except ValueError as exc:
            self.say(f"score: {_first_line(exc)}", WARN)
            self.target = None

    # ---- the swarm ----------------------------------------------------------------------------
    def _replace_swarm(self, state, config) -> None:
        orb, bound = self.sim.constraints
        sim = Simulator(config, seed=state.seed)
        sim.set_state(state)
        sim.set_constraints(orb, bound)
        self.sim = sim
        self.last_metrics = sim.metrics()
        self._drag = None
        self._relayout()
        self._score_due = True
        if self.bridge is not None:  # the anchors may have changed: ask again
            self.bridge = None
            self.target = None
            self.request_bridge()

    def set_constraints(self, orbitals=None, bound=None) -> bool:
        try:
            self.sim.set_constraints(orbitals, bound)
        except ValueError as exc:
            self.say(_first_line(exc), WARN)
            return False
        return True

    # ---- actions (one per binding: App.act_<action>(input_id, event)) -------------------------
    def act_pause(self, kid, event) -> None:
        self.paused = not self.paused

    def act_single_step(self, kid, event) -> None:
        self.paused = True
        self._step()
        self._hold()

    def act_faster(self, kid, event) -> None:
        self.speed = next((s for s in SPEEDS if s > self.speed), self.speed)

    def act_slower(self, kid, event) -> None:
        self.speed = next((s for s in reversed(SPEEDS) if s < self.speed), self.speed)

    def act_reset(self, kid, event) -> None:
        seed = int(self._rng.integers(0, 2**31 - 1))
        orb, bound = self.sim.constraints
        sim = Simulator(self.sim.config, seed)
        sim.set_constraints(orb, bound)
        self.sim = sim
        self.last_metrics = sim.metrics()
        self._drag = None
        self._score_due = True
        self.say(f"reset, seed {seed}")

    def _species_key(self, kid: str) -> int | None:
        k = int(kid[-1]) - 1
        S = self.sim.config.n_species
        if k >= S:
            self.say(f"no species {k + 1}: this swarm has {S}", WARN)
            return None
        return k

    def act_select_species(self, kid, event) -> None:
        k = self._species_key(kid)
        if k is not None:
            self.selected = k

    def act_select_partner(self, kid, event) -> None:
        k = self._species_key(kid)
        if k is not None:
            self.partner = k

    def act_next_partner(self, kid, event) -> None:
        self.partner = (self.partner + 1) % self.sim.config.n_species

    def act_previous_partner(self, kid, event) -> None:
        self.partner = (self.partner - 1) % self.sim.config.n_species

    def _bump_bound(self, delta: int) -> None:
        orb, bound = self.sim.constraints
        b = np.array(bound)
        new = int(np.clip(b[self.selected] + delta, 1, self.sim.config.max_bond))
        if new == b[self.selected]:
            self.say(f"bound stays {new} (1..{self.sim.config.max_bond})", WARN, 60)
            return
        b[self.selected] = new
        self.set_constraints(bound=b)

    def _bump_capacity(self, delta: int) -> None:
        orb, _ = self.sim.constraints
        o = np.array(orb)
        i, k = self.selected, self.partner
        new = int(np.clip(o[i, k] + delta, 0, self.sim.config.max_bond))
        if new == o[i, k]:
            self.say(f"capacity stays {new} (0..{self.sim.config.max_bond})", WARN, 60)
            return
        o[i, k] = new
        self.set_constraints(orbitals=o)

    def act_bound_up(self, kid, event) -> None:
        self._bump_bound(+1)

    def act_bound_down(self, kid, event) -> None:
        self._bump_bound(-1)

    def act_capacity_up(self, kid, event) -> None:
        self._bump_capacity(+1)

    def act_capacity_down(self, kid, event) -> None:
        self._bump_capacity(-1)

    def act_restore(self, kid, event) -> None:
        c = self.sim.config
        if self.set_constraints([s.orbitals for s in c.species], [s.bound for s in c.species]):
            self.say("the config's bond rules restored")

    def act_velocities(self, kid, event) -> None:
        self.show_velocities = not self.show_velocities

    def _path(self, event, suffix: str) -> Path:
        given = getattr(event, "path", None)
        p = Path(given) if given else self.out_dir / f"play-{self.sim.state.step:06d}{suffix}"
        if p.suffix == "":
            p = p.with_suffix(suffix)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def act_save(self, kid, event) -> None:
        self.save(self._path(event, ".yaml").with_suffix(""))

    def save(self, stem) -> tuple[Path, Path]:
        """Write ``<stem>.yaml`` (the config, with the constraints in force as the species'
        orbitals and bounds when they make a valid config, and the state's seed) and
        ``<stem>.npz`` (the state, which carries the constraints in force too); both load with
        ``swarm-chem simulate <stem>.yaml --load-state <stem>.npz``."""
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        sim = self.sim
        cfg = sim.config
        orb, bound = sim.constraints
        try:
            species = tuple(dataclasses.replace(s, orbitals=tuple(int(x) for x in orb[i]),
                                                bound=int(bound[i]))
                            for i, s in enumerate(cfg.species))
            out = dataclasses.replace(cfg, species=species, seed=sim.state.seed)
            where = "rules in both"
        except ConfigError:
            out = dataclasses.replace(cfg, seed=sim.state.seed)
            where = "rules in the .npz only"
        yaml_path = stem.with_name(stem.name + ".yaml")
        npz_path = stem.with_name(stem.name + ".npz")
        try:
            out.to_yaml(yaml_path)
            sim.save(npz_path)
        except OSError as exc:
            self.say(f"save failed: {exc.strerror or exc}", WARN)
            raise
        self.say(f"saved {yaml_path.name} + .npz ({where})", GOOD)
        return yaml_path, npz_path

    def act_screenshot(self, kid, event) -> None:
        path = self._path(event, ".png")
        write_png(self._buf if self._drawn else self.frame(), path)
        self.say(f"wrote {path.name}", GOOD)

    def act_record(self, kid, event) -> None:
        if self._rec is None:
            path = self._path(event, ".gif")
            if path.suffix.lower() not in (".gif", ".mp4"):
                self.say(f"record: {path.name}: expected .gif or .mp4", WARN)
                return
            scale = self.record_scale if path.suffix.lower() == ".gif" else 1
            self._rec = Recorder(path, self.record_fps, scale)
            self.say(f"recording {path.name} (g stops)", GOOD)
        else:
            self.stop_recording()

    @property
    def recording(self) -> bool:
        return self._rec is not None

    def stop_recording(self) -> Path | None:
        """End the recording; its file is complete at once (``background=False``) or once its
        writer thread ends (the panel says so)."""
        rec, self._rec = self._rec, None
        if rec is None:
            return None
        rec.finish(wait=not self.background)
        self._writers.append(rec)
        if self.background:
            self.say(f"writing {rec.path.name} ...")
        else:
            self._times.clear()  # the frame rate is not the wait for the writer
        self._poll_writers()
        return rec.path

    def _poll_writers(self) -> None:
        for rec in [r for r in self._writers if r.done]:
            self._writers.remove(rec)
            if rec.count == 0:
                self.say("recording stopped: no frames", WARN)
            elif rec.error is not None:
                self.say(f"recording: {_first_line(rec.error)}", WARN)
            else:
                self.say(f"wrote {rec.path.name} ({rec.count} frames)", GOOD)

    def act_type_target(self, kid, event) -> None:
        self.typing = ""
        self.show_help = False

    def act_help(self, kid, event) -> None:
        self.show_help = not self.show_help

    def act_escape(self, kid, event) -> None:
        self.show_help = False

    def act_quit(self, kid, event) -> None:
        self.running = False

    def act_grab(self, kid, event) -> None:
        i = self.robot_at(event.pos)
        if i is None:
            return
        self._drag = SimpleNamespace(i=i, xy=self._clamp(self.screen_to_world(event.pos)))
        self._hold()

    def act_add(self, kid, event) -> None:
        xy = self._clamp(self.screen_to_world(event.pos))
        try:
            state, cfg = add_robot(self.sim.state, self.sim.config, self.selected, xy)
        except ValueError as exc:
            self.say(f"cannot add: {_first_line(exc)}", WARN)
            return
        self._replace_swarm(state, cfg)

    def act_remove(self, kid, event) -> None:
        i = self.robot_at(event.pos)
        if i is None:
            return
        try:
            state, cfg = remove_robot(self.sim.state, self.sim.config, i)
        except ValueError as exc:
            self.say(f"cannot remove: {_first_line(exc)}", WARN)
            return
        self._replace_swarm(state, cfg)

    # ---- molecule on demand -------------------------------------------------------------------
    def request_target(self, text: str) -> bool:
        """Ask for the constraints of target ``text`` (``"H2O"``, ``"ring:6"``) for the swarm on
        screen: a search (or the policy) runs, and its best constraints are applied when it
        ends. False (and a message) if the target does not parse."""
        from ..design.targets import parse_target

        if is_bridge_request(text):
            return self.request_bridge()
        cfg = self.sim.config
        try:
            tgt = parse_target(text, cfg.symbols)
        except ValueError as exc:
            self.say(f"target: {_first_line(exc)}", WARN, 240)
            return False
        from ..design.targets import target_counts

        need, _, size = target_counts(tgt, cfg.n_species)
        have = np.array([sp.count for sp in cfg.species])
        missing = [cfg.species_names[k] for k in np.flatnonzero((need > 0) & (have == 0))]
        if missing:
            k = cfg.species_names.index(missing[0])
            self.say(f"{tgt.spec} needs {', '.join(missing)}: press {k + 1} and right-click to "
                     "add some" if k < 9 else f"{tgt.spec} needs {', '.join(missing)}", WARN, 240)
            return False
        if size > int(have.sum()):
            self.say(f"{tgt.spec} has {size} robots, more than the swarm's {int(have.sum())}",
                     WARN, 240)
            return False
        if self.job is not None:
            self.job.cancel()
        self.target = tgt
        self.bridge = None
        self.target_score = None
        self.job = DesignJob(tgt.spec, cfg, self.sim.constraints, options=self.search_options,
                             search_fn=self.search_fn, policy=self.policy,
                             background=self.background)
        self._job_seen = False
        self.job.start()
        self._score_due = True
        if not self.background:
            self._poll_job()
            self._times.clear()  # the frame rate is not the wait for the request
            self._fps_text = "-"
        return True

    def request_bridge(self) -> bool:
        """``bridge``: the designed bridge constraints for the anchors' distance on screen,
        applied now and again whenever a dragged anchor changes which designed distance is
        nearest (:mod:`.bridge_demand`). False (and a message) for a swarm without them."""
        try:
            demand = BridgeDemand(self.sim)
        except ValueError as exc:
            self.say(_first_line(exc), WARN, 240)
            return False
        if self.job is not None:
            self.job.cancel()
            self.job = None
        self.bridge = demand
        self._apply_bridge()
        return True

    def _apply_bridge(self) -> None:
        change = self.bridge.update(self.sim)
        if change is None:
            return
        near, orbitals, bound = change
        self.target = self.bridge.target
        if self.set_constraints(orbitals, bound):
            self.say(f"bridge: rules designed for {near:g} m applied "
                     f"(anchors {self.bridge.distance(self.sim):.2f} m apart)", GOOD, 180)
        self._score_due = True

    def _poll_job(self) -> None:
        job = self.job
        if job is None or self._job_seen or job.state == "running":
            return
        self._job_seen = True
        if job.method == "policy" and job.policy is not None:
            self.policy = job.policy  # keep the loaded model
        if job.state == "done":
            res = job.result()
            if res is not None and self.set_constraints(*res):
                self.say(f"{job.target}: constraints applied", GOOD, 180)
                self._score_due = True  # scored after this tick's steps
        elif job.state == "failed":
            self.say(f"{job.target}: {job.error}", WARN, 300)

    # ---- drawing ------------------------------------------------------------------------------
    def frame(self) -> np.ndarray:
        """Draw the frame into the reused buffer and return it ((H, W, 3) uint8; copy it to keep
        it). While recording, the frame is appended to the recording."""
        sim, st = self.sim, self.sim.state
        aw = self.arena_w
        band = f"step {st.step}  {self.speed} steps/frame" + (
            "  PAUSED" if self.paused else "") + ("  REC" if self._rec is not None else "")
        img = self._buf[:, :aw]
        L = self._arena.draw(img, st.positions, st.species, st.bonds, st.bond_counts,
                             st.bounded, line=band,
                             velocities=st.velocities if self.show_velocities else None)
        ids = sim.anchor_ids
        if ids.size:  # anchors: an orange ring and their index (move_anchor's k)
            rows, cols = L.rows_cols(st.positions[ids])
            rad = self._radius_px[st.species[ids]]
            draw_rings(img, rows, cols, rad + 1.0, 3.0, ANCHOR_COLOR)
            if ids.size <= 20:
                for k, (r, c, q) in enumerate(zip(rows, cols, rad, strict=True)):
                    r0, c0 = int(r - q - 18), int(c + q + 2)
                    if 0 <= r0 < img.shape[0] - 14 and 0 <= c0 < img.shape[1] - 24:
                        blit_text(img, f"A{k}", r0, c0, ANCHOR_TEXT)
        if self._drag is not None and self._drag.i < st.n:
            i = self._drag.i
            rows, cols = L.rows_cols(st.positions[i:i + 1])
            draw_rings(img, rows, cols, self._radius_px[st.species[i:i + 1]] + 2.5, 2.0,
                       DRAG_COLOR)
        if self.show_help:
            draw_help(img, help_rows())
        now = time.perf_counter()
        self._times.append(now)
        if self.frames % 15 == 0 and len(self._times) > 1:
            self._fps_text = f"{(len(self._times) - 1) / (now - self._times[0]):.0f}"
        self.panel.draw(self._buf[:, aw:], self.panel_lines())
        self.frames += 1
        self._drawn = True
        rec = self._rec
        if rec is not None and not rec.add(self._buf):
            why = "limit reached" if rec.full else _first_line(rec.error or "writer stopped")
            self.stop_recording()
            self.say(f"recording stopped ({why}): {rec.path.name}", WARN)
        return self._buf

    def help_lines(self) -> list[tuple[str, str]]:
        """The help overlay's table (as drawn)."""
        return help_rows()

    def _rules_lines(self) -> list[Line]:
        c = self.sim.config
        orb, bound = self.sim.constraints
        syms = c.symbols
        S = c.n_species
        out = [Line("    " + "".join(f"{s[:2]:>3}" for s in syms) + " | B", DIM)]
        for i in range(S):
            text = (f"{i + 1 if i < 9 else ' '} {syms[i][:2]:<2}"
                    + "".join(f"{int(v):>3}" for v in orb[i]) + f" |{int(bound[i]):>2}")
            fg = FG if c.species[i].count > 0 else DIM
            if i == self.selected:
                p = 4 + 3 * self.partner
                b0 = 4 + 3 * S + 2
                out.append(Line(text, fg, ROW_MARK, ((p + 1, p + 3, CELL_MARK),
                                                     (b0, b0 + 2, BOUND_MARK))))
            else:
                out.append(Line(text, fg))
        names = c.species_names
        out.append(Line(f"sel {names[self.selected][:9]} > {names[self.partner][:9]}", DIM))
        return out

    def _constraint_text(self, names, bound, orbitals) -> list[str]:
        c = self.sim.config
        syms = dict(zip(c.species_names, c.symbols, strict=True))
        out = []
        for a, n in enumerate(names):
            caps = " ".join(f"{syms[m][:2]}{int(orbitals[a][k])}" for k, m in enumerate(names))
            out.append(f" {syms[n][:2]}: B{int(bound[a])}  {caps}")
        return out

    def _target_lines(self) -> list[Line]:
        out = [Line("TARGET  (t to type)", HEAD)]
        if self.typing is not None:
            out.append(Line(f"> {self.typing}_", FG, ROW_MARK))
            out.append(Line("Enter asks, Esc cancels", DIM))
            return out
        job = self.job
        if self.target is None:
            out.append(Line("none: t, then H2O, ring:6", DIM))
            return out
        out.append(Line(self.target.spec[:_PANEL_CHARS]))
        if job is not None:
            names = job.names
            if job.state == "running":
                out.append(Line(f"{job.method} {job.done}/{job.budget}  {job.wall_time:.0f}s"))
                best = job.best
                if best is not None:
                    out.append(Line(f"best so far {best.graded:.2f}", DIM))
                    if names is not None:
                        out += [Line(t, DIM) for t in self._constraint_text(
                            names, best.bound, best.orbitals)]
            elif job.state == "done":
                res = job._result
                est = job.score
                head = f"{job.method} done {job.wall_time:.0f}s"
                if est is not None and not math.isnan(est[0]):
                    head += f"  est {est[0]:.2f}"
                out.append(Line(head, GOOD))
                out += [Line(t) for t in self._constraint_text(names, res.best_bound,
                                                               res.best_orbitals)]
            elif job.state == "failed":
                out += [Line(t, WARN) for t in _wrap(f"failed: {job.error}")]
            else:
                out.append(Line(job.state, DIM))
        sc = self.target_score
        if isinstance(sc, BridgeScore):
            out.append(Line("designed rules live", DIM))
            out.append(Line(f"now {'connected' if sc.connected else 'reach'} "
                            f"{sc.graded:.2f} chain {sc.chain}",
                            GOOD if sc.connected else HEAD))
        elif sc is not None:
            out.append(Line(f"now graded {sc.graded:.2f} exact {sc.exact:.2f}", HEAD))
        return out

    def panel_lines(self) -> list[Line]:
        """The side panel's lines for the current state."""
        sim, st, c = self.sim, self.sim.state, self.sim.config
        m = self.last_metrics
        lines = [Line("SWARM-CHEM PLAY", HEAD),
                 Line(f"{c.name[:16]}  seed {st.seed}"[:_PANEL_CHARS]),
                 Line(f"robots {st.n}  fps {self._fps_text}")]
        msg = self._message
        if msg is not None and msg[2] >= self.frames:
            lines += [Line(t, msg[1]) for t in _wrap(msg[0], limit=2)]
        else:
            lines.append(Line("? keys", DIM))
        lines += [Line(), Line("CENSUS", HEAD)]
        census = sim.census()
        items = sorted(census.items(), key=lambda kv: (-kv[1], kv[0]))
        for f, n in items[:5]:
            lines.append(Line(f"{f[:18]:<18}{n:>6}"))
        if len(items) > 5:
            rest = sum(n for _, n in items[5:])
            lines.append(Line(f"+{len(items) - 5} more{rest:>{_PANEL_CHARS - 12}}", DIM))
        if not items:
            lines.append(Line("no molecules yet", DIM))
        lines.append(Line(f"molecules {m.molecules}  remaining {m.remaining_bonds}"))
        lines.append(Line(f"velocity error {m.velocity_error:.3f}"))
        if "connected" in m.extra:
            conn = "yes" if m.extra["connected"] else "no"
            lines.append(Line(f"bridge {conn}  chain {m.extra.get('chain_length', 0)}",
                              GOOD if m.extra["connected"] else FG))
        lines += [Line(), Line("BOND RULES  (row > column)", HEAD)]
        lines += self._rules_lines()
        lines.append(Line())
        lines += self._target_lines()
        return lines

    # ---- the end ------------------------------------------------------------------------------
    def close(self, timeout: float | None = 60.0) -> None:
        """Finish: write a recording still open, wait for video writers, cancel a request."""
        if self._rec is not None:
            self.stop_recording()
        for rec in self._writers:
            rec.join(timeout)
        self._poll_writers()
        if self.job is not None and self.job.state == "running":
            self.job.cancel()

    def __enter__(self) -> App:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
