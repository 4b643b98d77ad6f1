"""The swarm state: one dataclass, every field's shape and unit, saved to and loaded from
``.npz``."""

from __future__ import annotations

import io
import json
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._io import atomic_open
from .physics.constraints import Constraints

__all__ = ["load_constraints", "load_extra", "SwarmState", "StateFileError", "save_state",
           "load_state"]

STATE_FORMAT = 1


@dataclass
class SwarmState:
    """Everything that determines the future of a run (with the config and the seed).

    ``bonds``/``bond_counts``/``bounded`` are the partition computed at the last step (the one
    the neighbours will read as "previous" at the next step).
    """

    positions: np.ndarray  # (n, D) float64, metres (D = world.dim: 2, or 3)
    velocities: np.ndarray  # (n, D) float64, m/s (as stored; initial ones are not clipped)
    species: np.ndarray  # (n,) int32, type index into config.species
    bonds: np.ndarray  # (n, S, M) int32, bond lists per partner type, padded with -1
    bond_counts: np.ndarray  # (n, S) int32, valid entries per list
    bounded: np.ndarray  # (n,) bool, saturated: bond_counts.sum(1) == bound
    anchor: np.ndarray  # (n,) bool, frozen robots
    step: int = 0  # iterations done
    seed: int = 1
    # (n,) float64 rad in [−π, π): the heading of differential-drive robots (unused, 0, for
    # holonomic ones); None: zeros
    heading: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.heading is None:
            self.heading = np.zeros(np.shape(self.positions)[0])

    @property
    def n(self) -> int:
        return self.positions.shape[0]

    def copy(self) -> SwarmState:
        return SwarmState(*(np.array(getattr(self, f)) for f in _ARRAYS), step=self.step,
                          seed=self.seed, heading=np.array(self.heading))

    def equals(self, other: SwarmState) -> bool:
        """Bit-for-bit equality of every field."""
        return (self.step == other.step and self.seed == other.seed and all(
            np.array_equal(getattr(self, f), getattr(other, f)) for f in _ARRAYS + ("heading",)))


_ARRAYS = ("positions", "velocities", "species", "bonds", "bond_counts", "bounded", "anchor")


# Fixed date for the zip entries (the earliest a zip can hold), so that equal states give
# byte-identical files (``np.savez_compressed`` stamps the current time).
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)
#: the names the bond constraints in force are saved under (``save_state(constraints=)``)
CONSTRAINT_KEYS = ("constraint_orbitals", "constraint_bound")
_RESERVED = frozenset(("format", "step", "seed", "config", "heading", *_ARRAYS,
                       *CONSTRAINT_KEYS))
_HINT = "pass a file written by `swarm-chem simulate --save-state` or save_state()"


class StateFileError(ValueError):
    """A state file cannot be read as one; the one-line message names the file and the fix."""


def _write_npz(fh, arrays: dict[str, np.ndarray]) -> None:
    """Like ``np.savez_compressed``, with fixed entry dates and sorted names: deterministic."""
    with zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(arrays):
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asanyarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue())


def save_state(state: SwarmState, path: str | Path, config=None, *,
               extra: dict[str, np.ndarray] | None = None,
               constraints: Constraints | None = None) -> Path:
    """Write ``state`` (and the config it runs under, if given) to a compressed ``.npz``.

    The file is written to ``<path>.tmp``, synced and renamed onto ``path``, so ``path`` is
    either the old file or the complete new one. Equal inputs give byte-identical files.
    ``extra`` adds arrays under other names (e.g. drawing metadata); :func:`load_state` ignores
    them. ``constraints`` (a :class:`~swarm_chem_env.physics.constraints.Constraints`) are the
    bond constraints in force, read back by :func:`load_constraints`.
    """
    path = Path(path)
    extra = dict(extra or {})
    clash = sorted(_RESERVED & set(extra))
    if clash:
        raise ValueError(f"save_state extra: the names {clash} are the state's own; rename them")
    if constraints is not None:
        extra = {CONSTRAINT_KEYS[0]: constraints.orbitals, CONSTRAINT_KEYS[1]: constraints.bound,
                 **extra}
    if config is not None:
        extra["config"] = np.array(json.dumps(config.to_dict()))
    arrays = {"format": np.array(STATE_FORMAT), "step": np.array(state.step),
              "seed": np.array(state.seed), **{f: getattr(state, f) for f in _ARRAYS},
              "heading": np.asarray(state.heading, np.float64), **extra}
    with atomic_open(path, "wb") as fh:
        _write_npz(fh, arrays)
    return path


def _fail(path: Path, what: str, fix: str = _HINT) -> StateFileError:
    return StateFileError(f"state file {path}: {what}; {fix}")


def load_state(path: str | Path) -> tuple[SwarmState, dict | None]:
    """``(state, config_dict_or_None)`` from a file written by :func:`save_state`.

    Raises :class:`StateFileError` (a ``ValueError``) for anything that is not such a file:
    missing, a directory, unreadable, not an ``.npz``, fields missing or inconsistent.
    """
    path = Path(path)
    if path.is_dir():
        raise _fail(path, "is a directory, expected a .npz file")
    if not path.exists():
        raise _fail(path, "does not exist", "check the path")
    try:
        with open(path, "rb") as fh:
            head = fh.read(4)
    except OSError as exc:
        raise _fail(path, f"cannot be read ({exc.strerror or exc})", "check its permissions") \
            from None
    if not head:
        raise _fail(path, "is empty (0 bytes), expected a .npz state file")
    if not zipfile.is_zipfile(path):
        raise _fail(path, "is not a .npz file (not a complete zip archive)")
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            if not names & {"positions", "step"}:
                held = sorted(names)
                shown = ", ".join(held[:6]) + (", ..." if len(held) > 6 else "")
                raise _fail(path, f"holds no swarm state (its entries: {shown or 'none'}; a "
                                  f"state has {', '.join(_ARRAYS)}, step, seed)")
            missing = [f for f in (*_ARRAYS, "step", "seed") if f not in names]
            if missing:
                raise _fail(path, f"is missing the fields {', '.join(missing)} (a foreign or "
                                  "damaged file?)")
            fmt = int(z["format"]) if "format" in names else STATE_FORMAT
            if fmt != STATE_FORMAT:
                raise _fail(path, f"has state format {fmt}, this version reads {STATE_FORMAT}",
                            "save it again with this version")
            st = SwarmState(
                positions=z["positions"].astype(np.float64),
                velocities=z["velocities"].astype(np.float64),
                species=z["species"].astype(np.int32), bonds=z["bonds"].astype(np.int32),
                bond_counts=z["bond_counts"].astype(np.int32), bounded=z["bounded"].astype(bool),
                anchor=z["anchor"].astype(bool), step=int(z["step"]), seed=int(z["seed"]),
                heading=z["heading"].astype(np.float64) if "heading" in names else None)
            cfg = json.loads(str(z["config"])) if "config" in names else None
    except StateFileError:
        raise
    except (OSError, EOFError, ValueError, TypeError, KeyError, zipfile.BadZipFile,
            zlib.error) as exc:  # a corrupt member, a non-numeric field, bad config JSON
        kind = "corrupt compressed data" if isinstance(exc, zlib.error) else type(exc).__name__
        detail = str(exc).splitlines()[0] if str(exc) else ""
        raise _fail(path, f"is damaged or not a state file ({kind}: {detail})") from None
    _check_shapes(path, st)
    return st, cfg


def load_extra(path: str | Path, names) -> dict[str, np.ndarray]:
    """The ``extra`` arrays among ``names`` that a state file written by :func:`save_state`
    holds (absent ones are left out). Call after :func:`load_state` has accepted the file."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.array(z[k]) for k in names if k in z.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        raise _fail(path, f"is damaged ({type(exc).__name__}: {exc})") from None


def load_constraints(path: str | Path) -> Constraints | None:
    """The bond constraints a state file holds (``save_state(constraints=)``), None if it holds
    none; a :class:`StateFileError` if they are incomplete or malformed. Call after
    :func:`load_state` has accepted the file."""
    found = load_extra(path, CONSTRAINT_KEYS)
    if not found:
        return None
    if len(found) != len(CONSTRAINT_KEYS):
        missing = [k for k in CONSTRAINT_KEYS if k not in found]
        raise _fail(Path(path), f"holds only part of its bond constraints ({missing[0]} is "
                                f"missing)", "save it again with Simulator.save()")
    try:
        return Constraints(found["constraint_bound"], found["constraint_orbitals"])
    except ValueError as exc:
        raise _fail(Path(path), f"its bond constraints are malformed ({exc})",
                    "save it again with Simulator.save()") from None


def _check_shapes(path: Path, st: SwarmState) -> None:
    """Every field's shape consistent with n robots, S types and M bond slots."""
    pos, bonds = st.positions, st.bonds
    bad_pos = pos.ndim != 2 or pos.shape[1] not in (2, 3)
    if bad_pos or bonds.ndim != 3:
        bad = "positions" if bad_pos else "bonds"
        want = "(n, 2) or (n, 3)" if bad == "positions" else "(n, S, M)"
        raise _fail(path, f"field {bad} has shape {getattr(st, bad).shape}, expected {want}",
                    "the file is damaged; save the state again")
    n, s = pos.shape[0], bonds.shape[1]
    expect = {"velocities": pos.shape, "species": (n,), "bonds": (n, s, bonds.shape[2]),
              "bond_counts": (n, s), "bounded": (n,), "anchor": (n,), "heading": (n,)}
    for f, shp in expect.items():
        if getattr(st, f).shape != shp:
            raise _fail(path, f"field {f} has shape {getattr(st, f).shape}, expected {shp} "
                              f"(n = {n} robots, S = {s} types)",
                        "the file is damaged; save the state again")
