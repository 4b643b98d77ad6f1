"""The input bindings of ``swarm-chem play``: one table that the handler dispatches on and the
help overlay is drawn from.

An input is named by an *input id*: a key id (``"space"``, ``"+"``, ``"u"``, ``"shift+2"``,
``"up"``) or a mouse id (``"mouse1"``, ``"shift+mouse1"``, ``"mouse3"``). :func:`key_id` and
:func:`mouse_id` name a pygame event; :data:`DISPATCH` maps an id to its :class:`Binding`; the
app calls ``App.act_<binding.action>(input_id)``. :func:`help_rows` is the table the ``?``
overlay shows, built from :data:`BINDINGS`, so the two cannot disagree.

:func:`key_event`, :func:`text_events` and :func:`mouse_event` build synthetic pygame events from
input ids (for tests and the ``--events`` scripts of headless runs).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["BINDINGS", "Binding", "DISPATCH", "help_rows", "key_event", "key_id", "keys_text",
           "mouse_event", "mouse_id", "text_events"]

_DIGITS = tuple("123456789")


@dataclass(frozen=True)
class Binding:
    """Inputs ``keys`` (input ids) run ``App.act_<action>``; ``help`` is the overlay's text."""

    keys: tuple[str, ...]
    action: str
    help: str


#: every key and mouse binding, in the order the help overlay lists them
BINDINGS: tuple[Binding, ...] = (
    Binding(("space",), "pause", "pause / resume"),
    Binding((".",), "single_step", "pause and advance one step"),
    Binding(("+", "="), "faster", "more steps per frame"),
    Binding(("-",), "slower", "fewer steps per frame"),
    Binding(("r",), "reset", "reset with a new seed"),
    Binding(_DIGITS, "select_species", "select species 1-9"),
    Binding(tuple(f"shift+{d}" for d in _DIGITS), "select_partner", "pick the partner species"),
    Binding(("right",), "next_partner", "next partner species"),
    Binding(("left",), "previous_partner", "previous partner species"),
    Binding(("up", "]"), "bound_up", "raise the selected bound"),
    Binding(("down", "["), "bound_down", "lower the selected bound"),
    Binding(("u",), "capacity_up", "raise capacity to the partner"),
    Binding(("d",), "capacity_down", "lower capacity to the partner"),
    Binding(("c",), "restore", "restore the config's rules"),
    Binding(("v",), "velocities", "show / hide velocities"),
    Binding(("s",), "save", "save config .yaml + state .npz"),
    Binding(("p",), "screenshot", "screenshot .png"),
    Binding(("g",), "record", "start / stop recording .gif"),
    Binding(("t",), "type_target", "type a target (H2O, ring:6), bridge or schedule FILE"),
    Binding(("?", "h", "f1"), "help", "show / hide this help"),
    Binding(("escape",), "escape", "close help / stop typing"),
    Binding(("q",), "quit", "quit"),
    Binding(("mouse1",), "grab", "drag a robot or an anchor"),
    Binding(("mouse3",), "add", "add a robot of the species"),
    Binding(("shift+mouse1",), "remove", "remove the robot there"),
)


def _dispatch() -> dict[str, Binding]:
    out: dict[str, Binding] = {}
    for b in BINDINGS:
        for k in b.keys:
            if k in out:
                raise AssertionError(f"input {k!r} is bound twice ({out[k].action}, {b.action})")
            out[k] = b
    return out


#: input id -> binding: what the handler dispatches on
DISPATCH: dict[str, Binding] = _dispatch()


def keys_text(keys: tuple[str, ...]) -> str:
    """How the help overlay writes a binding's inputs: ``"1-9"``, ``"up / ]"``."""
    if keys == _DIGITS:
        return "1-9"
    if keys == tuple(f"shift+{d}" for d in _DIGITS):
        return "shift+1-9"
    names = {"mouse1": "drag", "mouse3": "right click", "shift+mouse1": "shift+click"}
    return " / ".join(names.get(k, k) for k in keys)


def help_rows() -> list[tuple[str, str]]:
    """``[(inputs, what they do)]`` in :data:`BINDINGS` order: the help overlay's table."""
    return [(keys_text(b.keys), b.help) for b in BINDINGS]


# ---- naming pygame events ----------------------------------------------------------------


def _special(pg) -> dict[int, str]:
    return {pg.K_SPACE: "space", pg.K_RETURN: "enter", pg.K_KP_ENTER: "enter",
            pg.K_ESCAPE: "escape", pg.K_BACKSPACE: "backspace", pg.K_UP: "up",
            pg.K_DOWN: "down", pg.K_LEFT: "left", pg.K_RIGHT: "right", pg.K_TAB: "tab",
            pg.K_KP_PLUS: "+", pg.K_KP_MINUS: "-", pg.K_KP_PERIOD: ".", pg.K_F1: "f1"}


def key_id(event, pg) -> str | None:
    """The key id of a pygame ``KEYDOWN`` event (None for a key with no id: shift alone)."""
    key = int(getattr(event, "key", 0))
    mod = int(getattr(event, "mod", 0))
    name = _special(pg).get(key)
    if name is not None:
        return name
    if pg.K_1 <= key <= pg.K_9:
        return ("shift+" if mod & pg.KMOD_SHIFT else "") + chr(key)
    if pg.K_KP1 <= key <= pg.K_KP9:
        return str(key - pg.K_KP1 + 1)
    u = getattr(event, "unicode", "") or ""
    if len(u) == 1 and u.isprintable() and u != " ":
        return u.lower()
    if 32 < key < 127:
        return chr(key).lower()
    return None


def mouse_id(event, pg, mods: int = 0) -> str:
    """The mouse id of a ``MOUSEBUTTONDOWN`` event; shift comes from ``event.mod`` if the event
    has one (synthetic events), else from ``mods`` (``pygame.key.get_mods()``)."""
    mod = int(getattr(event, "mod", mods))
    return ("shift+" if mod & pg.KMOD_SHIFT else "") + f"mouse{int(event.button)}"


# ---- building synthetic events ----------------------------------------------------------


def key_event(pg, kid: str):
    """A ``KEYDOWN`` event whose :func:`key_id` is ``kid`` (``"space"``, ``"shift+2"``, ``"?"``)."""
    mod = 0
    k = kid
    if k.startswith("shift+") and len(k) > 6:
        mod, k = pg.KMOD_SHIFT, k[6:]
    by_name = {v: c for c, v in _special(pg).items() if v not in ("+", "-", ".")}
    by_name["enter"] = pg.K_RETURN
    if k in by_name:
        code, uni = by_name[k], {"space": " ", "enter": "\r", "escape": "\x1b",
                                 "backspace": "\b", "tab": "\t"}.get(k, "")
    elif len(k) == 1:
        code, uni = ord(k.lower()), ("" if mod else k)
    else:
        raise ValueError(f"key {kid!r}: expected one character, shift+<digit> or one of "
                         f"{sorted(by_name)}")
    return pg.event.Event(pg.KEYDOWN, key=code, mod=mod, unicode=uni, scancode=0)


def text_events(pg, text: str) -> list:
    """``KEYDOWN`` events typing ``text`` (case kept in ``unicode``)."""
    return [pg.event.Event(pg.KEYDOWN, key=ord(c.lower()) if ord(c) < 128 else 0, mod=0,
                           unicode=c, scancode=0) for c in text]


def mouse_event(pg, kind: str, pos, button: int = 1, shift: bool = False):
    """A synthetic mouse event: ``kind`` is ``"down"``, ``"up"`` or ``"motion"``; ``pos`` is
    (x, y) window pixels."""
    pos = (int(pos[0]), int(pos[1]))
    mod = pg.KMOD_SHIFT if shift else 0
    if kind == "down":
        return pg.event.Event(pg.MOUSEBUTTONDOWN, pos=pos, button=int(button), mod=mod)
    if kind == "up":
        return pg.event.Event(pg.MOUSEBUTTONUP, pos=pos, button=int(button), mod=mod)
    if kind == "motion":
        return pg.event.Event(pg.MOUSEMOTION, pos=pos, rel=(0, 0), buttons=(1, 0, 0), mod=mod)
    raise ValueError(f"mouse event kind: expected down, up or motion, found {kind!r}")
