"""``swarm-chem play``: the live window (or a headless, scripted run of it).

    swarm-chem play water --seed 3 --speed 10
    swarm-chem play bridge-numerical                  # drag the orange-ringed anchors
    swarm-chem play water --policy runs/ppo_h2o/model.zip
    swarm-chem play oxocarbon --schedule docs/results/design_schedules/ring6/closed_2.json
    swarm-chem play water --headless-frames 300 --screenshot docs/play.png
    swarm-chem play water --headless-frames 120 --events docs/play-events.json --screenshot x.png

``swarm_chem_env.cli`` calls :func:`add_parser` on its subparsers. A headless run prints one
JSON object (frames, step, census, the files written) as its last stdout line.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from .._checks import int_arg

__all__ = ["PlayError", "add_parser", "cmd_play"]


def _size(text: str) -> tuple[int, int]:
    import argparse

    w, sep, h = text.lower().partition("x")
    try:
        size = (int(w), int(h))
    except ValueError:
        size = (0, 0)
    if not sep or size[0] < 320 or size[1] < 240:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, at least 320x240, like "
                                         f"960x640; found {text!r}")
    return size


def add_parser(subparsers) -> None:
    """Register ``play`` on an argparse subparsers."""
    from ..configs import PRESETS

    p = subparsers.add_parser(
        "play", help="a live window: explore bond rules, drag anchors, ask for a molecule",
        description="Open a pygame window on a live swarm: drag robots and anchors, add (right "
                    "click) and remove (shift+click) robots, change the bond rules with the "
                    "keyboard, type a target (t) to have the design search propose "
                    "constraints for it, save, screenshot and record. Press ? for the keys. "
                    "With --headless-frames no window opens (for docs and tests).")
    p.add_argument("config", nargs="?", default="water", metavar="PRESET_OR_YAML",
                   help=f"preset ({', '.join(PRESETS)}) or a YAML file (default: water)")
    p.add_argument("--seed", type=int_arg(min=0), default=None,
                   help="run seed (default: the config's)")
    p.add_argument("--speed", type=int_arg(min=1), default=10,
                   help="simulation steps per frame (default %(default)s; + and - change it)")
    p.add_argument("--policy", type=Path, default=None, metavar="MODEL",
                   help="a PPO model.zip of train/ppo_bond_design.py: asked for the "
                        "constraints of a typed target instead of the search")
    p.add_argument("--schedule", type=Path, default=None, metavar="FILE",
                   help="a learned constraint schedule (a job JSON of "
                        "benchmarks/design_schedules.py, or a plain schedule JSON: see "
                        "swarm_chem_env.play.schedule_demand) started at launch; typing "
                        "'schedule FILE' after t does the same")
    p.add_argument("--load-state", type=Path, default=None,
                   help="start from a state saved with s (or simulate --save-state)")
    p.add_argument("--size", type=_size, default=(960, 640), metavar="WxH",
                   help="window size in pixels (default 960x640)")
    p.add_argument("--out", type=Path, default=Path("."),
                   help="directory for the files of s, p and g (default: the current one)")
    p.add_argument("--fps", type=int_arg(min=1), default=60,
                   help="most frames per second of the window (default %(default)s)")
    p.add_argument("--budget", type=int_arg(min=1), default=24,
                   help="episodes a typed target's search may run (default %(default)s)")
    p.add_argument("--search-iterations", type=int_arg(min=1), default=600,
                   help="iterations per search episode (default %(default)s)")
    p.add_argument("--method", choices=("tpe", "random"), default=None,
                   help="search method (default: tpe if Optuna is installed, else random)")
    p.add_argument("--headless-frames", type=int_arg(min=1), default=None, metavar="N",
                   help="run N frames with no window and exit")
    p.add_argument("--screenshot", type=Path, default=None,
                   help="with --headless-frames: write the last frame here (PNG)")
    p.add_argument("--events", type=Path, default=None,
                   help="with --headless-frames: a JSON list of scripted events "
                        "(see swarm_chem_env.play.run)")
    p.set_defaults(func=cmd_play)


class PlayError(Exception):
    """A request ``play`` cannot carry out: printed as ``error: <message>``, exit status 2."""


def cmd_play(args) -> int:
    """Run ``swarm-chem play``; a request it cannot carry out is one ``error:`` line, status 2.
    (Errors are printed here rather than raised as ``cli.CLIError``: under ``python -m
    swarm_chem_env.cli`` that module runs as ``__main__``, whose CLIError is another class.)"""
    try:
        return _play(args)
    except PlayError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _play(args) -> int:
    from ..configs import load_config
    from ..simulator import Simulator
    from .app import App, require_pygame
    from .ondemand import SearchOptions
    from .run import ScriptError, load_events, run_headless, run_window
    from .schedule_demand import ScheduleDemand

    headless = args.headless_frames is not None
    if not headless and (args.screenshot is not None or args.events is not None):
        raise PlayError("--screenshot and --events need --headless-frames N")
    if args.policy is not None and not args.policy.is_file():
        raise PlayError(f"--policy {args.policy}: no such file; expected the model.zip of "
                       "train/ppo_bond_design.py")
    try:
        require_pygame()
    except ImportError as exc:
        raise PlayError(str(exc)) from None
    try:
        events = load_events(args.events) if args.events is not None else []
        schedule = ScheduleDemand.load(args.schedule) if args.schedule is not None else None
    except ValueError as exc:  # ScriptError is one
        raise PlayError(str(exc)) from None
    config = load_config(args.config)
    if config.world.dim == 3:
        raise PlayError(f"{args.config}: expected a 2-D swarm, found world.dim 3; the play app "
                        "edits the plane (clicks place and drag robots). Watch a 3-D swarm in "
                        "the live window of parallel_env(config, render_mode='human') instead "
                        "(drag to turn it)")
    if args.load_state is not None:
        try:
            sim = Simulator.load(args.load_state, config)
        except ValueError as exc:
            raise PlayError(f"--load-state {args.load_state}: {exc}") from None
    else:
        sim = Simulator(config, args.seed)
    opts = SearchOptions(budget=args.budget, iterations=args.search_iterations,
                         method=args.method)
    app = App(sim=sim, speed=args.speed, size=args.size, out_dir=args.out,
              policy=args.policy, search_options=opts, background=not headless)
    if schedule is not None:
        try:
            app.session.start_schedule(schedule)
        except ValueError as exc:
            raise PlayError(str(exc)) from None
    if not headless:
        try:
            run_window(app, max_fps=args.fps)
        except app.pg.error as exc:
            raise PlayError(f"cannot open a window ({exc}); on a machine without a display use "
                           "--headless-frames N --screenshot out.png") from None
        return 0
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    try:
        run_headless(app, args.headless_frames, events, args.screenshot)
    except ScriptError as exc:
        raise PlayError(str(exc)) from None
    st = app.sim.state
    out = {"frames": app.frames, "step": st.step, "robots": st.n, "seed": st.seed,
           "census": app.sim.census(),
           "screenshot": None if args.screenshot is None else str(args.screenshot)}
    if app.target is not None:
        sc = app.target_score
        out["target"] = app.target.spec
        if sc is not None:
            out["graded"], out["exact"] = sc.graded, sc.exact
    if app.schedule is not None:
        out["schedule"] = {"phase": app.schedule.due(st.step) + 1,
                           "phases": len(app.schedule.phases)}
    print(json.dumps(out))
    sys.stdout.flush()
    return 0
