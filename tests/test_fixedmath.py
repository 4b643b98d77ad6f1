"""The fixed transcendentals: accurate against ``math`` over the ranges the simulator uses, the
compiled and pure-Python forms bit-identical, and the same bits as pinned here (a machine whose
arithmetic differed would fail the golden hash)."""

from __future__ import annotations

import hashlib
import math

import numba
import numpy as np
import pytest

from swarm_chem_env.physics import fixedmath as fm
from swarm_chem_env.physics import rng as rng_mod


def ulp_error(got, ref):
    got, ref = np.asarray(got, np.float64), np.asarray(ref, np.float64)
    return np.abs(got - ref) / np.spacing(np.abs(ref))


@numba.njit
def _apply1(f, xs):
    out = np.empty_like(xs)
    for i in range(xs.shape[0]):
        out[i] = f(xs[i])
    return out


@numba.njit
def _apply_atan2(ys, xs):
    out = np.empty_like(xs)
    for i in range(xs.shape[0]):
        out[i] = fm.atan2(ys[i], xs[i])
    return out


_G = np.random.default_rng(20261218)  # test inputs only (integer PCG64 + exact scaling)
CASES = {  # function, reference, inputs over the range used (and beyond)
    "exp ziggurat wedge [-8, 0]": (fm.exp, math.exp, _G.uniform(-8.0, 0.0, 40000)),
    "exp [-40, 40]": (fm.exp, math.exp, _G.uniform(-40.0, 40.0, 40000)),
    "log (0, 1]": (fm.log, math.log, _G.uniform(0.0, 1.0, 40000) + 2.0 ** -60),
    "log [1e-300, 1e300]": (fm.log, math.log, 10.0 ** _G.uniform(-300, 300, 40000)),
    "sin [-2pi, 2pi]": (fm.sin, math.sin, _G.uniform(-7.0, 7.0, 40000)),
    "cos [-2pi, 2pi]": (fm.cos, math.cos, _G.uniform(-7.0, 7.0, 40000)),
    "sin [-1e4, 1e4]": (fm.sin, math.sin, _G.uniform(-1e4, 1e4, 20000)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_within_two_ulp_of_math_and_compiled_equals_python(case):
    f, ref, xs = CASES[case]
    got = _apply1(f, xs)
    want = np.array([ref(x) for x in xs])
    assert ulp_error(got, want).max() <= 2.0
    assert np.array_equal(got, np.array([f.py_func(x) for x in xs]))


def test_atan2_within_two_ulp_of_math_in_every_octant_and_at_signed_zeros():
    ys = np.concatenate([_G.normal(size=40000), _G.normal(size=5000) * 1e-6])
    xs = np.concatenate([_G.normal(size=40000), _G.normal(size=5000)])
    got = _apply_atan2(ys, xs)
    want = np.array([math.atan2(y, x) for y, x in zip(ys, xs, strict=True)])
    assert ulp_error(got, want).max() <= 2.0
    for y in (0.0, -0.0, 1.0, -1.0):
        for x in (0.0, -0.0, 1.0, -1.0):
            a, b = fm.atan2(y, x), math.atan2(y, x)
            assert a == b and math.copysign(1.0, a) == math.copysign(1.0, b), (y, x)


def test_pure_python_log_equals_the_compiled_one():
    xs = np.concatenate([10.0 ** _G.uniform(-300, 300, 5000), [0.0, 1.0, math.inf, -1.0]])
    got = np.array([fm.log_py(x) for x in xs])
    assert np.array_equal(got, _apply1(fm.log, xs), equal_nan=True)


def test_special_values():
    assert fm.exp(0.0) == 1.0 and fm.exp(800.0) == math.inf and fm.exp(-800.0) == 0.0
    assert math.isnan(fm.exp(math.nan))
    assert fm.log(1.0) == 0.0 and fm.log(0.0) == -math.inf and math.isnan(fm.log(-1.0))
    assert fm.log(math.inf) == math.inf
    assert fm.sincos(0.0) == (0.0, 1.0)


# sha256 of the functions' bits on a fixed grid: any machine (CPU, libm, numpy, LLVM target)
# that gave other bits would fail here first, in milliseconds
GOLDEN_GRID = "c9cd9e11c2aae643808c33150047989e1f0a1a392cbf7b7aa8e5366dae7313a8"


def _grid_bytes() -> bytes:
    x = np.linspace(-7.0, 7.0, 4001)
    pos = np.linspace(1e-6, 50.0, 4001)
    parts = [_apply1(fm.exp, x), _apply1(fm.log, pos), _apply1(fm.sin, x), _apply1(fm.cos, x),
             _apply_atan2(x, x[::-1].copy()), rng_mod._ZX, rng_mod._ZR]
    return b"".join(np.ascontiguousarray(p, np.float64).tobytes() for p in parts)


def test_grid_and_ziggurat_tables_are_pinned():
    assert hashlib.sha256(_grid_bytes()).hexdigest() == GOLDEN_GRID
