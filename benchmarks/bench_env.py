"""Throughput of the ``swarm_chem_v0`` ParallelEnv against the core simulator, one thread.

Three measurements on the same preset (default: water, 180 robots):

(a) ``env.step`` with random actions — the env's own overhead plus sensing/observations; the
    action dicts are pre-generated (one fresh dict per timed step, so robots do not drift);
(b) ``env.step(GibbsPolicy(obs))`` — the paper's controller as a policy through the env;
(c) ``Simulator.step()`` — the core's built-in controller (one fused compiled call), the
    reference for (b).

(b) and (c) start from the same seed and warm up equally, so — with K at least the largest
neighbourhood — they time the very same trajectory. Each figure is the best of ``--repeats``
timed blocks (the machine is shared; the best is the least disturbed).

    python benchmarks/bench_env.py                 # table
    python benchmarks/bench_env.py --json          # table, then one JSON object as last line
    python benchmarks/bench_env.py --steps 500 --warmup 100 --repeats 5
"""

from __future__ import annotations

import os

os.environ["NUMBA_NUM_THREADS"] = "1"  # before numba is imported: single-thread figures

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # agents/ from a plain checkout

from agents.gibbs import GibbsPolicy  # noqa: E402
from swarm_chem_env import Simulator, load_config  # noqa: E402
from swarm_chem_env.envs.parallel import parallel_env  # noqa: E402


def _best_rate(run_block, steps: int, repeats: int, prepare=None) -> float:
    """Best steps/s over ``repeats`` blocks of ``steps`` steps (``prepare`` runs untimed)."""
    best = 0.0
    for _ in range(repeats):
        arg = prepare(steps) if prepare is not None else steps
        t0 = time.perf_counter()
        run_block(arg)
        dt = time.perf_counter() - t0
        best = max(best, steps / dt)
    return best


def bench_random(config, seed: int, k: int, steps: int, warmup: int, repeats: int) -> float:
    env = parallel_env(config, k_neighbours=k, max_cycles=10**9)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    vmax = env.config.world.v_max
    agents = env.possible_agents

    def actions(m):  # fresh uniform actions per step, as float32 rows (what Box.sample gives)
        v = rng.uniform(-vmax, vmax, size=(m, len(agents), 2)).astype(np.float32)
        return [dict(zip(agents, v[t], strict=True)) for t in range(m)]

    def block(dicts):
        for a in dicts:
            env.step(a)

    block(actions(warmup))
    return _best_rate(block, steps, repeats, prepare=actions)


def bench_gibbs(config, seed: int, k: int, steps: int, warmup: int, repeats: int) -> float:
    env = parallel_env(config, k_neighbours=k, max_cycles=10**9)
    state = {"obs": env.reset(seed=seed)[0]}
    policy = GibbsPolicy(env.config, seed=seed)

    def block(m):
        obs = state["obs"]
        for _ in range(m):
            obs = env.step(policy(obs))[0]
        state["obs"] = obs

    block(warmup)
    return _best_rate(block, steps, repeats)


def bench_core(config, seed: int, steps: int, warmup: int, repeats: int) -> float:
    sim = Simulator(config, seed)

    def block(m):
        for _ in range(m):
            sim.step()

    block(warmup)
    return _best_rate(block, steps, repeats)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="water", help="preset or YAML (default water)")
    p.add_argument("--steps", type=int, default=2000, help="timed steps per block (random "
                   "actions; the Gibbs runs use steps // 4)")
    p.add_argument("--warmup", type=int, default=200, help="untimed steps first (compilation, "
                   "and the swarm leaves its random start)")
    p.add_argument("--repeats", type=int, default=3, help="timed blocks; the best is reported")
    p.add_argument("--k", type=int, default=48, help="k_neighbours of the env")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--json", action="store_true", help="print one JSON object as last line")
    args = p.parse_args(argv)
    if min(args.steps, args.repeats) < 1 or args.warmup < 0:
        p.error("--steps and --repeats must be >= 1, --warmup >= 0")
    config = load_config(args.preset)
    n = config.n_robots
    gsteps = max(1, args.steps // 4)

    a = bench_random(config, args.seed, args.k, args.steps, args.warmup, args.repeats)
    b = bench_gibbs(config, args.seed, args.k, gsteps, args.warmup, args.repeats)
    c = bench_core(config, args.seed, gsteps, args.warmup, args.repeats)
    rows = [("(a) env.step, random actions", a), ("(b) env.step + GibbsPolicy", b),
            ("(c) Simulator.step (built-in)", c)]
    print(f"{config.name}: {n} robots, K = {args.k}, NUMBA_NUM_THREADS = 1, best of "
          f"{args.repeats} blocks ({args.steps} / {gsteps} / {gsteps} steps)")
    print(f"{'':32s}{'env-steps/s':>12s}{'agent-steps/s':>15s}{'us/step':>10s}")
    for name, r in rows:
        print(f"{name:32s}{r:12.0f}{r * n:15.0f}{1e6 / r:10.1f}")
    print(f"(b) vs (c): {b / c:.3f} of the core's rate ({(c / b - 1) * 100:+.1f} % time); "
          f"targets: (a) >= 5000 env-steps/s, (b) within 30 % of (c)")
    if args.json:
        print(json.dumps({
            "preset": config.name, "n_robots": n, "k_neighbours": args.k,
            "steps": args.steps, "gibbs_steps": gsteps, "warmup": args.warmup,
            "repeats": args.repeats, "random_env_steps_per_s": a,
            "random_agent_steps_per_s": a * n, "gibbs_env_steps_per_s": b,
            "gibbs_agent_steps_per_s": b * n, "core_steps_per_s": c,
            "gibbs_over_core": b / c, "machine": platform.processor() or platform.machine(),
        }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
