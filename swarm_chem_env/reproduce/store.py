"""On-disk storage of a reproduction sweep: one directory per finished run, plus a manifest.

Layout under the sweep directory ``DIR``::

    DIR/manifest.json                      experiments, configs, seeds, steps, version, timing
    DIR/<experiment>/run_<r:03d>/
        metrics.csv.gz                     one row per iteration; header = the run's columns:
                                           iteration,velocity_error,remaining_bonds,molecules,
                                           then any added with register_metric
        final.json                         seed, steps, config, final metrics, census
        final_state.npz                    the final SwarmState and its config, written by
                                           swarm_chem_env.state.save_state (so `swarm-chem
                                           simulate --load-state` resumes it), plus radii,
                                           half_width, species_names (for Fig. 3)
        timing.json                        wall time and dates (never compared for equality)
    DIR/summary.csv, DIR/summary.md, DIR/fig_metrics.png, DIR/fig_snapshots.png

A run is written into ``DIR/<experiment>/.run_<r:03d>.tmp-<pid>`` and moved into place with one
``os.replace`` as the last step, so a ``run_<r>`` directory exists only when it is complete and an
interrupted sweep loses at most the runs in flight. Everything but ``timing.json`` is
byte-deterministic: gzip with ``mtime=0`` and no file name, JSON with sorted keys, and
``save_state``'s zip entries with a fixed date, so identical runs give identical files.
"""

from __future__ import annotations

import dataclasses
import gzip
import json
import os
import re
import shutil
import socket
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write, json_ready
from ..metrics import METRICS, metrics_csv
from ..state import SwarmState, save_state

__all__ = [
    "METRICS_FILE",
    "FINAL_FILE",
    "STATE_FILE",
    "TIMING_FILE",
    "MANIFEST_FILE",
    "ReproduceError",
    "RunsFailedError",
    "ExperimentRuns",
    "config_to_dict",
    "run_dir",
    "write_run",
    "write_metrics",
    "read_metrics",
    "read_metrics_table",
    "read_metrics_header",
    "read_final",
    "read_state",
    "check_existing",
    "clean_stale_tmp",
    "list_runs",
    "load_experiment",
    "read_manifest",
    "write_manifest",
    "write_json_atomic",
]

METRICS_FILE = "metrics.csv.gz"
FINAL_FILE = "final.json"
STATE_FILE = "final_state.npz"
TIMING_FILE = "timing.json"
MANIFEST_FILE = "manifest.json"

_RUN_RE = re.compile(r"^run_(\d+)$")
_TMP_RE = re.compile(r"^\.run_(\d+)\.tmp-(\d+)$")
_MANIFEST_TMP_RE = re.compile(r"^\.manifest\.json\.tmp-(\d+)$")


class ReproduceError(RuntimeError):
    """A sweep cannot proceed as asked; the message says what was found and how to fix it."""


class RunsFailedError(ReproduceError):
    """Some runs of a sweep raised; every other run is stored."""


# ---- serialisation helpers (numpy -> JSON: swarm_chem_env._io.json_ready) -----------------
def config_to_dict(config: Any) -> dict[str, Any]:
    """The config as JSON plain data (``config.to_dict()`` if it has one, else ``asdict``)."""
    if hasattr(config, "to_dict"):
        d = config.to_dict()
    elif dataclasses.is_dataclass(config) and not isinstance(config, type):
        d = dataclasses.asdict(config)
    elif isinstance(config, Mapping):
        d = dict(config)
    else:
        raise TypeError(f"cannot turn a {type(config).__name__} into a config dict")
    # A JSON round trip makes the stored form and a freshly computed one compare equal.
    return json.loads(json.dumps(json_ready(d), sort_keys=True))


def _dumps(obj: Any) -> str:
    return json.dumps(json_ready(obj), sort_keys=True, indent=2, allow_nan=True) + "\n"


def _write_text(path: Path, text: str) -> None:
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def write_json_atomic(path: Path, obj: Any) -> None:
    """Write JSON to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    atomic_write(path, _dumps(obj), tmp_name=f".{path.name}.tmp-{os.getpid()}")


def _header_problem(cols: tuple[str, ...]) -> str | None:
    """Why ``cols`` is not a metrics header (distinct identifiers, ``iteration`` first), or None.

    The names need not be registered now: a sweep may have stored a column added with
    ``register_metric`` in the process that ran it. :func:`load_experiment` requires the runs of
    one experiment to agree.
    """
    if not cols or cols[0] != "iteration":
        return "it does not start with 'iteration'"
    bad = [c for c in cols if not c.isidentifier()]
    if bad:
        return f"{bad} are not column names"
    dups = sorted({c for c in cols if cols.count(c) > 1})
    if dups:
        return f"{dups} appear more than once"
    return None


def _universal_columns() -> tuple[str, ...]:
    """The columns every swarm has (those without an ``applies`` condition)."""
    return tuple(c.name for c in METRICS if c.applies is None)


def write_metrics(path: Path, metrics: np.ndarray, columns: Sequence[str] | None = None) -> None:
    """``metrics`` (steps, len(columns)) -> gzip CSV with the header ``columns``, byte-identical
    for identical input (mtime 0). ``columns`` defaults to the columns of
    :data:`~swarm_chem_env.metrics.METRICS` every swarm has (pass the run's
    ``RunResult.columns``)."""
    cols = tuple(_universal_columns() if columns is None else columns)
    why = _header_problem(cols)
    if why:
        raise ValueError(f"columns: expected 'iteration' and then distinct metric names (e.g. "
                         f"{METRICS.names}), found {cols}: {why}")
    data = metrics_csv(metrics, cols).encode("ascii")
    with open(path, "wb") as fh:
        with gzip.GzipFile(filename="", mode="wb", fileobj=fh, mtime=0, compresslevel=6) as gz:
            gz.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def read_metrics_table(path: Path) -> tuple[tuple[str, ...], np.ndarray]:
    """``(columns, metrics)`` of one run: its header and its (steps, len(columns)) float64 array."""
    with gzip.open(path, "rt", encoding="ascii") as fh:
        cols = tuple(c.strip() for c in fh.readline().strip().split(","))
        why = _header_problem(cols)
        if why:
            raise ReproduceError(
                f"{path}: expected a metrics header 'iteration,<metric>,...' (e.g. "
                f"{','.join(METRICS.names)}), found {','.join(cols)!r}: {why}; delete that run "
                "directory and run the sweep again to recompute it (finished runs are skipped)"
            )
        m = np.loadtxt(fh, delimiter=",", dtype=np.float64, ndmin=2)
    if m.size and m.shape[1] != len(cols):
        raise ValueError(f"{len(cols)} columns in the header, {m.shape[1]} in the rows")
    return cols, m.reshape(-1, len(cols))


def read_metrics(path: Path) -> np.ndarray:
    """The (steps, columns) float64 metrics array of one run (:func:`read_metrics_table` without
    the header)."""
    return read_metrics_table(path)[1]


# ---- one run ---------------------------------------------------------------------------
def run_dir(out: str | Path, experiment: str, run: int) -> Path:
    """``DIR/<experiment>/run_<r:03d>``."""
    return Path(out) / experiment / f"run_{int(run):03d}"


def _tmp_dir(final: Path) -> Path:
    return final.parent / f".{final.name}.tmp-{os.getpid()}"


def write_run(
    final: Path,
    *,
    metrics: np.ndarray,
    summary: Mapping[str, Any],
    state: SwarmState,
    timing: Mapping[str, Any],
    config: Any = None,
    state_extra: Mapping[str, np.ndarray] | None = None,
    columns: Sequence[str] | None = None,
) -> Path:
    """Write one finished run atomically into the directory ``final`` (which must not exist).

    ``state`` (with ``config``, a ``SwarmConfig``, and the arrays ``state_extra``) goes to
    ``final_state.npz`` through :func:`swarm_chem_env.state.save_state`; ``columns`` names the
    columns of ``metrics`` (default: :data:`~swarm_chem_env.metrics.METRICS`' names).

    If another process completed the same run meanwhile (e.g. an orphaned worker of an
    interrupted sweep), its directory is kept when it records the same run, and ours dropped.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_dir(final)
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        write_metrics(tmp / METRICS_FILE, metrics, columns)
        _write_text(tmp / FINAL_FILE, _dumps(summary))
        save_state(state, tmp / STATE_FILE, config, extra=dict(state_extra or {}))
        _write_text(tmp / TIMING_FILE, _dumps(timing))
        try:
            os.replace(tmp, final)
        except OSError:
            if not final.is_dir():
                raise
            other = read_final(final)
            if other != json.loads(_dumps(summary)):
                raise ReproduceError(
                    f"{final} appeared while this run was being written and holds a different "
                    "result; is another sweep writing to the same --out directory?"
                ) from None
            shutil.rmtree(tmp)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def read_final(path: Path) -> dict[str, Any]:
    """``final.json`` of the run directory ``path``."""
    with open(Path(path) / FINAL_FILE, encoding="utf-8") as fh:
        return json.load(fh)


def read_state(path: Path) -> dict[str, np.ndarray]:
    """The arrays of ``final_state.npz`` in the run directory ``path``."""
    with np.load(Path(path) / STATE_FILE, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def read_metrics_header(path: Path) -> tuple[str, ...]:
    """The column names of one run's ``metrics.csv.gz`` (its first line only)."""
    with gzip.open(path, "rt", encoding="ascii") as fh:
        return tuple(c.strip() for c in fh.readline().strip().split(","))


def check_existing(path: Path, *, seed: int, steps: int, config: Mapping[str, Any],
                   columns: Sequence[str] | None = None) -> str | None:
    """``None`` if the complete run at ``path`` is the requested one, else why it is not.

    ``columns`` (e.g. :data:`~swarm_chem_env.metrics.METRICS`' names) also requires the stored
    metrics to have exactly those columns."""
    try:
        rec = read_final(path)
    except (OSError, ValueError) as exc:
        return f"its {FINAL_FILE} cannot be read ({exc})"
    diffs = []
    if rec.get("seed") != seed:
        diffs.append(f"seed {rec.get('seed')} (requested {seed})")
    if rec.get("steps") != steps:
        diffs.append(f"steps {rec.get('steps')} (requested {steps})")
    if rec.get("config") != config:
        stored = rec.get("config") or {}
        keys = sorted(
            k for k in set(stored) | set(config) if stored.get(k) != config.get(k)
        )
        diffs.append(f"a different config (differs in {keys})")
    if columns is not None and not diffs:
        try:
            stored_cols = read_metrics_header(Path(path) / METRICS_FILE)
        except (OSError, EOFError, ValueError, zlib.error) as exc:
            return f"its {METRICS_FILE} cannot be read ({exc})"
        if stored_cols != tuple(columns):
            diffs.append(f"the metric columns {','.join(stored_cols)} (requested "
                         f"{','.join(columns)}: metrics registered with register_metric differ)")
    return "; ".join(diffs) or None


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def clean_stale_tmp(out: str | Path, experiments: Iterable[str] | None = None) -> list[Path]:
    """Remove the temporary run directories that interrupted sweeps left behind.

    A ``.run_<r>.tmp-<pid>`` directory whose process is still alive on this host belongs to a
    run in flight (e.g. a worker of a sweep that is still going) and is left alone.
    """
    out = Path(out)
    if not out.is_dir():
        return []
    exps = list(experiments) if experiments is not None else [
        p.name for p in out.iterdir() if p.is_dir()
    ]
    removed = []
    for p in out.iterdir():
        m = _MANIFEST_TMP_RE.match(p.name)
        if m and p.is_file() and not _pid_alive(int(m.group(1))):
            p.unlink(missing_ok=True)
            removed.append(p)
    for exp in exps:
        d = out / exp
        if not d.is_dir():
            continue
        for p in d.iterdir():
            m = _TMP_RE.match(p.name)
            if m and p.is_dir() and not _pid_alive(int(m.group(2))):
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
    return removed


def list_runs(out: str | Path, experiment: str) -> list[tuple[int, Path]]:
    """The complete runs ``(r, path)`` of one experiment, by run index."""
    d = Path(out) / experiment
    if not d.is_dir():
        return []
    runs = []
    for p in d.iterdir():
        m = _RUN_RE.match(p.name)
        if m and p.is_dir():
            runs.append((int(m.group(1)), p))
    return sorted(runs)


@dataclass(frozen=True)
class ExperimentRuns:
    """The stored runs of one experiment, stacked."""

    experiment: str
    runs: tuple[int, ...]  # run indices r
    seeds: tuple[int, ...]  # seed of each run (S + r)
    steps: int
    metrics: np.ndarray  # (n_runs, steps, len(columns)) float64
    finals: tuple[dict[str, Any], ...]  # final.json of each run
    paths: tuple[Path, ...]
    columns: tuple[str, ...]  # the stored header, ``iteration`` first (the same for every run)

    @property
    def n_runs(self) -> int:
        return len(self.runs)

    def metric(self, name: str) -> np.ndarray:
        """(n_runs, steps) values of one stored column."""
        try:
            k = self.columns.index(name)
        except ValueError:
            raise KeyError(f"{self.experiment}: no stored metric {name!r}; its runs store "
                           f"{', '.join(self.columns)}") from None
        return self.metrics[:, :, k]

    column = metric  # the former name


def load_experiment(
    out: str | Path, experiment: str, runs: Sequence[int] | None = None
) -> ExperimentRuns:
    """Load the complete runs of ``experiment`` (all of them, or the indices ``runs``)."""
    found = dict(list_runs(out, experiment))
    if runs is None:
        idx = sorted(found)
    else:
        idx = sorted(set(int(r) for r in runs))
        missing = [r for r in idx if r not in found]
        if missing:
            raise ReproduceError(
                f"{Path(out) / experiment}: runs {missing} are missing; re-run the sweep "
                "(finished runs are skipped) or summarise the runs that exist"
            )
    if not idx:
        raise ReproduceError(
            f"{Path(out) / experiment}: expected stored runs (run_000/, ...), found none"
        )
    finals, mats, headers, paths = [], [], [], []
    for r in idx:
        p = found[r]
        try:
            finals.append(read_final(p))
            int(finals[-1]["seed"])
            cols, m = read_metrics_table(p / METRICS_FILE)
            headers.append(cols)
            mats.append(m)
        except ReproduceError:
            raise
        except (OSError, EOFError, ValueError, KeyError, TypeError, zlib.error) as exc:
            why = f"{FINAL_FILE} has no key {exc}" if isinstance(exc, KeyError) else (
                str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
            raise ReproduceError(
                f"{p}: this stored run cannot be read ({why}); delete that directory and run "
                "the sweep again to recompute it (finished runs are skipped)"
            ) from None
        paths.append(p)
    if len(set(headers)) != 1:
        by_header: dict[str, list[int]] = {}
        for r, h in zip(idx, headers, strict=True):
            by_header.setdefault(",".join(h), []).append(r)
        raise ReproduceError(
            f"{Path(out) / experiment}: runs store different metric columns {by_header} (a "
            "metric was registered with register_metric for some runs only); summarize the "
            "runs of one set (runs=...), or run them all again with `swarm-chem reproduce "
            "--overwrite`"
        )
    lengths = sorted({m.shape[0] for m in mats})
    if len(lengths) != 1:
        by_len = {
            n: [r for r, m in zip(idx, mats, strict=True) if m.shape[0] == n] for n in lengths
        }
        raise ReproduceError(
            f"{Path(out) / experiment}: runs have different numbers of steps {by_len}; "
            "keep one --steps per output directory"
        )
    return ExperimentRuns(
        experiment=experiment,
        runs=tuple(idx),
        seeds=tuple(int(f["seed"]) for f in finals),
        steps=lengths[0],
        metrics=np.stack(mats),
        finals=tuple(finals),
        paths=tuple(paths),
        columns=headers[0],
    )


# ---- manifest --------------------------------------------------------------------------
def read_manifest(out: str | Path) -> dict[str, Any] | None:
    """``DIR/manifest.json``, or ``None`` when there is none."""
    p = Path(out) / MANIFEST_FILE
    if not p.is_file():
        return None
    with open(p, encoding="utf-8") as fh:
        return json.load(fh)


def write_manifest(out: str | Path, manifest: Mapping[str, Any]) -> Path:
    p = Path(out) / MANIFEST_FILE
    write_json_atomic(p, manifest)
    return p


def host_info() -> dict[str, Any]:
    return {"host": socket.gethostname(), "pid": os.getpid(), "cpu_count": os.cpu_count()}
