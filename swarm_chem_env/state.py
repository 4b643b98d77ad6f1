"""The swarm state: one dataclass, every field's shape and unit, saved to and loaded from
``.npz``."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["SwarmState", "save_state", "load_state"]

STATE_FORMAT = 1


@dataclass
class SwarmState:
    """Everything that determines the future of a run (with the config and the seed).

    ``bonds``/``bond_counts``/``bounded`` are the partition computed at the last step (the one
    the neighbours will read as "previous" at the next step).
    """

    positions: np.ndarray  # (n, 2) float64, metres
    velocities: np.ndarray  # (n, 2) float64, m/s (as stored; initial ones are not clipped)
    species: np.ndarray  # (n,) int32, type index into config.species
    bonds: np.ndarray  # (n, S, M) int32, bond lists per partner type, padded with -1
    bond_counts: np.ndarray  # (n, S) int32, valid entries per list
    bounded: np.ndarray  # (n,) bool, saturated: bond_counts.sum(1) == bound
    anchor: np.ndarray  # (n,) bool, frozen robots
    step: int = 0  # iterations done
    seed: int = 1

    @property
    def n(self) -> int:
        return self.positions.shape[0]

    def copy(self) -> SwarmState:
        return SwarmState(*(np.array(getattr(self, f)) for f in _ARRAYS), step=self.step,
                          seed=self.seed)

    def equals(self, other: SwarmState) -> bool:
        """Bit-for-bit equality of every field."""
        return (self.step == other.step and self.seed == other.seed and all(
            np.array_equal(getattr(self, f), getattr(other, f)) for f in _ARRAYS))


_ARRAYS = ("positions", "velocities", "species", "bonds", "bond_counts", "bounded", "anchor")


def save_state(state: SwarmState, path: str | Path, config=None) -> Path:
    """Write ``state`` (and the config it runs under, if given) to a compressed ``.npz``."""
    path = Path(path)
    extra = {"config": np.array(json.dumps(config.to_dict()))} if config is not None else {}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, format=np.array(STATE_FORMAT), step=np.array(state.step),
                            seed=np.array(state.seed),
                            **{f: getattr(state, f) for f in _ARRAYS}, **extra)
    tmp.replace(path)
    return path


def load_state(path: str | Path) -> tuple[SwarmState, dict | None]:
    """``(state, config_dict_or_None)`` from a file written by :func:`save_state`."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"state file {str(path)!r} does not exist")
    with np.load(path, allow_pickle=False) as z:
        missing = [f for f in _ARRAYS + ("step", "seed") if f not in z]
        if missing:
            raise ValueError(f"state file {str(path)!r}: expected fields {list(_ARRAYS)}, "
                             f"missing {missing}")
        st = SwarmState(
            positions=z["positions"].astype(np.float64), velocities=z["velocities"].astype(
                np.float64), species=z["species"].astype(np.int32),
            bonds=z["bonds"].astype(np.int32), bond_counts=z["bond_counts"].astype(np.int32),
            bounded=z["bounded"].astype(bool), anchor=z["anchor"].astype(bool),
            step=int(z["step"]), seed=int(z["seed"]))
        cfg = json.loads(str(z["config"])) if "config" in z else None
    return st, cfg
