"""``swarm-chem reproduce`` and ``swarm-chem summarize``: the paper's Sec. IV-A campaign.

``swarm_chem_env.cli`` calls :func:`add_parsers` on its subparsers; each subcommand sets
``func`` to a handler ``handler(args) -> int`` (exit status). ``python -m swarm_chem_env.reproduce``
runs the same two subcommands stand-alone. Every output path (``--out``, the table, figures and
video inside it) is checked before the first run starts; errors are one ``error: ...`` line on
stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from .._checks import int_arg
from .._io import catch_sigterm, restore_sigterm
from ..protocol import DEFAULT_SEED, PAPER_EXPERIMENTS, PAPER_ITERATIONS, PAPER_RUNS
from .runner import DEFAULT_OUT, available_cpus
from .store import ReproduceError, RunsFailedError

__all__ = ["add_parsers", "cmd_reproduce", "cmd_summarize", "main"]


def add_parsers(subparsers) -> None:
    """Register the ``reproduce`` and ``summarize`` subcommands on an argparse subparsers."""
    p = subparsers.add_parser(
        "reproduce",
        help="run the paper's Sec. IV-A campaign (100 seeded runs per experiment), resumably",
        description=(
            "Run R seeded swarms of T iterations per experiment, in parallel, and report the "
            "last-iteration mean ± 99 % t-interval half-width next to the paper's values. Run r "
            "uses seed S + r, so `swarm-chem simulate EXP --seed S+r --steps T` re-runs it alone. "
            "Each finished run is stored atomically in DIR/<experiment>/run_<r>/; running the "
            "same command again resumes (finished runs are skipped). Two-anchor swarms (bridge, "
            "bridge-real, bridge-numerical) get the bridge table instead: fraction of runs "
            "connected, time to connect, and per anchor move the fraction reconnected and the "
            "time to reconnect (bridge_summary.md/.csv, fig_bridge.png, bridge_run0.gif)."
        ),
    )
    p.add_argument("experiments", nargs="*", metavar="EXPERIMENT",
                   default=list(PAPER_EXPERIMENTS),
                   help="preset names or YAML config paths (default: the paper's four, "
                        f"{' '.join(PAPER_EXPERIMENTS)})")
    p.add_argument("--runs", "-R", type=int_arg(min=1), default=PAPER_RUNS,
                   help="runs per experiment (default: %(default)s, as the paper)")
    p.add_argument("--steps", "-T", type=int_arg(min=1), default=None,
                   help=f"iterations per run (default: {PAPER_ITERATIONS}, as the paper; for a "
                        "swarm with an anchor schedule, until 100 s after its last move: "
                        "bridge 50000, bridge-real 34000)")
    p.add_argument("--seed", "-S", type=int_arg(min=0), default=DEFAULT_SEED,
                   help="base seed: run r uses seed S + r (default: %(default)s)")
    p.add_argument("--out", "-o", type=Path, default=Path(DEFAULT_OUT),
                   help="output directory DIR (default: %(default)s)")
    p.add_argument("--workers", "-W", type=int_arg(min=0), default=available_cpus(),
                   help="parallel single-threaded workers (default: the CPUs available, "
                        "%(default)s); 0 runs every run inline in this process")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local process pool (default), or Ray tasks "
                        "(pip install 'swarm_chem_env[ray]')")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="address of a running Ray cluster (default: start a local Ray with "
                        "--workers CPUs); DIR must be on a filesystem every node shares")
    p.add_argument("--overwrite", action="store_true",
                   help="delete the stored runs of these experiments in DIR and run them again "
                        "(to resume an interrupted sweep, leave this out)")
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="skip fig_metrics.png and fig_snapshots.png")
    p.add_argument("--video", action="store_true",
                   help="also write DIR/video_<experiment>_run000.gif of run 0 of the first "
                        "experiment (re-simulated; needs imageio)")
    p.set_defaults(func=cmd_reproduce)

    s = subparsers.add_parser(
        "summarize",
        help="rebuild the reproduce table and figures from stored runs",
        description="Rebuild summary.csv, summary.md, fig_metrics.png and fig_snapshots.png "
                    "(and, for two-anchor swarms, bridge_summary.csv/.md, bridge_runs.csv, "
                    "fig_bridge.png, fig_bridge_connected.png and the gif of run 0, "
                    "re-simulated) from the runs stored in DIR, without running anything.",
    )
    s.add_argument("out", type=Path, metavar="DIR", help="a `swarm-chem reproduce --out` directory")
    s.add_argument("--experiments", nargs="+", default=None, metavar="EXPERIMENT",
                   help="only these experiments (default: all stored)")
    s.add_argument("--no-figures", dest="figures", action="store_false",
                   help="skip the figures (and the bridge gif)")
    s.set_defaults(func=cmd_summarize)


def _err(msg: str) -> None:
    print(f"error: {msg}", file=sys.stderr, flush=True)


def _print_report(report) -> None:
    print(report.table, flush=True)
    for path in report.paths.values():
        print(f"wrote {path}", file=sys.stderr)


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .report import check_outputs, summarize, write_run_video
    from .runner import run_sweep

    # Fail now, not after the sweep: --out and every file the report writes into it, and the
    # video's optional dependency.
    try:
        check_outputs(args.out, figures=args.figures)
    except ValueError as exc:
        _err(str(exc))
        return 2
    if args.video and importlib.util.find_spec("imageio") is None:
        _err("--video needs imageio, which is not installed: pip install 'swarm_chem_env[media]'")
        return 2
    old = catch_sigterm()
    try:
        res = run_sweep(
            args.experiments, runs=args.runs, steps=args.steps, seed=args.seed, out=args.out,
            workers=args.workers, backend=args.backend, ray_address=args.ray_address,
            overwrite=args.overwrite,
        )
        report = summarize(args.out, [e.name for e in res.experiments], range(args.runs),
                           figures=args.figures)
        _print_report(report)
        if args.video:
            e = res.experiments[0]
            path = args.out / f"video_{e.name}_run000.gif"
            write_run_video(e.config, args.seed, res.steps_for(e.name), path)
            print(f"wrote {path}", file=sys.stderr)
    except KeyboardInterrupt:
        _err("interrupted; finished runs are stored, run the same command again to resume")
        return 130
    except RunsFailedError as exc:
        _err(str(exc))
        return 1
    except (ReproduceError, ValueError, KeyError, OSError, ImportError) as exc:
        # KeyError's str() is the quoted message
        _err(exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc))
        return 2
    finally:
        restore_sigterm(old)
    return 0


def cmd_summarize(args: argparse.Namespace) -> int:
    from .report import summarize

    try:
        report = summarize(args.out, args.experiments, figures=args.figures)
    except (ReproduceError, ValueError, OSError, ImportError) as exc:
        _err(str(exc))
        return 2
    _print_report(report)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="swarm-chem", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    add_parsers(sub)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
