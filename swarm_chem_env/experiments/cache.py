"""Job caches: a finished job's result stored beside its description, read back when the same
job runs again, from any checkout.

A job is a JSON-ready dict (what to run, and where its files go). Paths in it are stored
*portable* (:func:`portable`): relative to the repository root when they lie inside the
checkout, so a job written in one checkout is the same job in a clone elsewhere, and a relative
``--out`` typed from another folder names the same job as the absolute one. :func:`cached`
reads ``path`` back when the job stored there equals the job asked for, runs it otherwise, and
refuses (:class:`StaleCacheError`) to overwrite a file that holds a *different* job: a changed
setting must not silently replace a committed result.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["REPO", "portable", "resolve", "cached", "read_cached", "StaleCacheError",
           "repo_root"]


def repo_root() -> Path:
    """The checkout this package runs from (the folder above ``swarm_chem_env/``)."""
    return Path(__file__).resolve().parents[2]


REPO = repo_root()


class StaleCacheError(RuntimeError):
    """A cache file that holds another job than the one asked for."""


def portable(path, root: Path | None = None) -> str:
    """``path`` as a job stores it: relative to ``root`` (default: the repository root,
    POSIX separators) when it lies inside it, else absolute. Relative input is taken from the
    current folder first."""
    root = Path(root if root is not None else REPO).resolve()
    p = Path(os.path.abspath(Path(path).expanduser()))
    try:
        return p.relative_to(root).as_posix() or "."
    except ValueError:
        return str(p)


def resolve(path, root: Path | None = None) -> Path:
    """The real location of a portable path (:func:`portable`): relative ones from ``root``
    (default: the repository root)."""
    p = Path(path)
    return p if p.is_absolute() else Path(root if root is not None else REPO) / p


def read_cached(path, job: dict) -> dict | None:
    """The result stored at ``path`` for ``job``; ``None`` when there is none. A file holding
    another job raises :class:`StaleCacheError`."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        old = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise StaleCacheError(f"{path}: expected a job file (JSON with a 'job' entry), found "
                              f"unreadable JSON ({exc}); fix: delete it to run the job "
                              "again") from exc
    found = old.get("job") if isinstance(old, dict) else None
    if found == job:
        return old
    diff = sorted(k for k in set(job) | set(found or {})
                  if (found or {}).get(k) != job.get(k))
    raise StaleCacheError(
        f"{path}: expected the result of job {_short(job)}, found one of {_short(found)} "
        f"(differs in {diff}); fix: run into another --out, or delete {path} to run the job "
        "again")


def cached(path, job: dict, fn: Callable[[dict], dict]) -> dict:
    """``{"job": job, **fn(job)}``, stored at ``path``; read back instead when ``path`` already
    holds the result of the same ``job`` (equal JSON content). Raises
    :class:`StaleCacheError` when ``path`` holds another job's result."""
    path = Path(path)
    old = read_cached(path, job)
    if old is not None:
        return old
    res = {"job": job, **fn(job)}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(res))
    os.replace(tmp, path)
    return res


def _short(job) -> str:
    s = json.dumps(job, sort_keys=True)
    return s if len(s) <= 200 else s[:197] + "..."
