"""Before/after speed of two checkouts of this project, alternated on one machine.

Each measurement runs in a fresh single-threaded process with one checkout first on the path
(its own ``swarm_chem_env`` and its ``episode_rate`` and ``timed``: from
:mod:`swarm_chem_env.experiments.timing`, or in a checkout older than that module from its
``benchmarks/bench_design.py`` and ``benchmarks/bench_step.py``),
and the two checkouts take turns, so both see the same load on a shared machine. Per run it
prints: design episodes per second (``episode_rate``: 16 sampled classes
of H2O on 24 H + 12 O, 1000 iterations; and the water class alone), the best of 4 × 250 water
steady-state steps after 3000, and a hash of the water state after those 4000 steps (equal
hashes: the same trajectory bits).

    git worktree add /tmp/before 401163b          # the code the speed issue was filed against
    python benchmarks/bench_before_after.py /tmp/before . --pairs 3
    git worktree remove /tmp/before

The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

_ONE = r"""
import hashlib, json, sys
tree = sys.argv[1]
import swarm_chem_env
if not swarm_chem_env.__file__.startswith(tree):
    sys.exit(f"expected swarm_chem_env from {tree}, found {swarm_chem_env.__file__}")
try:  # this project's checkouts from issue 31 on: the package's timing
    from swarm_chem_env.experiments.timing import episode_rate, timed
except ImportError:  # an older checkout: the same functions, then in its benchmark scripts
    from bench_design import episode_rate
    from bench_step import timed
from swarm_chem_env import Simulator
r = episode_rate("hydrogen=24,oxygen=12", 1000, 16, 4)
sim = Simulator("water", seed=1)
sim.step()
sim.reset(1)
timed(sim, 3000)
best = min(timed(sim, 250) for _ in range(4)) / 250
print(json.dumps({"episodes_per_s": r["episodes_per_s_per_core"],
                  "water_class_episodes_per_s": r["water_class_episodes_per_s"],
                  "water_steady_ms": 1e3 * best,
                  "state_hash": hashlib.sha256(sim.state.positions.tobytes()).hexdigest()[:16]}))
"""


def measure(tree: Path) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join([str(tree), str(tree / "benchmarks")]))
    proc = subprocess.run([sys.executable, "-c", _ONE, str(tree)], env=env, text=True,
                          capture_output=True, cwd=tree)
    if proc.returncode != 0:
        raise SystemExit(f"measurement in {tree} failed:\n{proc.stderr.strip()[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _commit(tree: Path) -> str:
    """The checkout's commit (short), ``+changes`` when its tracked files differ from it."""
    def git(*a):
        return subprocess.run(["git", "-C", str(tree), *a], capture_output=True,
                              text=True).stdout.strip()

    head = git("rev-parse", "--short", "HEAD") or "unknown"
    return head + ("+changes" if git("status", "--porcelain", "--untracked-files=no") else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path, help="checkout of the code before (a git worktree)")
    ap.add_argument("after", type=Path, help="checkout of the code after (e.g. .)")
    ap.add_argument("--pairs", type=int, default=3, help="alternated before/after pairs")
    args = ap.parse_args(argv)
    trees = [args.before.resolve(), args.after.resolve()]
    for t in trees:
        if not (t / "swarm_chem_env" / "__init__.py").is_file() or \
                not (t / "benchmarks" / "bench_design.py").is_file() or \
                not (t / "benchmarks" / "bench_step.py").is_file():
            ap.error(f"{t}: expected a checkout of this project (swarm_chem_env/, "
                     "benchmarks/bench_design.py and bench_step.py); make one with "
                     "`git worktree add DIR COMMIT`")
    if args.pairs < 1:
        ap.error(f"--pairs: expected >= 1, found {args.pairs}")
    runs: dict[str, list] = {"before": [], "after": []}
    for k in range(args.pairs):
        for name, tree in zip(("before", "after"), trees, strict=True):
            r = measure(tree)
            runs[name].append(r)
            print(f"pair {k + 1} {name:6s}  design {r['episodes_per_s']:.2f} episodes/s  water "
                  f"class {r['water_class_episodes_per_s']:.2f}  water steady "
                  f"{r['water_steady_ms']:.3f} ms/step  state {r['state_hash']}", flush=True)
    for key, unit in (("episodes_per_s", "episodes/s"),
                      ("water_class_episodes_per_s", "episodes/s"),
                      ("water_steady_ms", "ms/step")):
        lo = [min(r[key] for r in runs[n]) for n in runs]
        hi = [max(r[key] for r in runs[n]) for n in runs]
        print(f"{key:28s} before {lo[0]:.3f}-{hi[0]:.3f}  after {lo[1]:.3f}-{hi[1]:.3f} {unit}")
    same = len({r["state_hash"] for n in runs for r in runs[n]}) == 1
    print(f"same water state bits in every run: {same}")
    # the checkouts by commit, not by folder (a result file holds no machine path)
    print(json.dumps({"before": _commit(trees[0]), "after": _commit(trees[1]), "runs": runs,
                      "same_state_bits": same}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
