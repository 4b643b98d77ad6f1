"""The model of the ``swarm-chem play`` window: everything but the pixels.

:class:`Session` holds the simulator and the constraints in force, the speed and pause, the
dragged robot (held at the pointer before every step), the species selection the bond-rule keys
edit, a request for a target (a :class:`~.ondemand.DesignJob`), a bridge
(:class:`~.bridge_demand.BridgeDemand`) or a learned schedule
(:class:`~.schedule_demand.ScheduleDemand`) and the target's score, the recording and its writers
(:class:`Recordings`), and the message the panel shows. Nothing here draws or touches pygame:
the window (:class:`~swarm_chem_env.play.app.App`) turns pixels into world points before it
calls in, and draws the session after.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..configs import ConfigError
from ..physics.constraints import Constraints
from ..simulator import Simulator
from .bridge_demand import BridgeDemand, is_bridge_request
from .draw import FG, GOOD, WARN
from .ondemand import DesignJob, SearchOptions, swarm_misfit
from .record import Recorder
from .schedule_demand import ScheduleDemand, schedule_request

__all__ = ["FpsMeter", "SPEEDS", "Session", "first_line"]

#: the steps-per-frame settings ``+`` and ``-`` move through
SPEEDS = (1, 2, 3, 5, 10, 20, 30, 50, 100, 200)


def first_line(exc: BaseException | str, width: int = 200) -> str:
    """The first line of an error's message (its type's name when it has none), cut to
    ``width`` characters."""
    s = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return s[:width]


class FpsMeter:
    """The frame rate the panel shows, over the last 30 frames, updated every 15th frame."""

    def __init__(self):
        self.times: deque[float] = deque(maxlen=30)
        self.text = "-"

    def clear(self) -> None:
        """Forget the frame times (a wait that is not drawing: a request, a video writer)."""
        self.times.clear()

    def frame(self, now: float, frames: int) -> None:
        """A frame drawn at ``now`` (seconds), the ``frames``-th."""
        t = self.times
        t.append(now)
        if frames % 15 == 0 and len(t) > 1:
            self.text = f"{(len(t) - 1) / (now - t[0]):.0f}"


class Recordings:
    """The play window's recording: the one running (:attr:`rec`) and the ended ones whose
    writer threads still run (:attr:`writers`); ``say(text, colour)`` reports on them."""

    def __init__(self, say: Callable, fps: FpsMeter, *, record_fps: float = 25.0,
                 record_scale: int = 2, background: bool = True):
        self.say = say
        self.fps = fps
        self.record_fps = float(record_fps)
        self.record_scale = max(1, int(record_scale))
        self.background = bool(background)
        self.rec: Recorder | None = None
        self.writers: list[Recorder] = []

    def start_recording(self, path: Path) -> bool:
        """Record the frames to ``path`` (``.gif``, every ``record_scale``-th pixel, or ``.mp4``,
        full size); False (and a message) for another suffix."""
        if path.suffix.lower() not in (".gif", ".mp4"):
            self.say(f"record: {path.name}: expected .gif or .mp4", WARN)
            return False
        scale = self.record_scale if path.suffix.lower() == ".gif" else 1
        self.rec = Recorder(path, self.record_fps, scale)
        self.say(f"recording {path.name} (g stops)", GOOD)
        return True

    def stop_recording(self) -> Path | None:
        """End the recording; its file is complete at once (``background=False``) or once its
        writer thread ends (the panel says so)."""
        rec, self.rec = self.rec, None
        if rec is None:
            return None
        rec.finish(wait=not self.background)
        self.writers.append(rec)
        if self.background:
            self.say(f"writing {rec.path.name} ...")
        else:
            self.fps.clear()  # the frame rate is not the wait for the writer
        self.poll_writers()
        return rec.path

    def record(self, frame: np.ndarray) -> None:
        """Append a drawn frame to the recording (if one runs); stop it when it cannot take
        more."""
        rec = self.rec
        if rec is not None and not rec.add(frame):
            why = "limit reached" if rec.full else first_line(rec.error or "writer stopped")
            self.stop_recording()
            self.say(f"recording stopped ({why}): {rec.path.name}", WARN)

    def poll_writers(self) -> None:
        """Report the video writers that finished."""
        for rec in [r for r in self.writers if r.done]:
            self.writers.remove(rec)
            if rec.count == 0:
                self.say("recording stopped: no frames", WARN)
            elif rec.error is not None:
                self.say(f"recording: {first_line(rec.error)}", WARN)
            else:
                self.say(f"wrote {rec.path.name} ({rec.count} frames)", GOOD)


class Session:
    """A swarm being played: the simulator, the edits and requests on it, the recording.

    Parameters
    ----------
    sim : the simulator to play.
    speed : steps per frame.
    policy, search_fn, search_options, background : as :class:`~swarm_chem_env.play.app.App`'s.
    record_fps, record_scale : the recorded video's frame rate and GIF downscale factor.
    """

    def __init__(self, sim: Simulator, *, speed: int = 10, policy=None, search_fn=None,
                 search_options: SearchOptions | None = None, background: bool = True,
                 record_fps: float = 25.0, record_scale: int = 2):
        self.sim = sim
        if int(speed) < 1:
            raise ValueError(f"speed: expected steps per frame >= 1, found {speed!r}")
        self.speed = int(speed)
        self.policy = policy
        self.search_fn = search_fn
        self.search_options = search_options or SearchOptions()
        self.background = bool(background)
        self.paused = False
        self.target = None
        self.target_score = None
        self.bridge: BridgeDemand | None = None
        self.schedule: ScheduleDemand | None = None
        self._note: str | None = None  # a stopped schedule, said with the next message
        self.score_due = False
        self.job: DesignJob | None = None
        self._job_seen = True
        self.frames = 0  # frames drawn: the clock messages expire by
        self.ticks = 0
        counts = [s.count for s in sim.config.species]
        self.selected = next((k for k, c in enumerate(counts) if c > 0), 0)
        self.partner = self.selected
        self._message: tuple[str, tuple, int] | None = None
        self.drag: SimpleNamespace | None = None
        self._rng = np.random.default_rng([int(sim.state.seed), 7919])
        self.fps = FpsMeter()
        self.recording = Recordings(self.say, self.fps, record_fps=record_fps,
                                    record_scale=record_scale, background=self.background)
        self.last_metrics = sim.metrics()
        #: called after the swarm is replaced by one with another config (the window re-lays out)
        self.on_new_swarm: Callable[[], None] | None = None

    # ---- messages -----------------------------------------------------------------------------
    def say(self, text: str, colour=FG, frames: int = 120) -> None:
        """Show ``text`` on the panel for ``frames`` frames (after the note of a schedule
        stopped by the same request)."""
        note, self._note = self._note, None
        if note is not None and text != note:
            text = f"{note}; {text}"
        self._message = (str(text), tuple(colour), self.frames + int(frames))

    @property
    def message(self) -> str | None:
        """The message on the panel now (None when none is, or it expired)."""
        m = self._message
        return None if m is None or m[2] < self.frames else m[0]

    @property
    def message_line(self) -> tuple[str, tuple] | None:
        """``(text, colour)`` of the message on the panel now, or None."""
        m = self._message
        return None if m is None or m[2] < self.frames else (m[0], m[1])

    # ---- dragging -----------------------------------------------------------------------------
    def clamp(self, xy) -> np.ndarray:
        """``xy`` (metres) clipped into the world."""
        hw = self.sim.config.world.half_width
        return np.clip(np.asarray(xy, np.float64), -hw, hw)

    def grab(self, i: int, xy) -> None:
        """Start dragging robot ``i`` (an anchor too) to world point ``xy``."""
        self.drag = SimpleNamespace(i=i, xy=self.clamp(xy))
        self.hold()

    def drag_to(self, xy, release: bool = False) -> None:
        """Move the dragged robot (if any) to ``xy``; ``release`` lets it go there."""
        if self.drag is None:
            return
        self.drag.xy = self.clamp(xy)
        self.hold()
        if release:
            self.drag = None

    @property
    def dragged(self) -> int | None:
        """The robot being dragged, or None."""
        d = self.drag
        return d.i if d is not None and d.i < self.sim.state.n else None

    def hold(self) -> None:
        """Put the dragged robot at the pointer, at rest. (The simulator caches sensing only for
        ``sense()``/``observations()`` callers, which the app is not, so writing the state
        arrays between steps is safe; anchors go through ``move_anchor``.)"""
        d = self.drag
        if d is None:
            return
        sim = self.sim
        if d.i >= sim.n:
            self.drag = None
            return
        if sim.state.anchor[d.i]:
            sim.move_anchor(int(np.searchsorted(sim.anchor_ids, d.i)), d.xy)
        else:
            sim.state.positions[d.i] = d.xy
            sim.state.velocities[d.i] = 0.0

    # ---- stepping -----------------------------------------------------------------------------
    def step(self) -> None:
        """One simulation step, the dragged robot held first; then the next phase of a running
        schedule if its iteration is reached."""
        self.hold()
        self.last_metrics = self.sim.step()
        if self.schedule is not None:
            self.apply_schedule()

    def single_step(self) -> None:
        """Pause and advance one step."""
        self.paused = True
        self.step()
        self.hold()

    def faster(self) -> None:
        self.speed = next((s for s in SPEEDS if s > self.speed), self.speed)

    def slower(self) -> None:
        self.speed = next((s for s in reversed(SPEEDS) if s < self.speed), self.speed)

    def tick(self) -> None:
        """One frame's worth of simulation: apply a finished request, then ``speed`` steps
        unless paused (the dragged robot held before each), then the target's score."""
        self._note = None
        self.poll_job()
        if self.recording.writers:
            self.recording.poll_writers()
        if not self.paused:
            for _ in range(self.speed):
                self.step()
        self.hold()
        self.ticks += 1
        if self.bridge is not None and self.ticks % 10 == 0:
            self.apply_bridge()
        if self.target is not None and (self.ticks % 10 == 0 or self.score_due):
            self.update_score()

    def update_score(self) -> None:
        """Score the swarm against the target now."""
        from ..design.targets import score
        from .bridge_demand import bridge_score

        self.score_due = False
        st = self.sim.state
        if self.target.scored_on == "run":  # a bridge request or schedule
            self.target_score = bridge_score(self.sim)
            return
        try:
            self.target_score = score(self.target, st.species, st.bonds, st.bond_counts,
                                      st.bounded, self.sim.config.symbols)
        except ValueError as exc:
            self.say(f"score: {first_line(exc)}", WARN)
            self.target = None

    # ---- the swarm ----------------------------------------------------------------------------
    def replace_swarm(self, state, config) -> None:
        """Play ``state`` of ``config`` (a robot added or removed), the constraints kept."""
        cons = self.sim.bond_constraints
        sim = Simulator(config, seed=state.seed)
        sim.set_state(state)
        sim.set_constraints(cons)
        self.sim = sim
        self.last_metrics = sim.metrics()
        self.drag = None
        if self.on_new_swarm is not None:
            self.on_new_swarm()
        self.score_due = True
        if self.bridge is not None:  # the anchors may have changed: ask again
            self.bridge = None
            self.target = None
            self.request_bridge()

    def reset(self) -> None:
        """Start the swarm again with a new seed, the constraints in force kept."""
        seed = int(self._rng.integers(0, 2**31 - 1))
        cons = self.sim.bond_constraints
        sim = Simulator(self.sim.config, seed)
        sim.set_constraints(cons)
        self.sim = sim
        self.last_metrics = sim.metrics()
        self.drag = None
        self.score_due = True
        self.say(f"reset, seed {seed}")
        if self.schedule is not None:
            self.schedule.restart(sim.state.step)
            self.apply_schedule()
            self.say(f"reset, seed {seed}; schedule restarted at phase 1")

    # ---- the bond rules -----------------------------------------------------------------------
    def set_constraints(self, constraints: Constraints | None = None, *, orbitals=None,
                        bound=None) -> bool:
        """Apply ``constraints`` (a :class:`~swarm_chem_env.Constraints`), or ``orbitals`` and/or
        ``bound`` arrays (either omitted: kept as in force); False (and the reason on the panel)
        if the simulator refuses. An edit that applies stops a running schedule."""
        if not self._apply(constraints, orbitals=orbitals, bound=bound):
            return False
        self.cancel_schedule("bond rules edited")
        return True

    def _apply(self, constraints: Constraints | None = None, *, orbitals=None,
               bound=None) -> bool:
        """``Simulator.set_constraints``; False (and the reason on the panel) if it refuses."""
        if constraints is not None and (orbitals is not None or bound is not None):
            raise TypeError("set_constraints: pass a Constraints alone, or orbitals=/bound= "
                            "arrays, not both")
        try:
            if constraints is None:
                self.sim.set_constraints(bound=bound, orbitals=orbitals)
            else:
                self.sim.set_constraints(constraints)
        except ValueError as exc:
            self.say(first_line(exc), WARN)
            return False
        return True

    def species_key(self, kid: str) -> int | None:
        """The species a digit key (``"3"``, ``"shift+3"``) names, or None (and a message)."""
        k = int(kid[-1]) - 1
        S = self.sim.config.n_species
        if k >= S:
            self.say(f"no species {k + 1}: this swarm has {S}", WARN)
            return None
        return k

    def bump_bound(self, delta: int) -> None:
        """Change the selected species' bound by ``delta`` (kept in 1..max_bond)."""
        b = np.array(self.sim.bond_constraints.bound)
        new = int(np.clip(b[self.selected] + delta, 1, self.sim.config.max_bond))
        if new == b[self.selected]:
            self.say(f"bound stays {new} (1..{self.sim.config.max_bond})", WARN, 60)
            return
        b[self.selected] = new
        self.set_constraints(bound=b)

    def bump_capacity(self, delta: int) -> None:
        """Change the selected species' capacity towards the partner by ``delta``."""
        o = np.array(self.sim.bond_constraints.orbitals)
        i, k = self.selected, self.partner
        new = int(np.clip(o[i, k] + delta, 0, self.sim.config.max_bond))
        if new == o[i, k]:
            self.say(f"capacity stays {new} (0..{self.sim.config.max_bond})", WARN, 60)
            return
        o[i, k] = new
        self.set_constraints(orbitals=o)

    def restore(self) -> None:
        """Put back the config's own bond rules."""
        c = self.sim.config
        if self.set_constraints(Constraints([s.bound for s in c.species],
                                            [s.orbitals for s in c.species])):
            self.say("the config's bond rules restored")

    # ---- saving -------------------------------------------------------------------------------
    def save(self, stem) -> tuple[Path, Path]:
        """Write ``<stem>.yaml`` (the config, with the constraints in force as the species'
        orbitals and bounds when they make a valid config, and the state's seed) and
        ``<stem>.npz`` (the state, which carries the constraints in force too); both load with
        ``swarm-chem simulate <stem>.yaml --load-state <stem>.npz``."""
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        sim = self.sim
        cfg = sim.config
        cons = sim.bond_constraints
        orb, bound = cons.orbitals, cons.bound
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

    # ---- molecule on demand -------------------------------------------------------------------
    def request_target(self, text: str) -> bool:
        """Ask for the constraints of target ``text`` (``"H2O"``, ``"ring:6"``) for the swarm on
        screen: a search (or the policy) runs, and its best constraints are applied when it
        ends. False (and a message) if the target does not parse."""
        from ..design.targets import parse_target

        if is_bridge_request(text):
            return self.request_bridge()
        path = schedule_request(text)
        if path is not None:
            return self.request_schedule(path)
        try:
            tgt = parse_target(text, self.sim.config.symbols)
        except ValueError as exc:
            self.say(f"target: {first_line(exc)}", WARN, 240)
            return False
        if not self._swarm_fits(tgt):
            return False
        if self.job is not None:
            self.job.cancel()
        self.cancel_schedule(f"new target {tgt.spec}")
        self.target = tgt
        self.bridge = None
        self.target_score = None
        self.job = DesignJob(tgt.spec, self.sim.config, self.sim.bond_constraints,
                             options=self.search_options, search_fn=self.search_fn,
                             policy=self.policy, background=self.background)
        self._job_seen = False
        self.job.start()
        self.score_due = True
        if not self.background:
            self.poll_job()
            self.fps.clear()  # the frame rate is not the wait for the request
            self.fps.text = "-"
        return True

    def _swarm_fits(self, tgt) -> bool:
        """Whether the swarm on screen has the species and the robots target ``tgt`` needs
        (else a message saying what to add)."""
        why = swarm_misfit(tgt, self.sim.config)
        if why is not None:
            self.say(why, WARN, 240)
            return False
        return True

    def request_bridge(self) -> bool:
        """``bridge``: the designed bridge constraints for the anchors' distance on screen,
        applied now and again whenever a dragged anchor changes which designed distance is
        nearest (:mod:`.bridge_demand`). False (and a message) for a swarm without them."""
        try:
            demand = BridgeDemand(self.sim)
        except ValueError as exc:
            self.say(first_line(exc), WARN, 240)
            return False
        if self.job is not None:
            self.job.cancel()
            self.job = None
        self.cancel_schedule("bridge asked")
        self.bridge = demand
        self.apply_bridge()
        return True

    # ---- a learned schedule -------------------------------------------------------------------
    def request_schedule(self, path) -> bool:
        """``schedule FILE``: the learned constraint schedule of ``path``
        (:mod:`.schedule_demand`) started now (:meth:`start_schedule`). False (and the one-line
        reason on the panel) for a file it cannot use."""
        try:
            if not str(path).strip():
                raise ValueError("schedule: expected a file after 'schedule', found none; "
                                 "fix: type schedule FILE, e.g. schedule ring6/closed_2.json")
            self.start_schedule(ScheduleDemand.load(path))
        except ValueError as exc:
            self.say(first_line(exc, 300), WARN, 300)
            return False
        return True

    def start_schedule(self, demand: ScheduleDemand) -> None:
        """Start ``demand`` at the iteration now: its phase 0 applied at once, each next phase
        at its iteration (:meth:`step`), its target the session's. Raises ``ValueError`` (one
        line) for a schedule this swarm cannot run; a running request or schedule stops."""
        demand.start(self.sim)
        if self.job is not None:
            self.job.cancel()
            self.job = None
        self.bridge = None
        self.schedule = demand
        self.target = demand.target
        self.target_score = None
        self.apply_schedule()
        self.score_due = True

    def apply_schedule(self) -> None:
        """Apply the running schedule's phase due at the iteration now, if it changed."""
        sch = self.schedule
        change = sch.update(self.sim.state.step)
        if change is None:
            return
        k, cons = change
        if not self._apply(cons):
            self.schedule = None
            return
        self.say(f"{sch.source}: phase {k + 1}/{len(sch.phases)} at it {self.sim.state.step}",
                 GOOD, 180)
        self.score_due = True

    def cancel_schedule(self, why: str) -> bool:
        """Stop a running schedule (its phase in force stays) and say ``why``; False if none
        ran."""
        if self.schedule is None:
            return False
        self.schedule = None
        self.say(f"schedule stopped ({why})", WARN, 240)
        self._note = self._message[0]
        return True

    def apply_bridge(self) -> None:
        """Apply the designed bridge rules nearest the anchors' distance, if they changed."""
        change = self.bridge.update(self.sim)
        if change is None:
            return
        near, cons = change
        self.target = self.bridge.target
        if self.set_constraints(cons):
            self.say(f"bridge: rules designed for {near:g} m applied "
                     f"(anchors {self.bridge.distance(self.sim):.2f} m apart)", GOOD, 180)
        self.score_due = True

    def poll_job(self) -> None:
        """Apply the constraints of a request that finished (or say why it failed), once."""
        job = self.job
        if job is None or self._job_seen or job.state == "running":
            return
        self._job_seen = True
        if job.method == "policy" and job.policy is not None:
            self.policy = job.policy  # keep the loaded model
        if job.state == "done":
            res = job.result()
            if res is not None and self.set_constraints(res):
                self.say(f"{job.target}: constraints applied", GOOD, 180)
                self.score_due = True  # scored after this tick's steps
        elif job.state == "failed":
            self.say(f"{job.target}: {job.error}", WARN, 300)

    # ---- the end ------------------------------------------------------------------------------
    def close(self, timeout: float | None = 60.0) -> None:
        """Finish: write a recording still open, wait for video writers, cancel a request."""
        r = self.recording
        if r.rec is not None:
            r.stop_recording()
        for rec in r.writers:
            rec.join(timeout)
        r.poll_writers()
        if self.job is not None and self.job.state == "running":
            self.job.cancel()
