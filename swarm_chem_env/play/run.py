"""Running an :class:`~swarm_chem_env.play.app.App`: in a pygame window, or headless from a script.

Event scripts (``--events script.json``) are a JSON list of objects, each with the ``frame``
(0-based) it happens at, before that frame's tick:

=========================================================  ====================================
event                                                      effect
=========================================================  ====================================
``{"type": "key", "key": "space"}``                        one key (a key id of
                                                           :mod:`.bindings`: ``"+"``,
                                                           ``"shift+2"``, ``"up"``, ``"?"``);
                                                           ``"path"`` names the file of
                                                           ``s``/``p``/``g``
``{"type": "text", "text": "H2O"}``                        typed characters (after ``t``)
``{"type": "target", "text": "H2O"}``                      ``t``, the text, Enter
``{"type": "drag", "robot": 5, "to": [x, y], "hold": 10}``  press on robot 5 (or ``"anchor": k``),
                                                           move to (x, y) metres, release after
                                                           ``hold`` frames (default 1)
``{"type": "click", "at": [x, y], "button": 3}``           a click at (x, y) metres (button 1
                                                           or 3; ``"shift": true``)
``{"type": "resize", "size": [w, h]}``                     the window resized
=========================================================  ====================================
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from .bindings import key_event, mouse_event, text_events
from .draw import write_png

__all__ = ["ScriptError", "load_events", "run_headless", "run_window", "script_actions"]

EventFn = Callable[[object], list]


class ScriptError(ValueError):
    """An event script that cannot be run; the message names the event and the fix."""


def load_events(path: str | Path) -> list[dict]:
    """The events of a script file (a JSON list of objects)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScriptError(f"--events {p}: cannot be read ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise ScriptError(f"--events {p}: not JSON ({exc})") from None
    if not isinstance(data, list) or not all(isinstance(e, dict) for e in data):
        raise ScriptError(f"--events {p}: expected a JSON list of event objects, like "
                          '[{"frame": 3, "type": "key", "key": "space"}]')
    return data


def _xy(e: dict, key: str, where: str) -> tuple[float, float]:
    v = e.get(key)
    if not (isinstance(v, (list, tuple)) and len(v) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)):
        raise ScriptError(f"{where}: expected {key!r}: [x, y] in metres, found {v!r}")
    return float(v[0]), float(v[1])


def _frame(e: dict, where: str) -> int:
    f = e.get("frame", 0)
    if isinstance(f, bool) or not isinstance(f, int) or f < 0:
        raise ScriptError(f"{where}: expected 'frame': an integer >= 0, found {f!r}")
    return f


def _key(e: dict, f: int, where: str) -> list[tuple[int, EventFn]]:
    k = e.get("key")
    if not isinstance(k, str) or not k:
        raise ScriptError(f"{where}: expected 'key': a key id like 'space' or '+'")
    path = e.get("path")

    def fn(app, k=k, path=path, where=where):
        try:
            ev = key_event(app.pg, k)
        except ValueError as exc:
            raise ScriptError(f"{where}: {exc}") from None
        if path is not None:
            ev.path = str(path)
        return [ev]

    return [(f, fn)]


def _text(e: dict, f: int, where: str) -> list[tuple[int, EventFn]]:
    text = e.get("text")
    if not isinstance(text, str):
        raise ScriptError(f"{where}: expected 'text': a string")
    submit = e.get("type") == "target"

    def fn(app, text=text, submit=submit):
        evs = text_events(app.pg, text)
        if submit:
            evs = [key_event(app.pg, "t"), *evs, key_event(app.pg, "enter")]
        return evs

    return [(f, fn)]


def _drag(e: dict, f: int, where: str) -> list[tuple[int, EventFn]]:
    to = _xy(e, "to", where)
    hold = e.get("hold", 1)
    if isinstance(hold, bool) or not isinstance(hold, int) or hold < 0:
        raise ScriptError(f"{where}: expected 'hold': frames >= 0")
    if ("robot" in e) == ("anchor" in e):
        raise ScriptError(f"{where}: expected one of 'robot': id or 'anchor': index")
    who = ("robot", e["robot"]) if "robot" in e else ("anchor", e["anchor"])
    if isinstance(who[1], bool) or not isinstance(who[1], int):
        raise ScriptError(f"{where}: expected {who[0]!r}: an integer")

    def down(app, who=who, to=to, where=where):
        sim = app.sim
        i = who[1] if who[0] == "robot" else (
            int(sim.anchor_ids[who[1]]) if 0 <= who[1] < sim.anchor_ids.size else -1)
        if not 0 <= i < sim.n:
            raise ScriptError(f"{where}: no such {who[0]} {who[1]}")
        start = app.world_to_screen(sim.state.positions[i])
        pos = app.world_to_screen(to)
        return [mouse_event(app.pg, "down", start, 1),
                mouse_event(app.pg, "motion", pos)]

    def up(app, to=to):
        return [mouse_event(app.pg, "up", app.world_to_screen(to), 1)]

    return [(f, down), (f + hold, up)]


def _click(e: dict, f: int, where: str) -> list[tuple[int, EventFn]]:
    at = _xy(e, "at", where)
    button = e.get("button", 1)
    if button not in (1, 3):
        raise ScriptError(f"{where}: expected 'button': 1 or 3, found {button!r}")
    shift = bool(e.get("shift", False))

    def fn(app, at=at, button=button, shift=shift):
        pos = app.world_to_screen(at)
        return [mouse_event(app.pg, "down", pos, button, shift),
                mouse_event(app.pg, "up", pos, button, shift)]

    return [(f, fn)]


def _resize(e: dict, f: int, where: str) -> list[tuple[int, EventFn]]:
    size = e.get("size")
    if not (isinstance(size, (list, tuple)) and len(size) == 2
            and all(isinstance(s, int) and s > 0 for s in size)):
        raise ScriptError(f"{where}: expected 'size': [width, height] pixels")

    def fn(app, size=tuple(size)):
        return [app.pg.event.Event(app.pg.VIDEORESIZE, size=size, w=size[0], h=size[1])]

    return [(f, fn)]


#: event type -> the builder of its ``[(frame, fn)]`` (checking the event first)
_BUILDERS = {"key": _key, "text": _text, "target": _text, "drag": _drag, "click": _click,
             "resize": _resize}


def script_actions(events: Iterable[dict]) -> list[tuple[int, EventFn]]:
    """``[(frame, fn)]``: ``fn(app)`` returns the pygame events to handle at that frame (built
    then, so a drag starts wherever its robot is by that time). Checked before anything runs."""
    out: list[tuple[int, EventFn]] = []
    for n, e in enumerate(events):
        where = f"event {n} ({json.dumps(e)[:60]})"
        f = _frame(e, where)
        kind = e.get("type")
        build = _BUILDERS.get(kind) if isinstance(kind, str) else None
        if build is None:
            raise ScriptError(f"{where}: unknown type {kind!r}; expected key, text, target, "
                              "drag, click or resize")
        out += build(e, f, where)
    return sorted(out, key=lambda t: t[0])


def run_headless(app, frames: int, events: Iterable[dict] = (), screenshot=None) -> np.ndarray:
    """Run ``frames`` frames of ``app`` with no window, the scripted ``events`` handled at their
    frames; write the last frame to ``screenshot`` (PNG) if given; return it (a copy)."""
    actions = script_actions(events)
    k = 0
    img = None
    for f in range(int(frames)):
        while k < len(actions) and actions[k][0] <= f:
            for ev in actions[k][1](app):
                app.handle(ev)
            k += 1
        if not app.running:
            break
        app.tick()
        img = app.frame()
    if img is None:
        img = app.frame()
    img = img.copy()
    app.close()
    if screenshot is not None:
        Path(screenshot).parent.mkdir(parents=True, exist_ok=True)
        write_png(img, screenshot)
    return img


def run_window(app, max_fps: float = 60.0, title: str = "swarm-chem play") -> None:
    """Show ``app`` in a resizable pygame window until it quits (``q``, or the window closed)."""
    pg = app.pg
    pg.display.init()
    try:
        screen = pg.display.set_mode(app.size, pg.RESIZABLE)
        pg.display.set_caption(title)
        pg.key.set_repeat(400, 60)  # held keys (+, u, arrows) repeat
        clock = pg.time.Clock()
        while app.running:
            for ev in pg.event.get():
                app.handle(ev)
            if not app.running:
                break
            app.tick()
            frame = app.frame()
            if screen.get_size() != app.size:
                screen = pg.display.set_mode(app.size, pg.RESIZABLE)
            screen.blit(pg.image.frombuffer(frame, app.size, "RGB"), (0, 0))
            pg.display.flip()
            if max_fps:
                clock.tick(max_fps)
    finally:
        app.close()
        pg.display.quit()
