"""One design episode's record, and the one loop that runs episodes to their end.

:class:`EpisodeResult` is what every episode gives (a swarm run under one canonical setting,
scored on a target); :func:`advance_batch` runs a batch of swarms
(:class:`~swarm_chem_env.SwarmBatch`) up to a number of iterations, each stopping early once
saturated and unchanged (``early_stop``). A :class:`~swarm_chem_env.Simulator` runs through the
same loop as a batch of one (:func:`advance_episode`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..physics.constraints import Constraints
from .canonical import canonical

__all__ = ["EpisodeResult", "advance_batch", "advance_episode", "canonical_tasks"]


@dataclass(frozen=True)
class EpisodeResult:
    """One swarm run under one canonical setting, scored on a target."""

    bound: tuple[int, ...]
    orbitals: tuple[tuple[int, ...], ...]
    class_id: int
    seed: int
    iterations: int  # simulated iterations actually run (early stop may cut them)
    exact: float
    graded: float
    census: dict
    wall_time: float
    #: target-specific figures (a bridge: first connected time, connected at the end, chain)
    details: dict = dataclasses.field(default_factory=dict)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def constraints(self) -> Constraints:
        """The canonical setting run, as one :class:`~swarm_chem_env.Constraints`."""
        return Constraints(self.bound, self.orbitals)


def canonical_tasks(tasks, counts) -> list[tuple[Constraints, int]]:
    """``(canonical setting, seed)`` of each task ``(bound, orbitals, seed)`` or
    ``(Constraints, seed)``: every setting checked and canonicalised once."""
    out = []
    for task in tasks:
        c = task[0] if len(task) == 2 else Constraints(task[0], task[1])
        out.append((canonical(c, counts), int(task[-1])))
    return out


def advance_batch(batch, iterations: int, early_stop: int | None, check_every: int,
                  active: np.ndarray | None = None) -> np.ndarray:
    """Step every swarm of ``batch`` (or those ``active``; a stopped swarm is frozen while the
    others go on) up to ``iterations`` times, in compiled chunks between the early-stop checks;
    returns the iterations each ran (0: inactive).

    ``early_stop=w`` stops a swarm once every robot has been saturated and its census unchanged
    for w iterations (checked every ``check_every``); ``None`` runs every iteration. ``batch``
    is a :class:`~swarm_chem_env.SwarmBatch` or anything with its ``size``, ``advance(k,
    active)``, ``bounded`` and ``census(b)`` (:func:`advance_episode`'s batch of one).
    """
    B = batch.size
    active = np.ones(B, bool) if active is None else np.array(active, bool)
    done = np.where(active, iterations, 0)
    if not active.any():
        return done
    if early_stop is None:
        batch.advance(iterations, active)
        return done
    stable_since = [None] * B
    last = [None] * B
    t = 0
    while t < iterations and active.any():
        k = min(check_every - t % check_every, iterations - t)
        batch.advance(k, active)
        t += k
        if t % check_every:
            continue
        for b in np.flatnonzero(active):
            now = batch.census(b) if batch.bounded[b].all() else None
            if now is not None and now == last[b]:
                if stable_since[b] is not None and t - stable_since[b] >= early_stop:
                    done[b] = t
                    active[b] = False
            else:
                stable_since[b] = t if now is not None else None
            last[b] = now
    return done


class _OneSwarm:
    """A :class:`~swarm_chem_env.Simulator` as the batch of one :func:`advance_batch` runs."""

    size = 1

    def __init__(self, sim):
        self.sim = sim

    def advance(self, k: int, active) -> None:
        if active[0]:
            self.sim.advance(k)

    @property
    def bounded(self) -> tuple[np.ndarray]:
        return (self.sim.state.bounded,)

    def census(self, b: int) -> dict:
        return self.sim.census()


def advance_episode(sim, iterations: int, early_stop: int | None, check_every: int) -> int:
    """:func:`advance_batch` for one simulator: step ``sim`` up to ``iterations`` times;
    returns the iterations run."""
    return int(advance_batch(_OneSwarm(sim), iterations, early_stop, check_every)[0])
