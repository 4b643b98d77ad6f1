"""What the bridge-design benchmarks share (``benchmarks/bridge_design.py`` and
``benchmarks/bridge_reconnect.py``): the paper's bridge constraints, the designed distances,
the run of a moves swarm window by window, and the rate intervals of their tables."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .intervals import clopper_pearson

__all__ = ["PAPER", "NONE", "DISTANCES", "DISSOLVE_S", "moves_sim", "nearest", "rate_interval",
           "anchor_distances"]

#: the paper's bridge constraints (spec §5): O-like [O 2, C 1, anchor 0]/2, C-like [O 2, C 0,
#: anchor 1]/2, anchor [O 1, C 1, anchor 0]/1
PAPER = {"bound": [2, 2, 1], "orbitals": [[2, 1, 0], [2, 0, 1], [1, 1, 0]]}
NONE = {"bound": [1, 1, 1], "orbitals": [[0, 0, 0]] * 3}  # nothing bonds
#: the anchor distances (metres) the bridge designs are made for, per preset
DISTANCES = {"bridge": (0.5, 1.0, 1.5, 2.0, 2.5, 3.0), "bridge-real": (0.5, 0.75, 1.0, 1.25)}
#: seconds of no bonds at each move in the ``switch+dissolve`` variant
DISSOLVE_S = 2.0


def moves_sim(cfg, seed: int, events, phases: Sequence[dict], dissolve_s: float):
    """Run one moves run window by window (each window's setting applied at its start, after
    ``dissolve_s`` seconds of no bonds at each move); returns the checks (the bridge probe)
    and the state at the end of every window."""
    from ..design.bridge import CHECK, run_bridge
    from ..design.canonical import canonical
    from ..simulator import Simulator

    dt = cfg.world.dt
    counts = [s.count for s in cfg.species]
    sim = Simulator(cfg, seed=seed)
    probe, ends = None, []
    for e, phase in zip(events, phases, strict=True):
        n = e.end - e.start
        if e.is_move and dissolve_s > 0:
            k = min(n, round(dissolve_s / dt))
            b, o = canonical(NONE["bound"], NONE["orbitals"], counts)
            sim.set_constraints(bound=b, orbitals=o)
            probe = run_bridge(sim, k, CHECK, probe)
            n -= k
        if n:
            b, o = canonical(phase["bound"], phase["orbitals"], counts)
            sim.set_constraints(bound=b, orbitals=o)
            probe = run_bridge(sim, n, CHECK, probe)
        ends.append(sim.state.copy())
    return probe, ends


def nearest(ds: Sequence[float], d: float) -> float:
    """The designed distance of ``ds`` nearest ``d`` (the smaller one on a tie)."""
    return min(ds, key=lambda x: (abs(x - d), x))


def rate_interval(k: int, n: int) -> tuple[float, float]:
    """The Clopper–Pearson 95 % interval of ``k`` of ``n`` runs (``nan`` bounds for none)."""
    if n == 0:
        return (math.nan, math.nan)
    iv = clopper_pearson(k, n, 0.95)
    return (iv.low, iv.high)


def anchor_distances(preset: str) -> list[float]:
    """The anchors' distance in each window of the preset's moves run (launch places first)."""
    import numpy as np

    from ..configs import load_config

    cfg = load_config(preset)
    p = [np.array(x, float) for x in cfg.anchor_positions]
    out = [float(np.linalg.norm(p[0] - p[1]))]
    for m in cfg.anchor_schedule:
        p[m.anchor] = np.array(m.position, float)
        out.append(float(np.linalg.norm(p[0] - p[1])))
    return out
