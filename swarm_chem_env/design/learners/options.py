"""The options every bond-design learner takes, parsed from the command line, and the
helpers the learners share: the ``BondDesign-v0`` keyword arguments of the options
(:func:`env_kwargs`), and the text of a setting or a census.

Each learner's typed options are a dataclass that extends :class:`DesignEnvArgs`; a field's
``help``, ``min`` and ``choices`` metadata become the ``--kebab-case`` option's help and checks
(:func:`parse_args`, over `tyro <https://brentyi.github.io/tyro/>`_).
"""

from __future__ import annotations

import dataclasses
import sys
import typing
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["ArgErrors", "DesignEnvArgs", "census_features", "census_text", "constraints_text",
           "env_kwargs", "parse_args", "split_targets"]


@dataclass
class DesignEnvArgs:
    """The ``BondDesign-v0`` options every design script takes (:func:`env_kwargs`)."""

    target: str | None = field(default=None, metadata={"help": "the target (e.g. H2O, ring:6)"})
    targets: str | None = field(default=None, metadata={
        "help": "comma-separated list of targets (';' when a target has a comma): "
                "goal-conditioned; overrides --target; needs --species"})
    species: str | None = field(default=None, metadata={
        "help": "the swarm, e.g. hydrogen=24,oxygen=12 (default: from the target)"})
    iterations: int = field(default=1000, metadata={
        "help": "simulated iterations per decision", "min": 1})
    decisions: int = field(default=1, metadata={"help": "decisions per episode", "min": 1})
    decide_at_moves: bool = field(default=False, metadata={
        "help": "bridge ':moves' targets: one decision at the start and one at each anchor "
                "move, each running to the next move (BridgeDesign-v0 decisions='moves'; "
                "replaces --decisions and --iterations)"})
    max_bond: int = field(default=4, metadata={"help": "largest bound and capacity", "min": 1})
    reward: str = field(default="graded", metadata={
        "help": "graded or exact", "choices": ("graded", "exact")})
    early_stop: int | None = field(default=None, metadata={
        "help": "end a decision after this many saturated, unchanged iterations", "min": 1})
    composition: int | None = field(default=None, metadata={
        "help": "a robot budget N: the designer also chooses how many robots of each species "
                "of --species the swarm has (N in all; the action grows a composition part)",
        "min": 2})




# ---- the command line: tyro reads the dataclass --------------------------------------------------

class ArgErrors:
    """What a script reports a bad combination of options through after parsing (the checks
    tyro cannot express): argparse's form, ``usage`` then ``PROG: error: MESSAGE``, exit 2."""

    def __init__(self, prog: str):
        self.prog = prog

    def error(self, message: str) -> typing.NoReturn:
        sys.stderr.write(f"usage: {self.prog} [-h] [OPTIONS]\n{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _check_field_values(args, errors: ArgErrors) -> None:
    """The ``min`` and ``choices`` of each field's metadata, one error line per bad value."""
    for f in dataclasses.fields(args):
        v, meta, flag = getattr(args, f.name), f.metadata, "--" + f.name.replace("_", "-")
        if v is None:
            continue
        if "choices" in meta and v not in meta["choices"]:
            errors.error(f"{flag}: expected one of {', '.join(meta['choices'])}, found {v!r}")
        if meta.get("min") is not None and v < meta["min"]:
            errors.error(f"{flag}: expected an integer >= {meta['min']}, found {v!r}")


def parse_args(cls, argv=None, description: str | None = None, prog: str | None = None):
    """``(cls instance, errors)`` from ``argv`` (default: ``sys.argv[1:]``): one
    ``--kebab-case`` option per dataclass field, parsed by `tyro <https://brentyi.github.io/tyro/>`_
    (help from each field's ``help`` metadata; ``--flag/--no-flag`` for booleans; ``None`` for an
    optional value), then each field's ``min`` and ``choices`` checked. ``errors.error(msg)``
    reports what the script checks itself, as argparse would."""
    import tyro

    prog = prog or Path(sys.argv[0]).name
    args = tyro.cli(cls, args=argv, prog=prog, description=description)
    errors = ArgErrors(prog)
    _check_field_values(args, errors)
    return args, errors


# ---- env construction ----------------------------------------------------------------------------

def split_targets(text: str) -> list[str]:
    """``"H2O,CH4"`` -> ``["H2O", "CH4"]``; with a ``;`` anywhere, ``;`` is the separator."""
    sep = ";" if ";" in text else ","
    return [t.strip() for t in text.split(sep) if t.strip()]


def env_kwargs(args) -> dict:
    """The ``gymnasium.make`` keyword arguments of ``args`` (train or evaluate arguments)."""
    if getattr(args, "targets", None):
        targets = split_targets(args.targets)
        if not targets:
            raise ValueError(f"--targets: expected a list like H2O,CH4, found {args.targets!r}")
    elif args.target:
        targets = [args.target]
    else:
        raise ValueError("pass --target T (or --targets T1,T2,... with --species)")
    decisions, iterations = args.decisions, args.iterations
    if getattr(args, "decide_at_moves", False):
        if decisions != 1:
            raise ValueError(f"--decide-at-moves sets the decisions (one per anchor move); drop "
                             f"--decisions {decisions}")
        decisions, iterations = "moves", None
    return {"target": targets if len(targets) > 1 else targets[0], "species": args.species,
            "iterations": iterations, "decisions": decisions,
            "max_bond": args.max_bond, "reward": args.reward, "early_stop": args.early_stop,
            **({"composition": args.composition} if getattr(args, "composition", None)
               else {})}



# ---- formatting helpers (shared by the learners and evaluate) -----------------------------------

def _formula_size(formula: str) -> int:
    from swarm_chem_env.chemistry import ELEMENT_RE

    return sum(int(n or 1) for _, n in ELEMENT_RE.findall(formula))


def census_features(census: dict, n_robots: int) -> dict:
    """Molecules, distinct formulas and the fraction of robots in molecules of a census."""
    n_mol = sum(census.values())
    in_mol = sum(c * _formula_size(f) for f, c in census.items())
    return {"molecules": float(n_mol), "formulas": float(len(census)),
            "robots_in_molecules": in_mol / n_robots if n_robots else 0.0}


def constraints_text(bound, orbitals, symbols) -> str:
    """``H:1[H1 O1] O:2[H2 O0]`` (per species: bound[capacities])."""
    if bound is None:
        return "-"
    from swarm_chem_env import Constraints

    return Constraints(bound, orbitals).text(symbols)


def census_text(census: dict) -> str:
    return ", ".join(f"{f}x{c}" for f, c in census.items()) or "-"

