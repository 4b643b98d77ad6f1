"""Speed of inverse design: episodes per second per core, and the exhaustive two-species search.

Prints

* **episodes/s per core**: design episodes (:func:`swarm_chem_env.design.swarm.run_episode`) of
  the default small swarm, H2O on 24 H + 12 O, 1000 iterations, one single-threaded process,
  over a seeded sample of canonical classes (their cost differs: denser bond graphs cost more);
  also the paper's water class alone;
* **the exhaustive search** of H2O on 24 H + 12 O: every canonical class (1360 for max_bond 4),
  2 seeds × 2000 iterations each, on ``--workers`` single-threaded processes (default 2), with
  an empty cache — once running every iteration and once with ``--early-stop`` (window 200
  iterations, checked every 50), with the iterations the early stop saves and whether both
  find the same best class.

``--json`` prints all figures as one JSON object as the last line (printed either way).
``--quick`` runs a tiny version for CI (8 H + 4 O, max_bond 2: 80 classes, 1 seed × 200
iterations, early-stop window 50; a few episodes for the rate).

    python benchmarks/bench_design.py            # full size: two exhaustive searches, minutes
    python benchmarks/bench_design.py --quick    # seconds
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import tempfile  # noqa: E402

from swarm_chem_env.design.search import CHECK_EVERY, search  # noqa: E402
from swarm_chem_env.experiments.timing import episode_rate  # noqa: E402


def exhaustive(species: str, seeds: int, iterations: int, workers: int, max_bond: int,
               early_stop: int | None) -> dict:
    def cpu() -> float:  # CPU seconds of this process and its finished children (the pool)
        a = resource.getrusage(resource.RUSAGE_SELF)
        b = resource.getrusage(resource.RUSAGE_CHILDREN)
        return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime

    c0 = cpu()
    with tempfile.TemporaryDirectory() as d:  # an empty cache: every episode simulated
        res = search("H2O", species, method="exhaustive", seeds=seeds, iterations=iterations,
                     workers=workers, max_bond=max_bond, early_stop=early_stop, out=d,
                     progress=None)
    cpu_s = cpu() - c0
    return {"wall_time_s": res.wall_time, "cpu_s": cpu_s,
            # what the wall time would be with the CPUs to itself (the cores may be shared)
            "wall_time_dedicated_est_s": cpu_s / workers,
            "cpu_share": cpu_s / (workers * res.wall_time),
            "classes": res.classes_evaluated,
            "episodes": res.episodes, "simulated_iterations": res.simulated_iterations,
            "episodes_per_s": res.episodes / res.wall_time,
            "best": {"bound": list(res.best_bound),
                     "orbitals": [list(r) for r in res.best_orbitals],
                     "class_id": res.best_class_id, "score": res.best_score,
                     "exact": res.best_exact},
            "top5": [e.class_id for e in res.ranking()[:5]]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, for CI")
    ap.add_argument("--workers", type=int, default=2, help="processes of the exhaustive search")
    ap.add_argument("--early-stop", type=int, default=None,
                    help=f"early-stop window (iterations, checked every {CHECK_EVERY}; default "
                         f"200, --quick 50)")
    ap.add_argument("--json", action="store_true", help="(the JSON line is always printed)")
    args = ap.parse_args()
    if args.early_stop is None:
        args.early_stop = 50 if args.quick else 200
    if args.quick:
        species, mb, seeds, iters, rate_n, rate_iters = "hydrogen=8,oxygen=4", 2, 1, 200, 6, 200
    else:
        species, mb, seeds, iters, rate_n, rate_iters = ("hydrogen=24,oxygen=12", 4, 2, 2000,
                                                         40, 1000)
    out: dict = {"quick": args.quick, "species": species, "max_bond": mb,
                 "cpus": os.cpu_count(), "workers": args.workers,
                 "load_avg_1m_at_start": os.getloadavg()[0], "python": platform.python_version()}
    out["rate"] = episode_rate(species, rate_iters, rate_n, mb)
    r = out["rate"]
    print(f"design episodes, H2O on {species}, {rate_iters} iterations, 1 core: "
          f"{r['episodes_per_s_per_core']:.2f} episodes/s over {r['sampled_classes']} sampled "
          f"classes ({r['ms_per_iteration']:.3f} ms/iteration); the water class alone "
          f"{r['water_class_episodes_per_s']:.2f} episodes/s", flush=True)
    full = exhaustive(species, seeds, iters, args.workers, mb, None)
    print(f"exhaustive, {full['classes']} classes x {seeds} seeds x {iters} iterations, "
          f"{args.workers} workers: {full['wall_time_s']:.1f} s ({full['episodes_per_s']:.2f} "
          f"episodes/s; {full['cpu_s']:.0f} CPU s, {100 * full['cpu_share']:.0f} % of "
          f"{args.workers} cores: {full['wall_time_dedicated_est_s']:.0f} s on dedicated "
          f"cores), best {full['best']['bound']} {full['best']['orbitals']} "
          f"score {full['best']['score']:.3f}", flush=True)
    es = exhaustive(species, seeds, iters, args.workers, mb, args.early_stop)
    saved = 1.0 - es["simulated_iterations"] / full["simulated_iterations"]
    print(f"  with --early-stop {args.early_stop} (checked every {CHECK_EVERY}): "
          f"{es['wall_time_s']:.1f} s ({es['wall_time_dedicated_est_s']:.0f} s on dedicated "
          f"cores), {es['simulated_iterations']:,} of "
          f"{full['simulated_iterations']:,} iterations ({100 * saved:.1f} % saved), best "
          f"{es['best']['bound']} {es['best']['orbitals']} score {es['best']['score']:.3f}",
          flush=True)
    out["exhaustive"] = full
    out["exhaustive_early_stop"] = {**es, "window": args.early_stop,
                                    "check_every": CHECK_EVERY,
                                    "iterations_saved_fraction": saved,
                                    "same_best": es["best"]["class_id"] ==
                                    full["best"]["class_id"],
                                    "same_top5": es["top5"] == full["top5"]}
    out["goal_exhaustive_under_300_s"] = min(full["wall_time_s"], es["wall_time_s"]) < 300
    out["goal_under_300_s_on_dedicated_cores"] = min(
        full["wall_time_dedicated_est_s"], es["wall_time_dedicated_est_s"]) < 300
    print(json.dumps(out))


if __name__ == "__main__":
    main()
