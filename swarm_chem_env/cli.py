"""``swarm-chem``: simulate, reproduce, summarize, design, play.

    swarm-chem simulate water --steps 5000 --seed 3 --csv water.csv
    swarm-chem reproduce water methane --runs 4 --steps 3000
    swarm-chem summarize runs/reproduce
    swarm-chem design search --target H2O --method tpe --budget 200 --out runs/design/h2o
    swarm-chem play water --speed 10
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ._checks import int_arg
from ._io import show_progress
from .protocol import PAPER_ITERATIONS

__all__ = ["main", "CLIError"]


class CLIError(Exception):
    """A request the command cannot carry out; ``main`` prints ``error: <message>``, exits 2."""


def _add_simulate(sub) -> None:
    from .configs import PRESETS

    p = sub.add_parser(
        "simulate", help="run one swarm with the built-in GRF controller",
        description="Run one seeded swarm with the paper's Gibbs/Metropolis–Hastings controller "
                    "and print its final metrics (every column of the metrics table, "
                    "swarm_chem_env.metrics.METRICS) and molecule census as one JSON object.")
    p.add_argument("config", metavar="PRESET_OR_YAML",
                   help=f"preset ({', '.join(PRESETS)}) or a YAML file (ours, or the "
                        "authors' robots: format)")
    p.add_argument("--steps", type=int_arg(min=0), default=PAPER_ITERATIONS,
                   help="iterations in total; a run resumed with --load-state continues until "
                        "its state has done this many (default %(default)s, the paper's "
                        "horizon)")
    p.add_argument("--seed", type=int_arg(min=0), default=None,
                   help="run seed (default: the config's seed, 1)")
    p.add_argument("--csv", type=Path, default=None,
                   help="write per-iteration metrics to this CSV file, one column per "
                        "metric of the table: iteration, velocity_error, remaining_bonds, "
                        "molecules, then any added with register_metric")
    p.add_argument("--save-state", type=Path, default=None, help="write the final state (.npz)")
    p.add_argument("--load-state", type=Path, default=None,
                   help="resume from a state written by --save-state")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    p.set_defaults(func=_simulate)


def _simulate(args) -> int:
    from ._io import check_writable_file
    from .configs import load_config
    from .simulator import Simulator
    from .state import StateFileError

    config = load_config(args.config)
    # Every output path is checked (parents created) before anything runs: a bad path fails now,
    # not after the whole simulation.
    if args.csv is not None:
        check_writable_file(args.csv, "--csv", example="metrics.csv")
    if args.save_state is not None:
        check_writable_file(args.save_state, "--save-state", example="state.npz")
    if args.load_state is not None:
        try:
            sim = Simulator.load(args.load_state, config)
        except StateFileError:
            raise
        except ValueError as exc:  # a valid state file, but of another swarm
            raise CLIError(f"--load-state {args.load_state}: the state does not fit the "
                           f"config {config.name!r} ({exc}); pass the config it was saved "
                           "with") from None
        if args.seed is not None and args.seed != sim.state.seed:
            raise CLIError(f"--seed {args.seed} differs from the seed of the state in "
                           f"{args.load_state} ({sim.state.seed}); drop --seed to resume it")
        todo = args.steps - sim.state.step
        if todo < 1:
            raise CLIError(f"the state in {args.load_state} has already done "
                           f"{sim.state.step} iterations; --steps is the total, so pass "
                           f"--steps greater than {sim.state.step}")
        print(f"resuming at iteration {sim.state.step}, {todo} to go", file=sys.stderr)
    else:
        todo = args.steps
        if todo < 1:
            raise CLIError("--steps must be at least 1")
        sim = Simulator(config, args.seed)
    progress = (not args.no_progress) and show_progress()
    res = sim.run(todo, progress=progress)
    # The state first: it is what a resumed run needs. Both are written atomically (.tmp, then
    # renamed); a failure now (disk full, the directory removed meanwhile) is one line too.
    if args.save_state is not None:
        try:
            sim.save(args.save_state)
        except OSError as exc:
            raise CLIError(f"--save-state {args.save_state}: writing failed after the run "
                           f"({exc.strerror or exc})") from None
    if args.csv is not None:
        from ._io import atomic_open
        from .metrics import metrics_csv

        # METRICS.names: the paper's columns, then any registered; the sweep's writer
        text = metrics_csv(res.metrics, res.columns)
        try:
            with atomic_open(args.csv, "w") as fh:
                fh.write(text)
        except OSError as exc:
            raise CLIError(f"--csv {args.csv}: writing failed after the run "
                           f"({exc.strerror or exc})") from None
    # Every column of the run: the paper's three first, most telling first (molecules,
    # remaining_bonds, velocity_error, as always printed), then the others in table order
    # (the bridge's, any registered; not ``iteration``: that is ``steps`` − 1), then the census.
    # A registered name that clashes with a key of the record itself is printed as
    # metric_<name>.
    from .metrics import METRICS

    fin = res.final
    out = {"preset": config.name, "steps": sim.state.step, "seed": sim.state.seed}
    first = [c.name for c in reversed(METRICS.paper) if c.name in fin]
    for k in [*first, *(k for k in fin if k not in first and k != "iteration")]:
        out[f"metric_{k}" if k in out or k == "census" else k] = fin[k]
    out["census"] = res.census
    print(json.dumps(out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="swarm-chem", description="Chemistry-inspired pattern formation with robotic swarms "
                                       "(Rezeck & Chaimowicz): simulate one swarm, reproduce "
                                       "and summarize the paper's experiments, search bond "
                                       "constraints for a target (design), explore a swarm "
                                       "live (play).")
    parser.add_argument("--version", action="version", version=f"swarm-chem {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_simulate(sub)
    from .reproduce.cli import add_parsers

    add_parsers(sub)
    from .design.cli import add_parsers as add_design_parsers

    add_design_parsers(sub)
    from .play.cli import add_parser as add_play_parser

    add_play_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from ._io import OutputPathError
    from .configs import ConfigError
    from .state import StateFileError

    try:
        return int(args.func(args) or 0)
    except (CLIError, ConfigError, StateFileError, OutputPathError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
