"""Bridge targets for inverse design: anchors linked through one bonded path, scored over a run.

The paper's application (Sec. IV-C) is a temporary structure — a chain of robots between two
anchor robots. A :class:`~.targets.BridgeTarget` (``"bridge:1.5"``, ``"bridge-real:0.8"``,
``"bridge:moves"``) names the swarm (the Gazebo or the real-robot bridge preset, physics
unchanged: potentials, gains, sensing and kinematics are the authors') and where its anchors are;
the design methods choose the bond constraints, as for molecules.

* :func:`bridge_swarm` builds the swarm: the preset with ``max_bond`` room for designed
  capacities and, for ``bridge:D``, its two anchors fixed ``D`` metres apart on a horizontal line
  through the arena's centre (:func:`anchor_places`; the preset's moves dropped). ``bridge:moves``
  keeps the preset's own places and moves (:data:`~swarm_chem_env.configs.presets.BRIDGE_MOVES`).
* A run is **checked** every :data:`CHECK` iterations (0.1 s at the presets' dt): ``connected``
  (a path of mutual bonds through at least one robot links anchor 0 and anchor 1; a direct
  anchor–anchor bond spans nothing and does not count) and ``reach`` = clip(1 − gap / d, 0,
  1), where d is the anchors' distance and gap the smallest distance between a robot of anchor
  0's mutual-bond component and one of anchor 1's (:func:`bridge_probe`; 0 once connected).
* Its scores (:func:`score_checks`): ``exact`` = the fraction of checks connected (how long the
  bridge stands), ``graded`` = the mean over checks of 1 where connected and reach / 2 where
  not (the arms' progress towards each other, for learners). Both are in [0, 1], exact <= graded.
  ``details``: the first connected time (s, or None), connected at the end, and the robots on
  the anchor-to-anchor path at the end.

:func:`run_bridge_episodes` is :func:`~.swarm.run_episodes` for bridge targets (one
:class:`~swarm_chem_env.Simulator` per episode, compiled chunks between the checks); the search
baselines, ``BondDesign``'s sibling env ``swarm_chem_env/BridgeDesign-v0`` and the learners in
``train/`` reach it through ``run_episodes`` and :func:`~.swarm.design_swarm` unchanged.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numba
import numpy as np

from .._checks import check_int
from ..configs import load_config
from ..configs.schema import SwarmConfig
from ..metrics import anchor_path_kernel, mutual_bond
from .canonical import action_id
from .episodes import EpisodeResult, canonical_tasks
from .targets import BridgeTarget

__all__ = ["CHECK", "DESIGNED_RULES", "BridgeProbe", "anchor_places", "bridge_probe",
           "bridge_reach", "check_bridge",
           "bridge_swarm", "designed_rules", "max_distance", "run_bridge", "run_bridge_episodes",
           "score_checks"]

#: iterations between two connection checks (0.1 s at the presets' dt = 0.01 s)
CHECK = 10


def _walls(config: SwarmConfig) -> np.ndarray:
    w = config.world
    if w.walls:
        return np.array(w.walls[0], float)
    h = w.half_width
    return np.array([(-h, -h), (h, -h), (h, h), (-h, h)], float)


def _centre_and_width(config: SwarmConfig) -> tuple[tuple[float, float], float]:
    """The arena's centre (the mean of its outer wall's vertices) and its free width along the
    horizontal line through it, inside the anchors' safe distance from the walls."""
    v = _walls(config)
    cx, cy = v.mean(axis=0)
    xs = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):  # where y = cy crosses each wall
        if (a[1] - cy) * (b[1] - cy) <= 0 and a[1] != b[1]:
            xs.append(a[0] + (cy - a[1]) * (b[0] - a[0]) / (b[1] - a[1]))
    anchor_r = max(s.radius for s in config.species if s.anchor)
    margin = config.world.safezone + anchor_r
    return (float(cx), float(cy)), float(max(xs) - min(xs) - 2 * margin)


def max_distance(config) -> float:
    """The largest anchor distance :func:`anchor_places` allows in this arena: its free width
    along the line through its centre, less the safe zone and an anchor's radius at each end."""
    return _centre_and_width(load_config(config))[1]


def anchor_places(config, distance: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Anchor 0 and anchor 1 ``distance`` metres apart, on the horizontal line through the
    arena's centre, symmetric about it."""
    config = load_config(config)
    (cx, cy), width = _centre_and_width(config)
    d = float(distance)
    if not (math.isfinite(d) and 0 < d <= width + 1e-12):
        raise ValueError(f"bridge: expected an anchor distance in (0, {width:.3g}] m for the "
                         f"{config.name} arena (its free width), found {distance!r}; fix: pick "
                         f"a shorter distance")
    return ((cx - d / 2, cy), (cx + d / 2, cy))


def bridge_swarm(target: BridgeTarget, max_bond: int = 4) -> SwarmConfig:
    """The swarm of a bridge target (see the module docstring)."""
    base = load_config(target.preset)
    max_bond = check_int("max_bond", max_bond, min=2)
    if target.moves:
        return dataclasses.replace(base, max_bond=max_bond, name=f"{base.name}:moves")
    return dataclasses.replace(base, anchor_schedule=(), max_bond=max_bond,
                               anchor_positions=anchor_places(base, target.distance),
                               name=f"{base.name}:{target.distance:g}")


@numba.njit(cache=True)
def bridge_probe(bonds, bond_counts, positions, a, b):
    """``(connected, gap)``: whether a path of mutual bonds through at least one other robot
    links robots ``a`` and ``b`` (a direct a–b bond is not a bridge: anchors bonded to each
    other span nothing), and the smallest distance between a member of a's component and one
    of b's over those bonds (0.0 when connected)."""
    n = bonds.shape[0]
    S = bonds.shape[1]
    comp = np.full(n, -1, np.int64)
    queue = np.empty(n, np.int64)
    for label in range(2):
        root = a if label == 0 else b
        if comp[root] >= 0:
            return True, 0.0
        comp[root] = label
        queue[0] = root
        head, tail = 0, 1
        while head < tail:
            u = queue[head]
            head += 1
            for k in range(S):
                for q in range(bond_counts[u, k]):
                    v = bonds[u, k, q]
                    if comp[v] == label or (u == a and v == b) or (u == b and v == a):
                        continue
                    if not mutual_bond(bonds, bond_counts, u, v):
                        continue
                    if comp[v] >= 0:  # reached the other component: connected
                        return True, 0.0
                    comp[v] = label
                    queue[tail] = v
                    tail += 1
    gap = np.inf
    for i in range(n):
        if comp[i] != 0:
            continue
        for j in range(n):
            if comp[j] == 1:
                dx = positions[i, 0] - positions[j, 0]
                dy = positions[i, 1] - positions[j, 1]
                gap = min(gap, math.sqrt(dx * dx + dy * dy))
    return False, gap


@dataclasses.dataclass(frozen=True)
class BridgeProbe:
    """The checks of one run: ``connected`` (k,) bool and ``reach`` (k,) in [0, 1] at
    iterations ``CHECK, 2·CHECK, ...`` (the last one at the run's end), with ``dt``."""

    connected: np.ndarray
    reach: np.ndarray
    dt: float
    every: int
    chain_end: int

    @property
    def first_connected_s(self) -> float | None:
        hit = np.flatnonzero(self.connected)
        return None if hit.size == 0 else float((hit[0] + 1) * self.every * self.dt)


def score_checks(probe: BridgeProbe) -> tuple[float, float]:
    """``(exact, graded)`` of a run's checks (see the module docstring)."""
    c = probe.connected
    if c.size == 0:
        return 0.0, 0.0
    exact = float(c.mean())
    graded = float(np.where(c, 1.0, 0.5 * probe.reach).mean())
    return exact, max(exact, graded)


def bridge_reach(connected: bool, gap: float, distance: float) -> float:
    """The arms' reach, the bridge's graded figure (the one formula): 1 while the anchors are
    connected, else 1 − gap / distance (at least 0; 0 for anchors that coincide)."""
    if connected:
        return 1.0
    return max(0.0, 1.0 - gap / distance) if distance > 0 else 0.0


def check_bridge(sim) -> tuple[bool, float]:
    """``(connected, reach)`` of ``sim``'s swarm now (its first two anchors)."""
    st = sim.state
    a0, a1 = sim.anchor_ids[:2]
    connected, gap = bridge_probe(st.bonds, st.bond_counts, st.positions, a0, a1)
    d = float(np.hypot(*(st.positions[a0] - st.positions[a1])))
    return bool(connected), bridge_reach(connected, gap, d)


def run_bridge(sim, iterations: int, every: int = CHECK, probe: BridgeProbe | None = None
               ) -> BridgeProbe:
    """Advance ``sim`` ``iterations`` iterations (compiled chunks between the checks, every
    ``every``) and return the checks, appended to ``probe``'s when given (a run over several
    decisions)."""
    iterations = check_int("iterations", iterations, min=1)
    every = check_int("every", every, min=1)
    con, reach = [], []
    t = 0
    while t < iterations:
        k = min(every, iterations - t)
        sim.advance(k, python_metrics=False)
        t += k
        c, r = check_bridge(sim)
        con.append(c)
        reach.append(r)
    st = sim.state
    a0, a1 = sim.anchor_ids[:2]
    chain = max(0, int(anchor_path_kernel(st.bonds, st.bond_counts, a0, a1)))
    con_a, reach_a = np.array(con, bool), np.array(reach, float)
    if probe is not None:
        con_a = np.concatenate([probe.connected, con_a])
        reach_a = np.concatenate([probe.reach, reach_a])
    return BridgeProbe(con_a, reach_a, sim.config.world.dt, every, chain)


def probe_details(probe: BridgeProbe) -> dict:
    """The per-run figures an :class:`~.episodes.EpisodeResult` carries in ``details``."""
    return {"first_connected_s": probe.first_connected_s,
            "connected_end": bool(probe.connected[-1]) if probe.connected.size else False,
            "chain_end": int(probe.chain_end)}


def run_bridge_episodes(config: SwarmConfig, target: BridgeTarget, tasks, *, iterations: int,
                        early_stop: int | None = None, check_every: int = CHECK) -> list:
    """:func:`~.swarm.run_episodes` for a bridge target: every ``(bound, orbitals, seed)`` of
    ``tasks`` run for ``iterations`` iterations and scored on its checks."""
    from ..simulator import Simulator

    if early_stop is not None:
        raise ValueError(f"early_stop: a bridge target ({target.spec!r}) runs every iteration "
                         f"(a bridge can break and re-form); pass early_stop=None")
    counts = [s.count for s in config.species]
    out = []
    sim = None
    for c, seed in canonical_tasks(tasks, counts):
        t0 = time.perf_counter()
        if sim is None:
            sim = Simulator(config, seed=seed)
        else:
            sim.reset(seed)
        sim.set_constraints(c)
        probe = run_bridge(sim, iterations, check_every)
        exact, graded = score_checks(probe)
        out.append(EpisodeResult(*c.key, action_id(c, config.max_bond), seed, int(iterations),
                                 exact, graded, sim.census(), time.perf_counter() - t0,
                                 probe_details(probe)))
    return out


#: The bridge constraints designed by ``benchmarks/bridge_design.py`` (table:
#: ``docs/results/bridge_design/distance.md``): per preset and anchor distance (m), canonical
#: ``(bound, orbitals)`` in type order (O-like, C-like, anchor) — of the paper's and the
#: designers' rules, the ones that connected within 200 s on the most of the 20 fresh seeds
#: (then the longest time connected). ``swarm-chem play`` applies them on demand.
Setting = tuple[tuple[int, ...], tuple[tuple[int, ...], ...]]  # (bound, orbitals)
DESIGNED_RULES: dict[str, dict[float, Setting]] = {
    "bridge": {
        # 0.5 m: tpe: 20/20 connected, 0.97 of the time
        0.5: ((2, 3, 4), ((2, 0, 2), (0, 0, 3), (3, 3, 1))),
        # 1.0 m: tpe: 20/20 connected, 0.49 of the time
        1.0: ((4, 4, 2), ((4, 1, 2), (3, 2, 4), (2, 2, 2))),
        # 1.5 m: tpe: 14/20 connected, 0.12 of the time
        1.5: ((3, 3, 2), ((3, 1, 3), (2, 0, 3), (2, 2, 1))),
        # 2.0 m: paper: 4/20 connected, 0.01 of the time
        2.0: ((2, 2, 1), ((2, 1, 0), (2, 0, 1), (1, 1, 0))),
        # 2.5 m: tpe: 2/20 connected, 0.00 of the time
        2.5: ((3, 3, 2), ((3, 1, 3), (3, 2, 3), (2, 2, 2))),
        # 3.0 m: paper: 1/20 connected, 0.01 of the time
        3.0: ((2, 2, 1), ((2, 1, 0), (2, 0, 1), (1, 1, 0))),
    },
    "bridge-real": {
        # 0.5 m: tpe: 20/20 connected, 0.98 of the time
        0.5: ((3, 2, 4), ((0, 0, 2), (0, 2, 2), (4, 2, 3))),
        # 0.75 m: rspg: 20/20 connected, 0.48 of the time
        0.75: ((3, 4, 2), ((0, 3, 3), (3, 4, 0), (2, 0, 1))),
        # 1.0 m: paper: 19/20 connected, 0.11 of the time
        1.0: ((2, 2, 1), ((2, 1, 0), (2, 0, 1), (1, 1, 0))),
        # 1.25 m: tpe: 20/20 connected, 0.08 of the time
        1.25: ((2, 4, 1), ((2, 2, 2), (2, 1, 3), (1, 1, 0))),
    },
}


def designed_rules(preset: str, distance: float):
    """``(bound, orbitals)`` of :data:`DESIGNED_RULES` for the designed distance nearest
    ``distance`` on ``preset`` (ties to the shorter)."""
    if preset not in DESIGNED_RULES:
        raise ValueError(f"designed_rules: expected a preset of {sorted(DESIGNED_RULES)}, found "
                         f"{preset!r}")
    table = DESIGNED_RULES[preset]
    near = min(table, key=lambda x: (abs(x - float(distance)), x))
    bound, orbitals = table[near]
    return np.array(bound, np.int64), np.array(orbitals, np.int64)
