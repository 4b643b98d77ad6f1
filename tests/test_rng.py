"""The counter-based draws: their vectorised loops give the bits of the one-at-a-time functions
(and of a pure-Python splitmix64), so the speed work on them left every trajectory as it was."""

from __future__ import annotations

import math

import numba
import numpy as np

from swarm_chem_env.physics import fixedmath as fm
from swarm_chem_env.physics.rng import (
    fill_neg_log_uniforms,
    fill_normals,
    neg_log_inplace,
    normal,
    robot_key,
    uniform,
)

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
    rejected = 0
    for robot in range(60):
        key = np.uint64(robot_key(3, 2, 41, robot))
        fill_normals(key, out, bits)
        ref = np.array([normal(key, d) for d in range(200)])
        np.testing.assert_array_equal(out, ref)
        rejected += int(np.count_nonzero(bits))
    assert 150 < rejected < 600  # ~2.8 % of 12000 variates leave the fast path: both paths ran


def test_fill_neg_log_uniforms_is_neg_log_inplace_of_the_uniforms():
    out = np.empty(101)
    for robot in range(20):
        key = np.uint64(robot_key(5, 2, 9, robot))
        fill_neg_log_uniforms(key, out)
        u = np.array([uniform(key, d) for d in range(101)])
        ref = np.empty(101)
        neg_log_inplace(u.copy(), ref, np.empty(101, np.int64), 1)
        np.testing.assert_array_equal(out[1:], ref[1:])


def test_neg_log_unit_matches_the_array_form_and_libm():
    g = np.random.default_rng(0)
    u = np.concatenate([g.random(5000), [1.0, 0.5, 2.0 ** -53, 2.0 ** -1022, 1.0 - 2.0 ** -53,
                                          math.sqrt(0.5), math.nextafter(math.sqrt(0.5), 1.0),
                                          math.sqrt(2.0) / 4]])
    u = u[u > 0]
    one = np.array([fm.neg_log_unit(x) for x in u])
    ref = np.empty(len(u))
    neg_log_inplace(u.copy(), ref, np.empty(len(u), np.int64), 0)
    np.testing.assert_array_equal(one, ref)
    np.testing.assert_allclose(one, -np.log(u), rtol=1e-15, atol=0)
    assert [fm.neg_log_unit.py_func(x) for x in u[:200]] == one[:200].tolist()


@numba.njit
def _casts(x):
    b = fm.float_bits(x)
    return b, fm.bits_float(b)


def test_bit_casts_round_trip_compiled_and_in_python():
    for x in (0.0, -0.0, 1.0, -2.5, 2.0 ** -1074, float.fromhex("0x1.fffffffffffffp+1023")):
        b, back = _casts(x)
        assert b == fm.float_bits(x) == int(np.float64(x).view(np.int64))
        assert back == fm.bits_float(b) == x
        assert math.copysign(1.0, back) == math.copysign(1.0, x)
