"""Throughput of the ``swarm_chem_v0`` ParallelEnv against the core simulator, one thread.

Four measurements on the same preset (default: water, 180 robots):

(a) ``env.step`` with random actions — the env's own overhead plus sensing/observations; the
    action dicts are pre-generated (one fresh dict per timed step, so robots do not drift);
(b) ``env.step(GibbsPolicy(obs))`` — the paper's controller as a policy through the env;
(c) ``Simulator.step()`` — the core's built-in controller (one fused compiled call), the
    reference for (b);
(d) the parallel API's dicts of one step alone, no physics: the observation dict and the
    policy's action dict (``BatchedDict``: one numpy row view per agent each), the rewards,
    terminations, truncations and infos dicts — what (b) pays on top of (c) whatever the
    simulator does, so (c) / ((c) + (d)) bounds (b) / (c).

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
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env import Simulator, load_config  # noqa: E402
from swarm_chem_env.agents import GibbsPolicy  # noqa: E402
from swarm_chem_env.batch import BatchedDict  # noqa: E402
from swarm_chem_env.envs.parallel import parallel_env  # noqa: E402


class _Best:
    """Best rate seen over timed blocks, by wall clock and by this process's CPU time.

    On a shared machine the wall clock also counts time the process spent descheduled; the CPU
    time does not, so it is the steadier figure (they agree on an idle machine, one thread).
    """

    def __init__(self):
        self.wall = 0.0
        self.cpu = 0.0

    def time(self, run_block, arg, steps: int) -> None:
        w0, c0 = time.perf_counter(), time.process_time()
        run_block(arg)
        w, c = time.perf_counter() - w0, time.process_time() - c0
        self.wall = max(self.wall, steps / w)
        self.cpu = max(self.cpu, steps / max(c, 1e-9))


def bench_random(config, seed: int, k: int, steps: int, warmup: int, repeats: int) -> _Best:
    """(a): env.step with uniform random actions, pre-generated outside the timed blocks."""
    env = parallel_env(config, k_neighbours=k, max_cycles=10**9)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    vmax = env.config.world.v_max
    agents = env.possible_agents

    def actions(m):  # fresh actions every step (cycling a few would make the robots drift)
        v = rng.uniform(-vmax, vmax, size=(m, len(agents), 2)).astype(np.float32)
        return [dict(zip(agents, v[t], strict=True)) for t in range(m)]

    def block(dicts):
        for a in dicts:
            env.step(a)

    block(actions(warmup))
    best = _Best()
    for _ in range(repeats):
        best.time(block, actions(steps), steps)
    return best


def bench_gibbs_vs_core(config, seed: int, k: int, steps: int, warmup: int,
                        repeats: int) -> tuple[_Best, _Best]:
    """(b) env + GibbsPolicy and (c) the core's built-in controller, timed in alternating
    blocks (so both see the same machine load) from the same seed."""
    env = parallel_env(config, k_neighbours=k, max_cycles=10**9)
    state = {"obs": env.reset(seed=seed)[0]}
    policy = GibbsPolicy(env.config, seed=seed)
    sim = Simulator(config, seed)

    def block_env(m):
        obs = state["obs"]
        for _ in range(m):
            obs = env.step(policy(obs))[0]
        state["obs"] = obs

    def block_core(m):
        for _ in range(m):
            sim.step()

    block_env(warmup)
    block_core(warmup)
    b, c = _Best(), _Best()
    for _ in range(repeats):
        b.time(block_env, steps, steps)
        c.time(block_core, steps, steps)
    return b, c


def bench_dicts(config, seed: int, k: int, steps: int, repeats: int) -> _Best:
    """(d): the dicts env.step and GibbsPolicy build per step, built alone from arrays of the
    env's shapes (the same constructors env.step uses; no simulation)."""
    env = parallel_env(config, k_neighbours=k, max_cycles=10**9)
    obs, infos = env.reset(seed=seed)
    agents = env.agents
    rows = np.array(obs.array)  # an (n, obs_size) float32 array like the env's
    act = np.zeros((len(agents), 2))
    info = infos[agents[0]]
    all_false = dict.fromkeys(agents, False)

    def block(m):
        for _ in range(m):
            BatchedDict(agents, act)  # the policy's actions
            BatchedDict(agents, rows)  # the observations
            dict.fromkeys(all_false, 0.0)  # rewards
            all_false.copy()  # terminations
            all_false.copy()  # truncations
            dict.fromkeys(all_false, info)  # infos

    block(steps)
    best = _Best()
    for _ in range(repeats):
        best.time(block, steps, steps)
    return best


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
    b, c = bench_gibbs_vs_core(config, args.seed, args.k, gsteps, args.warmup, args.repeats)
    d = bench_dicts(config, args.seed, args.k, args.steps, args.repeats)
    rows = [("(a) env.step, random actions", a), ("(b) env.step + GibbsPolicy", b),
            ("(c) Simulator.step (built-in)", c), ("(d) the dicts of a step alone", d)]
    print(f"{config.name}: {n} robots, K = {args.k}, NUMBA_NUM_THREADS = 1, best of "
          f"{args.repeats} blocks of {args.steps} (a) / {gsteps} (b, c) steps")
    print(f"{'':31s}{'env-steps/s':>12s}{'agent-steps/s':>14s}{'us/step':>9s}"
          f"{'| CPU-time:':>12s}{'env-steps/s':>12s}{'us/step':>9s}")
    for name, r in rows:
        print(f"{name:31s}{r.wall:12.0f}{r.wall * n:14.0f}{1e6 / r.wall:9.1f}{'|':>12s}"
              f"{r.cpu:12.0f}{1e6 / r.cpu:9.1f}")
    print(f"(b) / (c): {b.wall / c.wall:.3f} wall, {b.cpu / c.cpu:.3f} CPU time "
          f"(targets: (a) >= 5000 env-steps/s, (b) >= 0.7 of (c))")
    bound = (1 / c.wall) / (1 / c.wall + 1 / d.wall)
    print(f"(d) the dicts: {1e6 / d.wall:.1f} us per step, so (b) / (c) <= {bound:.3f} with "
          f"everything else free")
    if args.json:
        print(json.dumps({
            "preset": config.name, "n_robots": n, "k_neighbours": args.k,
            "steps": args.steps, "gibbs_steps": gsteps, "warmup": args.warmup,
            "repeats": args.repeats,
            "random_env_steps_per_s": a.wall, "random_agent_steps_per_s": a.wall * n,
            "gibbs_env_steps_per_s": b.wall, "gibbs_agent_steps_per_s": b.wall * n,
            "core_steps_per_s": c.wall, "gibbs_over_core": b.wall / c.wall,
            "dicts_us_per_step": 1e6 / d.wall, "gibbs_over_core_bound_from_dicts": bound,
            "cpu_time": {"random_env_steps_per_s": a.cpu, "gibbs_env_steps_per_s": b.cpu,
                         "core_steps_per_s": c.cpu, "gibbs_over_core": b.cpu / c.cpu},
        }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
