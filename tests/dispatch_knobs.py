"""Run the pinned trajectories under every CPU-dispatch switch we know of; the hashes must not move.

    python tests/dispatch_knobs.py            # (make test-dispatch; CI runs it after make test)

The libraries a trajectory could touch pick their implementations at run time by CPU features:

=============================  =============================================================
switch                         what it changes
=============================  =============================================================
``GLIBC_TUNABLES``             ``glibc.cpu.hwcaps=-AVX2,-FMA,...``: libm's exp/log/sin/pow
                               take their SSE2 variants instead of the FMA ones (their last
                               bits differ: the probe below shows it on this machine)
``NPY_DISABLE_CPU_FEATURES``   numpy's dispatched loops (its AVX-512 / AVX2 exp, log, sin,
                               cos, sort) fall back to the baseline ones
``NUMBA_CPU_NAME=generic``     numba compiles for a generic x86-64 (SSE2) instead of the host
=============================  =============================================================

Each configuration runs ``tests/test_pinned_trajectories.py`` and ``tests/test_fixedmath.py``
in a fresh interpreter (and, for ``generic``, a numba cache of its own). Before that, a probe
hashes libm's and numpy's own exp/log/sin/cos/atan2/pow on 300 000 inputs under each
configuration, to show which switches really change the bits those libraries give on this
machine — i.e. that the pins hold because the simulator does not depend on them, not because
the switch did nothing. Exit status 1 if any pinned test fails under any configuration.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

PROBE = r"""
import hashlib, math, struct
import numpy as np
xs = np.random.default_rng(0).uniform(-20.0, 20.0, 300000)
lx = xs.tolist()
h = hashlib.sha256()
for f in (math.exp, math.sin, math.cos, math.atan, math.tan):
    h.update(struct.pack(f"{len(lx)}d", *map(f, lx)))
h.update(struct.pack(f"{len(lx)}d", *[math.log(abs(x) + 1e-3) for x in lx]))
h.update(struct.pack(f"{len(lx)}d", *[abs(x) ** 0.37 for x in lx]))
n = hashlib.sha256()
for a in (np.exp(xs), np.log(np.abs(xs) + 1e-3), np.sin(xs), np.cos(xs), np.arctan2(xs, 1.3),
          np.sort(np.round(xs, 1), kind="quicksort"), np.argsort(np.round(xs, 1))):
    n.update(np.ascontiguousarray(a).tobytes())
print(h.hexdigest()[:16], n.hexdigest()[:16])
"""


def _numpy_dispatch() -> list[str]:
    """numpy's dispatch targets this CPU has (what NPY_DISABLE_CPU_FEATURES may turn off)."""
    out = subprocess.run([sys.executable, "-c", (
        "from numpy._core._multiarray_umath import __cpu_dispatch__ as d, __cpu_features__ as f"
        "\nprint(' '.join(x for x in d if f.get(x)))")], capture_output=True, text=True)
    return out.stdout.split()


def configurations() -> dict[str, dict[str, str]]:
    hw = "glibc.cpu.hwcaps=-AVX512F,-AVX512DQ,-AVX2,-FMA,-FMA4,-AVX"
    cfgs = {"host (defaults)": {}, "glibc hwcaps off": {"GLIBC_TUNABLES": hw}}
    npy = _numpy_dispatch()
    if npy:
        cfgs["numpy dispatch off"] = {"NPY_DISABLE_CPU_FEATURES": " ".join(npy)}
    cfgs["numba generic"] = {"NUMBA_CPU_NAME": "generic"}
    cfgs["all switches"] = {"GLIBC_TUNABLES": hw, "NUMBA_CPU_NAME": "generic",
                            **({"NPY_DISABLE_CPU_FEATURES": " ".join(npy)} if npy else {})}
    return cfgs


def _env(extra: dict[str, str], cache: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("GLIBC_TUNABLES", "NPY_DISABLE_CPU_FEATURES", "NUMBA_CPU_NAME")}
    env.update(extra)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    return env


def main() -> int:
    cfgs = configurations()
    print("probe: hashes of libm's and numpy's own transcendentals under each switch")
    base = None
    for name, extra in cfgs.items():
        r = subprocess.run([sys.executable, "-c", PROBE], env=_env(extra, None),
                           capture_output=True, text=True, check=True)
        libm, npy = r.stdout.split()
        base = base or (libm, npy)
        moved = [w for w, a, b in (("libm", libm, base[0]), ("numpy", npy, base[1])) if a != b]
        print(f"  {name:22s} libm {libm}  numpy {npy}  "
              f"{'changes ' + ' and '.join(moved) if moved else 'same as host'}")

    tests = ["tests/test_pinned_trajectories.py", "tests/test_fixedmath.py"]
    with tempfile.TemporaryDirectory() as tmp:
        def run(item):
            name, extra = item
            cache = str(Path(tmp) / "generic") if "NUMBA_CPU_NAME" in extra else None
            r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                                "-p", "no:xdist", *tests], cwd=REPO, env=_env(extra, cache),
                               capture_output=True, text=True)
            return name, extra, r

        with ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(run, cfgs.items()))
    failed = 0
    print("\npinned trajectories and fixed-math grid under each switch")
    for name, extra, r in results:
        last = (r.stdout.strip().splitlines() or ["(no output)"])[-1]
        print(f"  {name:22s} {last}   {' '.join(f'{k}={v!r}' for k, v in extra.items())}")
        if r.returncode != 0:
            failed += 1
            print(r.stdout[-3000:], r.stderr[-2000:], sep="\n")
    print(f"\ndispatch switches: {len(results) - failed} of {len(results)} configurations give "
          "the pinned bits" + ("" if not failed else f"; {failed} do not"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
