"""The ``swarm-chem play`` app: a live swarm driven by pygame events, drawn into numpy frames.

:class:`App` is the whole loop as a function of (state, events) -> (state, frame):
``handle(event)`` takes one pygame event (or a synthetic one: :mod:`.bindings` builds them),
``tick()`` advances the swarm (``speed`` steps unless paused; dragged robots are held at the
pointer before every step) and applies finished requests, ``frame()`` draws the frame buffer
(an (H, W, 3) uint8 array, reused from frame to frame) and feeds the recorder. Nothing here
opens a window: :func:`swarm_chem_env.play.run.run_window` shows the frames,
:func:`~swarm_chem_env.play.run.run_headless` runs a scripted session.

The app wires three parts: the model, :class:`~.session.Session` (the simulator, the
constraints, the requests, the recording; :attr:`App.session`), the commands,
:class:`~.commands.Commands` (one ``act_<action>`` per binding; ``App.act_<action>`` is the
same), and the side panel's lines, :func:`.panel.panel_lines`. The session's state reads (and
sets) through the app as before: ``app.sim``, ``app.speed``, ``app.paused``, ``app.target``, ...

Layout of a frame: the arena (``render_frame``'s picture of the swarm, anchors ringed in orange, the
dragged robot in blue, the help overlay over it when shown) on the left, the side panel (status,
census, metrics, the bond-rule matrix with the selection highlighted, the target) on the right.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

from ..render.font import blit_text
from ..render.raster import FrameLayout
from ..render.scene import Scene
from ..render.window import PYGAME_HINT
from ..simulator import Simulator
from .bindings import DISPATCH, help_rows, key_id, mouse_id
from .commands import Commands
from .draw import FG, ArenaRenderer, Line, Panel, draw_help, draw_rings
from .ondemand import SearchOptions
from .panel import PANEL_W, panel_lines
from .session import SPEEDS, Session

__all__ = ["App", "require_pygame", "SPEEDS"]

ANCHOR_COLOR = (255, 140, 0)
ANCHOR_TEXT = (200, 90, 0)
DRAG_COLOR = (30, 120, 255)
MIN_SIZE = (320, 240)


def require_pygame():
    """``import pygame`` (quietly), or ImportError with the install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:
        raise ImportError(f"swarm-chem play needs pygame, which could not be imported ({exc}); "
                          f"install it: {PYGAME_HINT}") from exc
    return pygame


def _forward(name: str, doc: str):
    """A property reading and setting ``self.session.<name>``."""

    def get(self):
        return getattr(self.session, name)

    def put(self, value):
        setattr(self.session, name, value)

    return property(get, put, doc=doc)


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
        self.session = Session(sim if sim is not None else Simulator(config, seed),
                               speed=speed, policy=policy, search_fn=search_fn,
                               search_options=search_options, background=background,
                               record_fps=record_fps, record_scale=record_scale)
        self.session.on_new_swarm = self._new_swarm
        #: the fixed drawing parameters of the swarm played (rebuilt when its config changes)
        self.scene = Scene.from_config(self.session.sim.config)
        self._arena = ArenaRenderer.from_scene(self.scene)
        self.commands = Commands(self)
        self.out_dir = Path(out_dir)
        self.running = True
        self.show_help = False
        self.show_velocities = False
        self.typing: str | None = None
        self.last_action: str | None = None
        self.panel = Panel()
        self._buf = np.zeros((1, 1, 3), np.uint8)
        self._drawn = False
        self.resize(size)

    # ---- the session's state, read and set through the app ----------------------------------
    sim = _forward("sim", "The :class:`~swarm_chem_env.simulator.Simulator` being played.")
    speed = _forward("speed", "Steps per frame.")
    paused = _forward("paused", "Whether ``tick`` steps the swarm.")
    policy = _forward("policy", "The PPO model (or its path) asked for constraints.")
    search_fn = _forward("search_fn", "The search the requests run (None: the design search).")
    search_options = _forward("search_options", "The requests' :class:`.SearchOptions`.")
    background = _forward("background", "Whether requests run in a thread.")
    target = _forward("target", "The target asked for (None: none).")
    target_score = _forward("target_score", "The swarm's score against the target.")
    bridge = _forward("bridge", "The bridge request (:class:`.BridgeDemand`), or None.")
    schedule = _forward("schedule", "The running schedule (:class:`.ScheduleDemand`), or None.")
    job = _forward("job", "The last target request (:class:`.DesignJob`), or None.")
    selected = _forward("selected", "The species the bond-rule keys edit (0-based).")
    partner = _forward("partner", "The partner species of the capacity keys (0-based).")
    ticks = _forward("ticks", "Ticks so far.")
    frames = _forward("frames", "Frames drawn so far.")
    last_metrics = _forward("last_metrics", "The metrics of the last step.")
    _message = _forward("_message", "``(text, colour, last frame)`` of the panel's message.")

    def __getattr__(self, name: str):
        if name.startswith("act_"):  # App.act_<action> is Commands.act_<action>
            commands = self.__dict__.get("commands")
            if commands is not None:
                return getattr(commands, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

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

    def _new_swarm(self) -> None:
        """The swarm was replaced by one of another config (a robot added or removed): its
        :class:`~swarm_chem_env.render.scene.Scene`, renderer and layout anew."""
        self.scene = Scene.from_config(self.sim.config)
        self._arena = ArenaRenderer.from_scene(self.scene)
        self._relayout()

    def _relayout(self) -> None:
        """The layout of the arena's part of the frame and the robots' radii in its pixels."""
        self._layout = self.scene.layout((self.arena_w, self.size[1]))
        self._radius_px = self.scene.radius_px(self._layout)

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
        self.session.say(text, colour, frames)

    @property
    def message(self) -> str | None:
        return self.session.message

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
            self.session.drag_to(self.screen_to_world(event.pos))
        elif t == pg.MOUSEBUTTONUP:
            if int(getattr(event, "button", 1)) == 1:
                self.session.drag_to(self.screen_to_world(event.pos), release=True)

    def _do(self, action: str, input_id: str, event) -> None:
        self.last_action = action
        getattr(self.commands, "act_" + action)(input_id, event)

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
            if len(u) == 1 and u.isprintable() and len(self.typing) < 200:
                self.typing += u

    # ---- the session's actions ----------------------------------------------------------------
    def tick(self) -> None:
        """One frame's worth of simulation: apply a finished request, then ``speed`` steps
        unless paused (the dragged robot held before each), then the target's score."""
        self.session.tick()

    def update(self, events=()) -> np.ndarray:
        """``handle`` every event, ``tick``, and return the new ``frame``."""
        for e in events:
            self.handle(e)
        self.tick()
        return self.frame()

    def set_constraints(self, constraints=None, *, orbitals=None, bound=None) -> bool:
        """Apply a :class:`~swarm_chem_env.Constraints` (or ``orbitals=``/``bound=`` arrays);
        False (and the reason on the panel) if the simulator refuses:
        :meth:`.Session.set_constraints`."""
        return self.session.set_constraints(constraints, orbitals=orbitals, bound=bound)

    def request_target(self, text: str) -> bool:
        """Ask for the constraints of target ``text``: :meth:`.Session.request_target`."""
        return self.session.request_target(text)

    def request_bridge(self) -> bool:
        """Ask for the designed bridge rules: :meth:`.Session.request_bridge`."""
        return self.session.request_bridge()

    def request_schedule(self, path) -> bool:
        """Start the learned schedule of ``path``: :meth:`.Session.request_schedule`."""
        return self.session.request_schedule(path)

    def save(self, stem) -> tuple[Path, Path]:
        """Write ``<stem>.yaml`` and ``<stem>.npz``: :meth:`.Session.save`."""
        return self.session.save(stem)

    @property
    def recording(self) -> bool:
        return self.session.recording.rec is not None

    def stop_recording(self) -> Path | None:
        """End the recording: :meth:`.Recordings.stop_recording`."""
        return self.session.recording.stop_recording()

    # ---- drawing ------------------------------------------------------------------------------
    def frame(self) -> np.ndarray:
        """Draw the frame into the reused buffer and return it ((H, W, 3) uint8; copy it to keep
        it). While recording, the frame is appended to the recording."""
        s = self.session
        img = self._buf[:, :self.arena_w]
        L = self._draw_arena(img)
        self._draw_marks(img, L)
        if self.show_help:
            draw_help(img, help_rows())
        s.fps.frame(time.perf_counter(), s.frames)
        self.panel.draw(self._buf[:, self.arena_w:], self.panel_lines())
        s.frames += 1
        self._drawn = True
        s.recording.record(self._buf)
        return self._buf

    def last_frame(self) -> np.ndarray:
        """The frame last drawn (drawn now if none has been since the last resize)."""
        return self._buf if self._drawn else self.frame()

    def _draw_arena(self, img: np.ndarray) -> FrameLayout:
        s = self.session
        st = s.sim.state
        band = f"step {st.step}  {s.speed} steps/frame" + (
            "  PAUSED" if s.paused else "") + ("  REC" if self.recording else "")
        return self._arena.draw(img, st.positions, st.species, st.bonds, st.bond_counts,
                                st.bounded, line=band,
                                velocities=st.velocities if self.show_velocities else None)

    def _draw_marks(self, img: np.ndarray, L: FrameLayout) -> None:
        """Anchors (an orange ring and their index: ``move_anchor``'s k) and the dragged robot
        (a blue ring)."""
        st = self.sim.state
        ids = self.sim.anchor_ids
        if ids.size:
            rows, cols = L.rows_cols(st.positions[ids])
            rad = self._radius_px[st.species[ids]]
            draw_rings(img, rows, cols, rad + 1.0, 3.0, ANCHOR_COLOR)
            if ids.size <= 20:
                for k, (r, c, q) in enumerate(zip(rows, cols, rad, strict=True)):
                    r0, c0 = int(r - q - 18), int(c + q + 2)
                    if 0 <= r0 < img.shape[0] - 14 and 0 <= c0 < img.shape[1] - 24:
                        blit_text(img, f"A{k}", r0, c0, ANCHOR_TEXT)
        i = self.session.dragged
        if i is not None:
            rows, cols = L.rows_cols(st.positions[i:i + 1])
            draw_rings(img, rows, cols, self._radius_px[st.species[i:i + 1]] + 2.5, 2.0,
                       DRAG_COLOR)

    def help_lines(self) -> list[tuple[str, str]]:
        """The help overlay's table (as drawn)."""
        return help_rows()

    def panel_lines(self) -> list[Line]:
        """The side panel's lines for the current state."""
        return panel_lines(self.session, self.session.fps.text, self.typing)

    # ---- the end ------------------------------------------------------------------------------
    def close(self, timeout: float | None = 60.0) -> None:
        """Finish: write a recording still open, wait for video writers, cancel a request."""
        self.session.close(timeout)

    def __enter__(self) -> App:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
