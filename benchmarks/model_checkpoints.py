"""Molecules (mean ± 95 % t-interval) at fixed iterations over many seeds: the figures to compare
two versions of the model (e.g. before/after a change that moves trajectories but must not move
the physics).

    python benchmarks/model_checkpoints.py --seeds 16 --json > after.json
    PYTHONPATH=/path/to/old/checkout python benchmarks/model_checkpoints.py --seeds 16 --json

Runs each (experiment, seed) once to the last checkpoint, in a process pool.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy import stats

EXPERIMENTS = ("water", "methane", "polyamines", "oxocarbon")


def _run(job):
    from swarm_chem_env import Simulator

    name, seed, checkpoints = job
    sim = Simulator(name, seed=seed)
    res = sim.run(max(checkpoints))
    col = res.columns.index("molecules")
    return name, seed, [int(res.metrics[c - 1, col]) for c in checkpoints]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--checkpoints", default="500,1000,2000,5000")
    ap.add_argument("--experiments", default=",".join(EXPERIMENTS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    cps = [int(c) for c in args.checkpoints.split(",")]
    jobs = [(e, args.first_seed + k, cps) for e in args.experiments.split(",")
            for k in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_run, jobs))
    out = {"checkpoints": cps, "seeds": args.seeds, "experiments": {}}
    for e in args.experiments.split(","):
        m = np.array([r[2] for r in rows if r[0] == e], float)
        mean = m.mean(axis=0)
        half = stats.t.ppf(0.975, len(m) - 1) * m.std(axis=0, ddof=1) / np.sqrt(len(m))
        out["experiments"][e] = {"mean": mean.round(3).tolist(), "ci95": half.round(3).tolist(),
                                 "runs": m.astype(int).tolist()}
        cells = (f"{c:>5d}: {a:6.2f} ± {h:4.2f}" for c, a, h in zip(cps, mean, half, strict=True))
        print(f"{e:11s} " + "  ".join(cells), file=sys.stderr)
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
