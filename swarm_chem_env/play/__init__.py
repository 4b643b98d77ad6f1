"""``swarm-chem play``: a live window to explore bond rules, drag anchors and robots, and ask for
a molecule on demand.

===================  ==============================================================================
Module               What it holds
===================  ==============================================================================
``app``              :class:`App`: the loop as a function of (state, events) -> (state, frame):
                     ``handle(event)``, ``tick()``, ``frame()``; no window of its own; it wires the
                     three modules below
``session``          :class:`~.session.Session`: the model (the simulator and the constraints in
                     force, speed and pause, the dragged robot, the target, bridge or schedule
                     request, the recording, the panel's message); no drawing, no pygame
``commands``         :class:`~.commands.Commands`: one ``act_<action>(input_id, event)`` per
                     binding
``panel``            :func:`~.panel.panel_lines`: the side panel's lines built from a session
``bindings``         :data:`BINDINGS` (the one table the handler dispatches on and the help overlay
                     shows), input ids of pygame events, synthetic events
``edit``             :func:`add_robot` / :func:`remove_robot`: pure (state, config) -> (state,
                     config)
``ondemand``         :class:`DesignJob`: constraints for a target from the design search (or a PPO
                     policy), in a background thread, with progress
``bridge_demand``    :class:`~.bridge_demand.BridgeDemand`: the designed bridge rules for the
                     anchors' distance (``bridge`` typed)
``schedule_demand``  :class:`~.schedule_demand.ScheduleDemand`: a learned constraint schedule
                     (``--schedule FILE`` or ``schedule FILE`` typed), its phases applied live at
                     their iterations
``record``           :class:`Recorder`: frames streamed to a ``.gif`` / ``.mp4`` writer thread
``draw``             the side panel's drawing (redrawn line by line), help overlay, anchor rings,
                     PNG writer
``run``              :func:`run_window` (pygame window) and :func:`run_headless` (scripted events,
                     ``--headless-frames``)
``cli``              the ``play`` subcommand of ``swarm-chem``
===================  ==============================================================================

pygame is needed for events and the window (``pip install 'swarm_chem_env[media]'``); it is
imported when an :class:`App` is made, never when this package is imported.
"""

from __future__ import annotations

from .app import SPEEDS, App, require_pygame
from .bindings import BINDINGS, DISPATCH, Binding, help_rows
from .edit import add_robot, remove_robot
from .ondemand import DesignJob, SearchOptions
from .run import ScriptError, load_events, run_headless, run_window
from .schedule_demand import ScheduleDemand
from .session import Session

__all__ = ["App", "BINDINGS", "Binding", "DISPATCH", "DesignJob", "SPEEDS", "ScheduleDemand",
           "ScriptError", "SearchOptions", "Session", "add_robot", "help_rows", "load_events",
           "remove_robot", "require_pygame", "run_headless", "run_window"]
