"""``swarm-chem``: simulate one swarm, reproduce the paper's experiments, summarize stored runs.

    swarm-chem simulate water --steps 5000 --seed 3 --csv water.csv
    swarm-chem reproduce water methane --runs 4 --steps 3000
    swarm-chem summarize runs/reproduce
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

__all__ = ["main"]


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, found {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, found {v}")
    return v


def _add_simulate(sub) -> None:
    p = sub.add_parser(
        "simulate", help="run one swarm with the built-in GRF controller",
        description="Run one seeded swarm with the paper's Gibbs/Metropolis–Hastings controller "
                    "and print its final metrics and molecule census as one JSON object.")
    p.add_argument("config", metavar="PRESET_OR_YAML",
                   help="preset (water, methane, polyamines, oxocarbon, bridge) or a YAML file "
                        "(ours, or the authors' robots: format)")
    p.add_argument("--steps", type=_positive_int, default=20000,
                   help="iterations in total; a run resumed with --load-state continues until "
                        "its state has done this many (default 20000, the paper's horizon)")
    p.add_argument("--seed", type=_positive_int, default=None,
                   help="run seed (default: the config's seed, 1)")
    p.add_argument("--csv", type=Path, default=None,
                   help="write per-iteration metrics (iteration, velocity_error, "
                        "remaining_bonds, molecules) to this CSV file")
    p.add_argument("--save-state", type=Path, default=None, help="write the final state (.npz)")
    p.add_argument("--load-state", type=Path, default=None,
                   help="resume from a state written by --save-state")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    p.set_defaults(func=_simulate)


def _simulate(args) -> int:
    from .configs import load_config
    from .simulator import METRIC_COLUMNS, Simulator

    config = load_config(args.config)
    if args.load_state is not None:
        sim = Simulator.load(args.load_state, config)
        if args.seed is not None and args.seed != sim.state.seed:
            raise SystemExit(f"error: --seed {args.seed} differs from the seed of the state in "
                             f"{args.load_state} ({sim.state.seed}); drop --seed to resume it")
        todo = args.steps - sim.state.step
        if todo < 1:
            raise SystemExit(f"error: the state in {args.load_state} has already done "
                             f"{sim.state.step} iterations; --steps is the total, so pass "
                             f"--steps greater than {sim.state.step}")
        print(f"resuming at iteration {sim.state.step}, {todo} to go", file=sys.stderr)
    else:
        sim = Simulator(config, args.seed)
        todo = args.steps
        if todo < 1:
            raise SystemExit("error: --steps must be at least 1")
    progress = (not args.no_progress) and sys.stderr.isatty() and not os.environ.get("CI")
    res = sim.run(todo, progress=progress)
    if args.csv is not None:
        import numpy as np

        args.csv.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.csv.with_name(args.csv.name + ".tmp")
        np.savetxt(tmp, res.metrics, delimiter=",", header=",".join(METRIC_COLUMNS),
                   comments="", fmt=["%d", "%.17g", "%d", "%d"])
        tmp.replace(args.csv)
    if args.save_state is not None:
        args.save_state.parent.mkdir(parents=True, exist_ok=True)
        sim.save(args.save_state)
    fin = res.final
    out = {"preset": config.name, "steps": sim.state.step, "seed": sim.state.seed,
           "molecules": fin["molecules"], "remaining_bonds": fin["remaining_bonds"],
           "velocity_error": fin["velocity_error"], "census": res.census}
    print(json.dumps(out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="swarm-chem", description="Chemistry-inspired pattern formation with robotic swarms "
                                       "(Rezeck & Chaimowicz): simulate and reproduce.")
    parser.add_argument("--version", action="version", version=f"swarm-chem {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_simulate(sub)
    from .reproduce.cli import add_parsers

    add_parsers(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from .configs import ConfigError

    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
