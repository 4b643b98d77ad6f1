"""Speed of the core simulator (built-in GRF–MH controller), one thread.

Prints, for the water preset (180 robots): ms/step and steps/s early (iterations 0–500) and at
steady state (after a warm-up, default 5000 steps, when the swarm has gathered into one blob),
with the default float32 pair terms and, from the same state, with ``precision="float64"``;
the per-robot-step cost at 180, 1000 and 10000 robots at the same density (arena scaled); the
pair-energy evaluations per step; and the one-time JIT compile time (measured in a fresh
process with an empty numba cache). ``--json`` prints all figures as one JSON object as the
last line.

    python benchmarks/bench_step.py            # full run, about 2 minutes
    python benchmarks/bench_step.py --quick    # shorter warm-up and sizes, for a smoke check
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env import Simulator, load_config  # noqa: E402
from swarm_chem_env.experiments.timing import timed  # noqa: E402


def scaled_water(n: int):
    """Water at the preset's density: 2/3 H, 1/3 O, arena half-width scaled by sqrt(n/180)."""
    cfg = load_config("water")
    h = (2 * n) // 3
    return cfg.with_counts(hydrogen=h, oxygen=n - h).replace(
        half_width=cfg.world.half_width * math.sqrt(n / 180.0))


def compile_time() -> dict:
    code = ("import time; t=time.perf_counter(); from swarm_chem_env import Simulator; "
            "s=Simulator('water', seed=1); s.step(); t1=time.perf_counter(); s.step(); "
            "print(t1-t)")
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                    text=True, check=True).stdout.split()[-1])
        warm = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                    text=True, check=True).stdout.split()[-1])
    return {"jit_compile_s": cold, "cached_start_s": warm}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warmup", type=int, default=5000, help="steps before the steady state")
    ap.add_argument("--steady", type=int, default=2000, help="steady-state steps timed")
    ap.add_argument("--quick", action="store_true", help="short warm-up, sizes 180 and 1000")
    ap.add_argument("--no-compile", action="store_true", help="skip the JIT compile timing")
    ap.add_argument("--json", action="store_true", help="print one JSON object last")
    ap.add_argument("--sizes", default=None,
                    help="robot counts of the per-robot-step cost, e.g. 180,10000,100000 "
                         "(default 180,1000,10000; --quick 180,1000)")
    args = ap.parse_args()
    if args.quick:
        args.warmup, args.steady = 1000, 500
    out: dict = {"machine_threads": 1, "numba_threads": os.environ["NUMBA_NUM_THREADS"]}
    if not args.no_compile:
        out.update(compile_time())

    sim = Simulator("water", seed=1)
    sim.step()  # load compiled kernels
    sim.reset(1)
    early = timed(sim, 500)
    out["early_ms_per_step"] = 1e3 * early / 500
    out["early_steps_per_s"] = 500 / early
    timed(sim, max(args.warmup - 500, 0))
    s = sim.sense()
    nbrs = np.diff(s.nbr_start)
    out["steady_mean_neighbours"] = float(nbrs.mean())
    out["steady_pair_evals_per_step"] = int(nbrs.sum() * (sim.config.controller.mh_iterations + 1))
    best = min(timed(sim, args.steady // 4) for _ in range(4))
    out["steady_ms_per_step"] = 1e3 * best / (args.steady // 4)
    out["steady_steps_per_s"] = (args.steady // 4) / best
    out["steady_ns_per_pair_eval"] = 1e9 * best / (args.steady // 4) / out[
        "steady_pair_evals_per_step"]
    m = sim.metrics()
    out["steady_molecules"] = m.molecules
    # the same steady state with float64 pair terms (precision="float64"; default float32)
    sim64 = Simulator(load_config("water", precision="float64"), seed=1)
    sim64.set_state(copy.deepcopy(sim.state))
    timed(sim64, 50)
    best64 = min(timed(sim64, args.steady // 4) for _ in range(4))
    out["steady_float64_ms_per_step"] = 1e3 * best64 / (args.steady // 4)
    out["steady_float64_steps_per_s"] = (args.steady // 4) / best64

    sizes = (180, 1000) if args.quick else (180, 1000, 10000)
    if args.sizes:
        try:
            sizes = tuple(int(x) for x in args.sizes.split(",") if x.strip())
        except ValueError:
            ap.error(f"--sizes: expected comma-separated robot counts, found {args.sizes!r}")
        if not sizes or sizes[0] != 180 or min(sizes) < 3:
            ap.error(f"--sizes: expected counts >= 3 starting with 180 (the reference), found "
                     f"{args.sizes!r}")
    per_robot = {}
    for n in sizes:
        sz = Simulator(scaled_water(n), seed=1)
        sz.step()
        timed(sz, 300)  # leave the random start behind
        k = max(50, 60000 // n)
        dt = min(timed(sz, k) for _ in range(2))
        per_robot[n] = 1e6 * dt / k / n
    out["us_per_robot_step"] = {str(n): v for n, v in per_robot.items()}
    out["cost_ratio_largest_vs_180"] = per_robot[sizes[-1]] / per_robot[180]

    if "jit_compile_s" in out:
        print(f"JIT compile (fresh cache)       {out['jit_compile_s']:8.2f} s"
              f"   (cached start {out['cached_start_s']:.2f} s)")
    print(f"water 180, early (it 0-500)     {out['early_ms_per_step']:8.3f} ms/step "
          f"{out['early_steps_per_s']:8.0f} steps/s")
    print(f"water 180, steady (after {args.warmup})  {out['steady_ms_per_step']:8.3f} ms/step "
          f"{out['steady_steps_per_s']:8.0f} steps/s   ({out['steady_mean_neighbours']:.1f} "
          f"neighbours, {out['steady_pair_evals_per_step']} pair evals/step: "
          f"{out['steady_ns_per_pair_eval']:.2f} ns of step time per eval)")
    print(f"  same state, float64 pair terms {out['steady_float64_ms_per_step']:8.3f} ms/step "
          f"{out['steady_float64_steps_per_s']:8.0f} steps/s   (precision='float64')")
    for n, v in per_robot.items():
        print(f"per robot-step, {n:6d} robots    {v:8.3f} us")
    print(f"cost ratio {sizes[-1]} vs 180 robots  {out['cost_ratio_largest_vs_180']:8.2f}")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
