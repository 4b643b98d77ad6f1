"""The play window's commands: one ``act_<action>(input_id, event)`` per binding.

:data:`.bindings.DISPATCH` names the action of an input id; the window
(:class:`~swarm_chem_env.play.app.App`) calls ``Commands.act_<action>(input_id, event)`` (and
``App.act_<action>`` is the same method). The commands change the :class:`~.session.Session`
(the swarm, its rules, the requests, the recording) or the window's own switches (help,
velocities, typing, quit); mouse commands ask the window which robot or world point is under the
pointer.
"""

from __future__ import annotations

from pathlib import Path

from .draw import GOOD, WARN, write_png
from .edit import add_robot, remove_robot
from .session import first_line

__all__ = ["Commands"]


class Commands:
    """The handlers of :data:`.bindings.BINDINGS` for the window ``app`` (an
    :class:`~swarm_chem_env.play.app.App`: its ``session``, ``out_dir``, switches and
    geometry)."""

    def __init__(self, app):
        self.app = app

    @property
    def session(self):
        return self.app.session

    # ---- running ------------------------------------------------------------------------------
    def act_pause(self, kid, event) -> None:
        self.session.paused = not self.session.paused

    def act_single_step(self, kid, event) -> None:
        self.session.single_step()

    def act_faster(self, kid, event) -> None:
        self.session.faster()

    def act_slower(self, kid, event) -> None:
        self.session.slower()

    def act_reset(self, kid, event) -> None:
        self.session.reset()

    # ---- the bond rules -----------------------------------------------------------------------
    def act_select_species(self, kid, event) -> None:
        k = self.session.species_key(kid)
        if k is not None:
            self.session.selected = k

    def act_select_partner(self, kid, event) -> None:
        k = self.session.species_key(kid)
        if k is not None:
            self.session.partner = k

    def act_next_partner(self, kid, event) -> None:
        s = self.session
        s.partner = (s.partner + 1) % s.sim.config.n_species

    def act_previous_partner(self, kid, event) -> None:
        s = self.session
        s.partner = (s.partner - 1) % s.sim.config.n_species

    def act_bound_up(self, kid, event) -> None:
        self.session.bump_bound(+1)

    def act_bound_down(self, kid, event) -> None:
        self.session.bump_bound(-1)

    def act_capacity_up(self, kid, event) -> None:
        self.session.bump_capacity(+1)

    def act_capacity_down(self, kid, event) -> None:
        self.session.bump_capacity(-1)

    def act_restore(self, kid, event) -> None:
        self.session.restore()

    # ---- files --------------------------------------------------------------------------------
    def path(self, event, suffix: str) -> Path:
        """Where a file command writes: the event's ``path`` (``suffix`` added when it has
        none), else ``<out_dir>/play-<step><suffix>``; its folder made."""
        given = getattr(event, "path", None)
        p = (Path(given) if given
             else self.app.out_dir / f"play-{self.session.sim.state.step:06d}{suffix}")
        if p.suffix == "":
            p = p.with_suffix(suffix)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def act_save(self, kid, event) -> None:
        self.session.save(self.path(event, ".yaml").with_suffix(""))

    def act_screenshot(self, kid, event) -> None:
        path = self.path(event, ".png")
        write_png(self.app.last_frame(), path)
        self.session.say(f"wrote {path.name}", GOOD)

    def act_record(self, kid, event) -> None:
        r = self.session.recording
        if r.rec is None:
            r.start_recording(self.path(event, ".gif"))
        else:
            r.stop_recording()

    # ---- the window's switches ----------------------------------------------------------------
    def act_velocities(self, kid, event) -> None:
        self.app.show_velocities = not self.app.show_velocities

    def act_type_target(self, kid, event) -> None:
        self.app.typing = ""
        self.app.show_help = False

    def act_help(self, kid, event) -> None:
        self.app.show_help = not self.app.show_help

    def act_escape(self, kid, event) -> None:
        self.app.show_help = False

    def act_quit(self, kid, event) -> None:
        self.app.running = False

    # ---- the mouse ----------------------------------------------------------------------------
    def act_grab(self, kid, event) -> None:
        i = self.app.robot_at(event.pos)
        if i is None:
            return
        self.session.grab(i, self.app.screen_to_world(event.pos))

    def act_add(self, kid, event) -> None:
        s = self.session
        xy = s.clamp(self.app.screen_to_world(event.pos))
        try:
            state, cfg = add_robot(s.sim.state, s.sim.config, s.selected, xy)
        except ValueError as exc:
            s.say(f"cannot add: {first_line(exc)}", WARN)
            return
        s.replace_swarm(state, cfg)

    def act_remove(self, kid, event) -> None:
        s = self.session
        i = self.app.robot_at(event.pos)
        if i is None:
            return
        try:
            state, cfg = remove_robot(s.sim.state, s.sim.config, i)
        except ValueError as exc:
            s.say(f"cannot remove: {first_line(exc)}", WARN)
            return
        s.replace_swarm(state, cfg)
