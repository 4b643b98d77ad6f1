"""Output paths checked before any work starts, so a bad path fails at once, not after a run.

:func:`check_writable_file` and :func:`check_writable_dir` create missing parent directories (as
the writers would), then prove the location writable by creating and removing a probe file
there. Whatever is wrong raises one :class:`OutputPathError` whose one-line message names the
path, says what is wrong and how to fix it. Used by ``swarm-chem simulate`` (``--csv``,
``--save-state``), ``swarm-chem reproduce`` (``--out``, figures, video) and ``summarize``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, Any

__all__ = ["OutputPathError", "check_writable_file", "check_writable_dir", "atomic_open",
           "atomic_write", "json_ready", "show_progress"]


def json_ready(obj: Any) -> Any:
    """JSON-ready plain data, the one numpy -> JSON rule: mappings -> dicts with str keys,
    tuples -> lists, numpy arrays and scalars -> Python values, paths -> str."""
    import numpy as np

    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def show_progress(progress: bool | None = None) -> bool:
    """Whether to draw a progress bar: ``progress`` when given; by default only on a terminal
    (stderr is a TTY) and never under CI (``$CI`` set). The one rule every command uses."""
    if progress is not None:
        return bool(progress)
    return sys.stderr.isatty() and not os.environ.get("CI")


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", *, tmp_name: str | None = None) -> Iterator[IO]:
    """Open a temporary file beside ``path`` (``<name>.tmp``, or ``tmp_name``) for writing;
    on a clean exit it is flushed, synced and renamed onto ``path``, so ``path`` is either
    the old file or the whole new one. On any error the temporary file is removed and the
    error propagates. ``mode``: ``"w"`` (UTF-8 text, ``\\n`` newlines) or ``"wb"``."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode: expected 'w' or 'wb', found {mode!r}")
    path = Path(path)
    tmp = path.with_name(tmp_name or path.name + ".tmp")
    try:
        kw = {} if mode == "wb" else {"encoding": "utf-8", "newline": "\n"}
        with open(tmp, mode, **kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write(path, data: str | bytes, *, tmp_name: str | None = None) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` through :func:`atomic_open`."""
    with atomic_open(path, "wb" if isinstance(data, bytes) else "w", tmp_name=tmp_name) as fh:
        fh.write(data)
    return Path(path)


class OutputPathError(ValueError):
    """An output path cannot be written; the message names it, why, and how to fix it."""


def _label(what: str, path: Path) -> str:
    return f"{what} {path}" if what else str(path)


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _make_dir(d: Path, what: str, path: Path) -> None:
    """Create ``d`` (and its parents), or raise OutputPathError naming the obstacle."""
    if d.is_dir():
        return
    for a in (d, *d.parents):  # the nearest existing ancestor: is it a directory?
        if a.exists() or a.is_symlink():
            if not a.is_dir():
                raise OutputPathError(f"{_label(what, path)}: {a} is a file, not a directory; "
                                      "choose another path")
            break
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputPathError(f"{_label(what, path)}: cannot create the directory {d} "
                              f"({_why(exc)}); choose a writable location") from None


def _probe(d: Path, what: str, path: Path) -> None:
    """Create and remove a file in ``d``: the one test that covers permissions, ACLs and
    read-only filesystems alike (``os.access`` says yes to root)."""
    try:
        fd, name = tempfile.mkstemp(dir=d, prefix=".swarm-chem-probe-")
    except OSError as exc:
        raise OutputPathError(f"{_label(what, path)}: cannot write in {d} ({_why(exc)}); "
                              "choose a writable location") from None
    os.close(fd)
    os.unlink(name)


def check_writable_file(path: str | Path, what: str = "", *, example: str | None = None) -> Path:
    """Make sure a file can be written at ``path`` (creating its parent directories); return it.

    ``what`` names the path in the message, e.g. ``"--csv"``; ``example`` is a file name
    suggested when ``path`` is a directory. An existing file is fine (it will be replaced); a
    directory at ``path`` is not.
    """
    path = Path(path)
    if path.is_dir():
        fix = (f"give a file path, e.g. {path / example}" if example
               else "move it away or choose another path")
        raise OutputPathError(f"{_label(what, path)}: is a directory, expected a file; {fix}")
    _make_dir(path.parent, what, path)
    _probe(path.parent, what, path)
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputPathError(f"{_label(what, path)}: the existing file is read-only; remove it "
                              "or choose another path")
    return path


def check_writable_dir(path: str | Path, what: str = "") -> Path:
    """Make sure ``path`` is (or can be created as) a writable directory; create it; return it."""
    path = Path(path)
    if (path.exists() or path.is_symlink()) and not path.is_dir():
        raise OutputPathError(f"{_label(what, path)}: is a file, expected a directory; "
                              "choose another path")
    _make_dir(path, what, path)
    _probe(path, what, path)
    return path


def _sigterm_to_interrupt(signum, frame):  # noqa: ARG001
    raise KeyboardInterrupt


def catch_sigterm():
    """Turn SIGTERM into KeyboardInterrupt (so a killed sweep or search stops its workers and
    keeps what it finished); returns the previous handler for :func:`restore_sigterm`, or None
    where signals cannot be set (not the main thread)."""
    import signal

    try:
        return signal.signal(signal.SIGTERM, _sigterm_to_interrupt)
    except ValueError:  # not the main thread
        return None


def restore_sigterm(old) -> None:
    """Put back the handler :func:`catch_sigterm` replaced."""
    if old is not None:
        import signal

        signal.signal(signal.SIGTERM, old)
