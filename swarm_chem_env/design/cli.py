"""``swarm-chem design search``: search the bond constraints that make a target.

    swarm-chem design search --target H2O --method exhaustive --seeds 2 --iterations 2000 \\
        --workers 2 --out runs/design/h2o
    swarm-chem design search --target H2O --species hydrogen=24,oxygen=12 --method tpe \\
        --budget 200 --out runs/design/h2o-tpe --seed 3
    swarm-chem design search --target H2O --method rspg --budget 200 --batch 8 \\
        --out runs/design/h2o-rspg

``swarm_chem_env.cli`` calls :func:`add_parsers` on its subparsers. The last line on stdout is
one JSON object (target, species, method, best class, score, exact, episodes, iterations
simulated, cache hits, wall time); DIR holds ``cache.jsonl``, ``result.json`` and
``history.csv`` (:mod:`.search`). Every bad argument — argparse's own complaints included — is
one ``error: ...`` line on stderr with exit status 2, before any episode runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .._checks import int_arg
from .._io import catch_sigterm, restore_sigterm

__all__ = ["add_parsers", "cmd_search"]


class _OneLineParser(argparse.ArgumentParser):
    """argparse errors as one ``error: ...`` line (no usage block), exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        print(f"error: {self.prog}: {message}", file=sys.stderr, flush=True)
        sys.exit(2)


def add_parsers(subparsers) -> None:
    """Register ``design`` (with its ``search`` subcommand) on an argparse subparsers."""
    from ..workers import available_cpus
    from .search import METHODS
    from .swarm import DEFAULT_ITERATIONS

    d = subparsers.add_parser(
        "design", help="inverse design: search the bond constraints that make a target",
        description="Inverse design of bond constraints: search the canonical classes "
                    "(swarm_chem_env.design) for the constraints that make a target.")
    dsub = d.add_subparsers(dest="design_command", required=True, parser_class=_OneLineParser)
    p = dsub.add_parser(
        "search", help="exhaustive, random, TPE or learned (rspg, per-species) search over the "
                       "canonical classes, cached",
        description="Evaluate canonical bond-constraint classes on K seeds each (mean graded "
                    "score) and report the best. Episodes are cached in DIR/cache.jsonl, so "
                    "repeating a search costs nothing. The last stdout line is one JSON object.")
    p.add_argument("--target", "-t", required=True,
                   help="formula (H2O), shape (ring:6, chain:4[C2O2]) or mixture "
                        "(H2O:0.5,H2O2:0.5)")
    p.add_argument("--species", default=None,
                   help="the swarm, e.g. hydrogen=24,oxygen=12 (default: from the target)")
    p.add_argument("--method", "-m", choices=METHODS, default="tpe",
                   help="search method (default: %(default)s)")
    p.add_argument("--budget", "-b", type=int_arg(min=1), default=None,
                   help="episodes (classes x seeds); required for random, tpe, rspg and "
                        "per-species (exhaustive: all classes)")
    p.add_argument("--seeds", "-k", type=int_arg(min=1), default=2,
                   help="seeds per class, 0..K-1 (default: %(default)s)")
    p.add_argument("--iterations", "-i", type=int_arg(min=1), default=DEFAULT_ITERATIONS,
                   help="iterations per episode (default: %(default)s)")
    p.add_argument("--workers", "-W", type=int_arg(min=1), default=available_cpus(),
                   help="parallel single-threaded workers (default: the CPUs available, "
                        "%(default)s)")
    p.add_argument("--batch", type=int_arg(min=1), default=None,
                   help="tpe: trials, rspg / per-species: policy samples asked per round "
                        "(default: --workers; the learners: max(8, --workers), at least 2); fix "
                        "it to make a search independent of the worker count")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local process pool (default) or Ray tasks")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="a running Ray cluster (default: a local Ray with --workers CPUs)")
    p.add_argument("--early-stop", type=int_arg(min=1), default=None, metavar="W",
                   help="end an episode once every robot is saturated and the census unchanged "
                        "for W iterations (checked every 50; default: run every iteration)")
    p.add_argument("--max-bond", type=int_arg(min=1), default=4,
                   help="largest bound and capacity (default: %(default)s)")
    p.add_argument("--preset", default=None,
                   help="charge table (water, methane, polyamines, oxocarbon; default: from "
                        "the species)")
    p.add_argument("--dim", type=int, choices=(2, 3), default=2,
                   help="2 (default), or 3: the swarm in a cube of the 3-D presets' density")
    p.add_argument("--out", "-o", type=Path, required=True, metavar="DIR",
                   help="output directory: cache.jsonl, result.json, history.csv")
    p.add_argument("--seed", "-S", type=int_arg(min=0), default=0,
                   help="seed of the random and tpe samplers and the learners' policies "
                        "(default: %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    p.set_defaults(func=cmd_search)


def _err(msg: str) -> None:
    print(f"error: {msg}", file=sys.stderr, flush=True)


def cmd_search(args: argparse.Namespace) -> int:
    from .search import search

    old = catch_sigterm()
    try:
        res = search(args.target, args.species, method=args.method, budget=args.budget,
                     seeds=args.seeds, iterations=args.iterations, workers=args.workers,
                     backend=args.backend, out=args.out, seed=args.seed,
                     early_stop=args.early_stop, progress=False if args.no_progress else None,
                     max_bond=args.max_bond, preset=args.preset, batch=args.batch,
                     ray_address=args.ray_address, dim=args.dim)
    except KeyboardInterrupt:
        _err("interrupted; the episodes run so far are cached in --out, run the same command "
             "again to continue at no cost for them")
        return 130
    except (ValueError, OSError, ImportError) as exc:
        _err(" ".join(str(exc).split()))
        return 2
    finally:
        restore_sigterm(old)
    if res.note:
        print(f"note: {res.note}", file=sys.stderr)
    print(f"wrote {args.out / 'result.json'} and {args.out / 'history.csv'}", file=sys.stderr)
    print(json.dumps(res.summary()), flush=True)
    return 0
