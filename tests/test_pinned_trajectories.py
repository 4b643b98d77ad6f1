"""Pinned trajectories: the refactors must not change a single bit of any preset's run.

The golden hashes were taken from the code before the physics/configs/render layout move
(commit d07f509; the numerical-model bridge was the preset ``bridge`` then, now
``bridge-numerical``) and must stay equal through every later commit. A hash covers the positions,
velocities, species, the valid entries of every bond list (so it does not depend on the width
of the bond-slot padding), the saturation flags and the step counter.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from swarm_chem_env import Simulator

STEPS = 1500
GOLDEN_1500 = {  # preset -> state hash after 1500 iterations with seed 1
    "bridge-numerical": "19f3f217da69565fbf91d29d515c9041fce174325341fd04b8056dd7d692bba8",
    "methane": "c4a7a7fef91d013161af221c6bb0f49bcf599d679f15c8dde445c2d32c611859",
    "oxocarbon": "50e1a44bed3cdbd68f68618912fb9a4f39e9576bc1a23634f1654c68b5875599",
    "polyamines": "4cc2fd6b5d718751aa3b0faeffe8c5447a7014785af4b1872741e73d8889af85",
    "water": "5d4d1152235da0dda5c75f9b89b2969ad8e95534a45e0bc2466993b19fd73c5d",
}
WATER_20000 = {
    "hash": "1c338040216b2cc001afdbded8051d6fed3de5571848443e48c3a44182254121",
    "final": {"iteration": 19999, "velocity_error": 0.13243094377587772, "remaining_bonds": 0,
              "molecules": 60},
    "census": {"H2O": 60},
}


def state_hash(st) -> str:
    """sha256 of a state's dynamics-relevant content, independent of the bond-slot width."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(st.positions, np.float64).tobytes())
    h.update(np.ascontiguousarray(st.velocities, np.float64).tobytes())
    h.update(np.ascontiguousarray(st.species, np.int32).tobytes())
    counts = np.ascontiguousarray(st.bond_counts, np.int32)
    h.update(counts.tobytes())
    for i in range(st.bonds.shape[0]):
        for k in range(st.bonds.shape[1]):
            h.update(np.ascontiguousarray(st.bonds[i, k, :counts[i, k]], np.int32).tobytes())
    h.update(np.ascontiguousarray(st.bounded, bool).tobytes())
    h.update(np.array([st.step], np.int64).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("preset", sorted(GOLDEN_1500))
def test_preset_state_after_1500_steps_is_pinned(preset):
    sim = Simulator(preset, seed=1)
    sim.run(STEPS)
    assert state_hash(sim.state) == GOLDEN_1500[preset]


def test_water_seed_1_after_20000_steps_is_pinned():
    sim = Simulator("water", seed=1)
    result = sim.run(20000)
    assert result.final == WATER_20000["final"]
    assert result.census == WATER_20000["census"]
    assert state_hash(sim.state) == WATER_20000["hash"]
