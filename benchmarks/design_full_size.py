"""Score bond constraints on a design target at a larger swarm: fresh seeds, a 95 % interval.

    python benchmarks/design_full_size.py --target C2H8N2 \\
        --species hydrogen=120,nitrogen=30,carbon=30 --iterations 20000 --seeds 4 \\
        --bound '[1, 3, 4]' --orbitals '[[1, 1, 1], [1, 1, 1], [3, 1, 0]]'

Episode k starts from seed 10 000 + k (the design benchmarks' fresh seeds); the episodes run
as one compiled batch per worker. Prints one line per seed, then one JSON object: the mean
graded and exact scores with their 95 % t-intervals, and the target molecules per run
(``exact`` × robots / target size).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import multiprocessing  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402


def _episodes(job):
    from swarm_chem_env.design.swarm import design_swarm, run_episodes

    cfg = design_swarm(job["target"], job["species"])
    res = run_episodes(cfg, job["target"], [(job["bound"], job["orbitals"], s)
                                            for s in job["seeds"]], iterations=job["iterations"])
    return [(r.seed, r.graded, r.exact, r.census) for r in res]


def main(argv=None) -> dict:
    from scipy import stats

    from swarm_chem_env.design.canonical import canonical
    from swarm_chem_env.design.swarm import design_swarm
    from swarm_chem_env.design.targets import parse_target

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", required=True)
    ap.add_argument("--species", required=True)
    ap.add_argument("--bound", required=True, help="JSON list, one bound per species")
    ap.add_argument("--orbitals", required=True, help="JSON S x S list of capacities")
    ap.add_argument("--iterations", type=int, default=20000)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    try:
        bound, orbitals = json.loads(args.bound), json.loads(args.orbitals)
        cfg = design_swarm(args.target, args.species)
        size = parse_target(args.target, cfg.symbols).size
        canonical(bound, orbitals, [sp.count for sp in cfg.species])  # checks the setting
    except (ValueError, json.JSONDecodeError) as exc:
        ap.error(str(exc))
    seeds = [10_000 + k for k in range(args.seeds)]
    parts = [seeds[w::args.workers] for w in range(args.workers) if seeds[w::args.workers]]
    jobs = [{"target": args.target, "species": args.species, "bound": bound,
             "orbitals": orbitals, "iterations": args.iterations, "seeds": p} for p in parts]
    with ProcessPoolExecutor(len(jobs), mp_context=multiprocessing.get_context("spawn")) as ex:
        rows = sorted(r for part in ex.map(_episodes, jobs) for r in part)
    for seed, g, x, census in rows:
        print(f"seed {seed}: graded {g:.3f}  exact {x:.3f}  {census}", flush=True)
    g = np.array([r[1] for r in rows])
    x = np.array([r[2] for r in rows])

    def ci(a):
        return 0.0 if len(a) < 2 else float(stats.t.ppf(0.975, len(a) - 1) * a.std(ddof=1)
                                            / math.sqrt(len(a)))

    out = {"target": args.target, "species": args.species, "bound": bound,
           "orbitals": orbitals, "iterations": args.iterations, "seeds": seeds,
           "graded": float(g.mean()), "graded_ci95": ci(g), "exact": float(x.mean()),
           "exact_ci95": ci(x), "molecules": float(x.mean() * cfg.n_robots / size),
           "molecules_possible": cfg.n_robots // size}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
