"""Pinned trajectories: the same seed gives the same bits, on every machine and through every refactor.

A hash covers the positions, velocities, species, the valid entries of every bond list (so it
does not depend on the width of the bond-slot padding), the saturation flags and the step
counter. The hashes were re-pinned once, when the transcendentals moved to
:mod:`swarm_chem_env.physics.fixedmath` (issue 13: the earlier pins, taken on an AVX-512 machine,
held there only, because numpy's AVX-512 exp/log built other ziggurat tables). They hold under
every CPU-dispatch switch: ``python tests/dispatch_knobs.py`` runs this file under each.
The Gazebo and real-robot bridges (differential drive: atan2, sin, cos; polygon walls sensed by
rays) are pinned too, and so are the three 3-D presets (the cube's disc wall term, the 3-D grid).
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from swarm_chem_env import Simulator

STEPS = 1500
GOLDEN_1500 = {  # preset -> state hash after 1500 iterations with seed 1
    "bridge": "e9f48340ba076953f8711fb9133dd879a9f6f55dbee309fbdd9b175b1df36621",
    "bridge-numerical": "79849075b62f64eda7f24e102fb3fc8451b1c4c58073c24dc2607247b913c0b1",
    "bridge-real": "49e78c88369961a4aa46643ae0be3eee8d61b7997065c957aed84769d472eb45",
    "methane": "93600169311607a248553c1168671288b0a1a4863a56f1e1d5f1aeab83c20af8",
    "oxocarbon": "6b997c00018ead0a730a856fc4a0b7047daa6979bda33d1ca3f09c3d13766fb7",
    "polyamines": "4694bdf44bbb52c682d70d42728ef6bd4cb132f90736cc16732b3492c1991079",
    "water": "fe6025bba158f06446a024bc973043c364b372d24bfa4165cdd4daddd36633b4",
}
STEPS_3D = 500  # a 3-D step costs 3x a 2-D one once the blobs form; 500 iterations cover them
GOLDEN_3D_500 = {  # 3-D (world.dim 3, issue 30): pinned when added; the 2-D pins did not move
    "methane-3d": "f1ec0e72279ec6199788c19cff36dcf20a2ce4d91d70694923af0e9d8ce5953f",
    "polyamines-3d": "5c037f276f826526ca9f8214d73b7cb3e464f768879813af8c8c7b8a6fc6cd7c",
    "water-3d": "0f89914344d5f72ddaf5c1849873893a656696f82e2dcc2c1b7eed91d72a0f8d",
}
WATER_20000 = {
    "hash": "84998bf0fd2b157489a8542b4c1d2eafd8269c05dd4fd3d3b98c5ad856ffb280",
    "final": {"iteration": 19999, "velocity_error": 0.1324309437758776, "remaining_bonds": 0,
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


@pytest.mark.parametrize("preset", sorted(GOLDEN_3D_500))
def test_3d_preset_state_after_500_steps_is_pinned(preset):
    sim = Simulator(preset, seed=1)
    sim.run(STEPS_3D)
    assert state_hash(sim.state) == GOLDEN_3D_500[preset]


@pytest.mark.heavy
def test_water_seed_1_after_20000_steps_is_pinned():
    sim = Simulator("water", seed=1)
    result = sim.run(20000)
    assert result.final == WATER_20000["final"]
    assert result.census == WATER_20000["census"]
    assert state_hash(sim.state) == WATER_20000["hash"]
