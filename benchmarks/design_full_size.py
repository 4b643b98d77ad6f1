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
import multiprocessing  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

#: fresh-seed evaluations start here (training and search runs use other seeds)
EVAL_SEED0 = 10_000


def fresh_seed_episodes(target, species, bound, orbitals, seeds, iterations):
    """``[(seed, graded, exact, census)]`` of the setting on each seed, as one compiled batch."""
    from swarm_chem_env.design.swarm import design_swarm, run_episodes

    cfg = design_swarm(target, species)
    res = run_episodes(cfg, target, [(bound, orbitals, s) for s in seeds],
                       iterations=iterations)
    return [(r.seed, r.graded, r.exact, r.census) for r in res]


def scores(rows) -> dict:
    """Mean graded and exact scores of :func:`fresh_seed_episodes` rows with their 95 %
    t-interval half-widths (:func:`swarm_chem_env.reproduce.stats.mean_ci`)."""
    from swarm_chem_env.reproduce.stats import mean_ci

    g, gh = mean_ci([r[1] for r in rows], 0.95)
    x, xh = mean_ci([r[2] for r in rows], 0.95)
    return {"graded": g, "graded_ci95": gh, "exact": x, "exact_ci95": xh}


def _episodes(job):
    return fresh_seed_episodes(job["target"], job["species"], job["bound"], job["orbitals"],
                               job["seeds"], job["iterations"])


def main(argv=None) -> dict:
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
    seeds = [EVAL_SEED0 + k for k in range(args.seeds)]
    parts = [seeds[w::args.workers] for w in range(args.workers) if seeds[w::args.workers]]
    jobs = [{"target": args.target, "species": args.species, "bound": bound,
             "orbitals": orbitals, "iterations": args.iterations, "seeds": p} for p in parts]
    with ProcessPoolExecutor(len(jobs), mp_context=multiprocessing.get_context("spawn")) as ex:
        rows = sorted(r for part in ex.map(_episodes, jobs) for r in part)
    for seed, g, x, census in rows:
        print(f"seed {seed}: graded {g:.3f}  exact {x:.3f}  {census}", flush=True)
    sc = scores(rows)
    out = {"target": args.target, "species": args.species, "bound": bound,
           "orbitals": orbitals, "iterations": args.iterations, "seeds": seeds, **sc,
           "molecules": sc["exact"] * cfg.n_robots / size,
           "molecules_possible": cfg.n_robots // size}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
