"""The counter-based draws: the uniforms are splitmix64's bits (checked against a pure-Python
splitmix64), and the sampler's two-pass normals give the bits of the one-at-a-time ziggurat,
its rare rejected variates included."""

from __future__ import annotations

import numpy as np

from swarm_chem_env.physics.rng import fill_normals, normal, robot_key, uniform

_ZIG_R = 3.442619855899  # the ziggurat's base: values beyond it come from its slow path only
_MASK = (1 << 64) - 1
_GAMMA = 0x9E3779B97F4A7C15


def _mix_py(z: int) -> int:
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def _uniform_py(key: int, draw: int) -> float:
    """uniform(key, draw) in Python integers: splitmix64, then the top 53 bits times 2⁻⁵³."""
    x = _mix_py((key + (draw + 1) * _GAMMA) & _MASK)
    return (x >> 11) * 2.0 ** -53


def test_uniform_is_splitmix64_top_53_bits_exactly():
    for key in (0, 1, 2 ** 63, _MASK, int(robot_key(7, 2, 123, 5))):
        for d in (0, 1, 2, 99, 2 ** 20):
            assert uniform(np.uint64(key), d) == _uniform_py(key, d)


def test_fill_normals_gives_the_bits_of_normal_including_the_rejected_variates():
    out, bits = np.empty(200), np.empty(200, np.uint64)
    tails = 0
    for robot in range(60):
        key = np.uint64(robot_key(3, 2, 41, robot))
        fill_normals(key, out, bits)
        ref = np.array([normal(key, d) for d in range(200)])
        np.testing.assert_array_equal(out, ref)
        tails += int(np.count_nonzero(np.abs(out) > _ZIG_R))
    assert tails > 0  # the slow path (tails and wedges, ~2.8 % of the variates) ran too
