"""A bridge on demand: ``bridge`` typed in the play window.

The designed bridge constraints (:data:`swarm_chem_env.design.bridge.DESIGNED_RULES`, found by
``benchmarks/bridge_design.py`` per anchor distance) are applied to the swarm on screen at once,
for the distance between its two anchors now, and again whenever a dragged anchor takes that
distance nearer another designed distance. No search runs: the table is the design's result.
"""

from __future__ import annotations

import numpy as np

from ..design.bridge import DESIGNED_RULES, bridge_probe, bridge_reach, designed_rules
from ..design.targets import BridgeTarget
from ..physics.constraints import Constraints

__all__ = ["BridgeDemand", "BridgeScore", "bridge_score", "is_bridge_request"]

#: the species the designed rules are for, in type order (the bridge presets')
_SPECIES = ("o_like", "c_like", "anchor")


def is_bridge_request(text: str) -> bool:
    """Whether typed ``text`` asks for a bridge (``bridge``, any case)."""
    return text.strip().lower() == "bridge"


class BridgeScore:
    """The panel's figures for a bridge: ``exact`` 1.0 while connected, ``graded`` the reach
    (1 − gap / distance; 1 while connected), ``chain`` the robots on the anchor path."""

    def __init__(self, connected: bool, reach: float, chain: int):
        self.exact = 1.0 if connected else 0.0
        self.graded = float(reach)
        self.chain = int(chain)
        self.connected = bool(connected)


def bridge_score(sim) -> BridgeScore:
    """The bridge figures of ``sim``'s swarm now: its first two anchors connected through
    mutual bonds, the arms' reach, the robots on the anchor path."""
    from ..metrics import anchor_path_kernel

    st = sim.state
    a, b = (int(x) for x in sim.anchor_ids[:2])
    connected, gap = bridge_probe(st.bonds, st.bond_counts, st.positions, a, b)
    d = float(np.hypot(*(st.positions[a] - st.positions[b])))
    reach = bridge_reach(connected, gap, d)
    chain = max(0, int(anchor_path_kernel(st.bonds, st.bond_counts, a, b)))
    return BridgeScore(bool(connected), reach, chain)


class BridgeDemand:
    """The bridge request of the swarm on screen (see the module docstring). Raises
    ``ValueError`` (one line: what is wrong, what to do) for a swarm it cannot serve."""

    def __init__(self, sim):
        c = sim.config
        if tuple(c.species_names) != _SPECIES:
            raise ValueError(f"bridge: the designed rules are for the bridge swarms' species "
                             f"{list(_SPECIES)}, this swarm has {list(c.species_names)}; play "
                             f"'bridge' or 'bridge-real'")
        if sim.anchor_ids.size != 2:
            raise ValueError(f"bridge: expected 2 anchors on screen, found "
                             f"{sim.anchor_ids.size}; add or remove anchors (shift+click)")
        self.preset = "bridge-real" if c.name.startswith("bridge-real") else "bridge"
        self.applied: float | None = None  # the designed distance whose rules are in force

    def distance(self, sim) -> float:
        p = sim.state.positions[sim.anchor_ids]
        return float(np.hypot(*(p[0] - p[1])))

    @property
    def target(self) -> BridgeTarget:
        """The bridge target of the rules in force (after the first :meth:`update`)."""
        return BridgeTarget(self.preset, self.applied)

    def update(self, sim) -> tuple[float, Constraints] | None:
        """``(designed distance, constraints)`` to apply when the anchors' distance now has
        another nearest designed distance than the rules in force (None: keep them)."""
        d = self.distance(sim)
        near = min(DESIGNED_RULES[self.preset], key=lambda x: (abs(x - d), x))
        if near == self.applied:
            return None
        self.applied = near
        return near, Constraints(*designed_rules(self.preset, d))
