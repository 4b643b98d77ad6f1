"""Cost per robot-step of a 3-D swarm against the same swarm in 2-D, one thread.

For each size (default 180 and 10 000 robots) it builds water at the presets' density in 2-D
(the square scaled by √(n/180)) and in 3-D (the cube of ``half_width_3d(n)``, the 2-D
neighbour density carried over), runs each past its random start (``--warmup`` steps), and
times ``k`` steps twice, keeping the faster; it prints µs per robot-step, the mean neighbours
within λ at the timed state and the ns of step time per pair evaluation (neighbours × the 101
candidates), which says whether a 3-D step costs more because a 3-D neighbourhood holds more
robots or because each of them costs more. The 2-D and 3-D swarms take turns, so both see the
same load. ``--json`` prints every figure as one JSON object last.

    python benchmarks/bench_3d.py                    # 180 and 10 000 robots, a few minutes
    python benchmarks/bench_3d.py --sizes 180 --warmup 100 --steps 50    # a smoke check
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env import Simulator, load_config  # noqa: E402
from swarm_chem_env.configs.presets import half_width_3d, in_3d  # noqa: E402
from swarm_chem_env.experiments.timing import timed  # noqa: E402


def water_at(n: int, dim: int):
    """Water of n robots (2/3 H, 1/3 O) at the presets' density, in 2-D or in 3-D."""
    cfg = load_config("water")
    h = (2 * n) // 3
    cfg = cfg.with_counts(hydrogen=h, oxygen=n - h)
    if dim == 2:
        return cfg.replace(half_width=cfg.world.half_width * math.sqrt(n / 180.0))
    c3 = in_3d(cfg)
    return dataclasses.replace(c3, world=dataclasses.replace(c3.world,
                                                             half_width=half_width_3d(n)))


def measure(sim: Simulator, k: int) -> dict:
    """µs per robot-step (best of two k-step timings), neighbours, ns per pair evaluation."""
    best = min(timed(sim, k) for _ in range(2))
    s = sim.sense()
    nb = float(np.diff(s.nbr_start).mean())
    evals = nb * sim.n * (sim.config.controller.mh_iterations + 1)
    return {"us_per_robot_step": 1e6 * best / k / sim.n, "mean_neighbours": nb,
            "ns_per_pair_eval": 1e9 * best / k / evals if evals else float("nan"),
            "molecules": sim.metrics().molecules}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="180,10000", help="robot counts (comma-separated)")
    ap.add_argument("--warmup", type=int, default=1000,
                    help="steps before timing at 180 robots (scaled down for larger swarms)")
    ap.add_argument("--steps", type=int, default=400,
                    help="steps per timing at 180 robots (scaled down for larger swarms)")
    ap.add_argument("--json", action="store_true", help="print one JSON object last")
    args = ap.parse_args()
    try:
        sizes = [int(x) for x in args.sizes.split(",") if x.strip()]
    except ValueError:
        ap.error(f"--sizes: expected comma-separated robot counts, found {args.sizes!r}")
    if not sizes or min(sizes) < 3:
        ap.error(f"--sizes: expected robot counts >= 3, found {args.sizes!r}")
    out: dict = {"threads": 1, "sizes": {}}
    for n in sizes:
        scale = max(1, n // 180)
        warm = max(20, args.warmup // scale)
        k = max(10, args.steps // scale)
        sims = {d: Simulator(water_at(n, d), seed=1) for d in (2, 3)}
        for d in (2, 3):  # compile / load, then leave the random start behind, alternately
            sims[d].step()
        for _ in range(4):
            for d in (2, 3):
                timed(sims[d], warm // 4)
        row = {f"{d}d": measure(sims[d], k) for d in (2, 3)}
        row["ratio_3d_vs_2d"] = row["3d"]["us_per_robot_step"] / row["2d"]["us_per_robot_step"]
        row["warmup_steps"], row["timed_steps"] = warm, k
        out["sizes"][str(n)] = row
        for d in ("2d", "3d"):
            r = row[d]
            print(f"{n:6d} robots {d}: {r['us_per_robot_step']:8.2f} us per robot-step   "
                  f"{r['mean_neighbours']:6.1f} neighbours   {r['ns_per_pair_eval']:6.2f} ns "
                  f"per pair eval   ({r['molecules']} molecules after {warm + 1} steps)")
        print(f"{n:6d} robots 3-D / 2-D cost per robot-step: {row['ratio_3d_vs_2d']:.2f}")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
