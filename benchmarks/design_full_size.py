"""Score bond constraints on a design target at a larger swarm: fresh seeds, a 95 % interval.

    python benchmarks/design_full_size.py --target C2H8N2 \\
        --species hydrogen=120,nitrogen=30,carbon=30 --iterations 20000 --seeds 4 \\
        --bound '[1, 3, 4]' --orbitals '[[1, 1, 1], [1, 1, 1], [3, 1, 0]]'

Episode k starts from seed 10 000 + k (the design benchmarks' fresh seeds,
:data:`swarm_chem_env.experiments.seeds.DESIGN_EVAL`); the episodes run as one compiled batch
per worker (:func:`swarm_chem_env.experiments.scoring.fresh_seed_episodes`). Prints one line per
seed, then one JSON object: the mean graded and exact scores with their 95 % t-intervals, and
the target molecules per run (``exact`` × robots / target size).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402

from swarm_chem_env.experiments import map_jobs  # noqa: E402
from swarm_chem_env.experiments.scoring import fresh_seed_episodes, scores  # noqa: E402
from swarm_chem_env.experiments.seeds import DESIGN_EVAL  # noqa: E402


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
    seeds = DESIGN_EVAL.seeds(args.seeds)
    parts = [seeds[w::args.workers] for w in range(args.workers) if seeds[w::args.workers]]
    jobs = [{"target": args.target, "species": args.species, "bound": bound,
             "orbitals": orbitals, "iterations": args.iterations, "seeds": p} for p in parts]
    rows = sorted(r for part in map_jobs(_episodes, jobs, len(jobs)) for r in part)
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
