"""Throughput of the batched multi-agent env against its physics, the dict ParallelEnv and VMAS.

Every row steps B swarms of n robots (B x n agent-steps per step) with uniform random actions,
single-threaded (``NUMBA_NUM_THREADS=1``, ``torch.set_num_threads(1)``), after a warm-up; the
figure is the median over ``--repeats`` timed blocks, the rows of one size timed in alternating
blocks (so they see the same load), of CPU time (the machine is shared: CPU time does not count
the time the process waits for a core) and of wall time:

(a) ``SwarmBatchEnv.step_checked``: the compiled physics of one step (bond partition, move,
    metrics, census, neighbours and observation rows, in one call), actions pre-checked;
(b) ``SwarmChemTorchRLEnv.step`` with a TensorDict of random actions (the issue's goal: within
    1.3x of (a) per agent-step);
(c) the dict ``swarm_chem_v0`` ParallelEnv, B separate envs stepped in a Python loop with
    random action dicts;
(d) VMAS 1.5.2's ``dispersion`` scenario (``n_agents`` = n, ``n_food`` = n, the scenario's
    default) through ``env.step(actions)``, and through TorchRL's ``VmasEnv`` where one raw VMAS
    step takes under a second (cheap to add); and (a) and (d) alone at ``--large-batch`` envs
    of 36 (default 1024), where VMAS's per-step Python cost is spread over many envs.

Actions are drawn before each timed block. A slow row times fewer steps per block
(``--budget`` seconds a block, at least one step); the table says how many.

A second table, ``controller_cost``, times one swarm's controller per step: ``GibbsPolicy.act``
(Metropolis–Hastings over K = 48 slots) against ``PolicyNet`` ("deepsets", "mlp"; hidden 64)
forwards on K = 8 rows, with the physics step of that swarm (B = 1) for scale.

    python benchmarks/bench_marl_env.py                # 64x36,8x180 -> docs/results/marl/throughput
    python benchmarks/bench_marl_env.py --tiny --out /tmp/x   # the CI size
"""

from __future__ import annotations

import os

os.environ["NUMBA_NUM_THREADS"] = "1"  # before numba is imported: single-thread figures

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from swarm_chem_env import parallel_env  # noqa: E402
from swarm_chem_env.agents import GibbsPolicy  # noqa: E402
from swarm_chem_env.experiments.tables import Column, write_table  # noqa: E402
from swarm_chem_env.marl import SwarmBatchEnv, get_task  # noqa: E402
from swarm_chem_env.marl.models import PolicyNet  # noqa: E402

#: the swarm task of each robot count the sizes may name
TASK_OF = {36: "water-mini", 180: "water"}
VMAS_SCENARIO = "dispersion"
GOAL_TORCHRL = 1.3  # (b) / (a) per agent-step


class Timed:
    """One row's timing: ``block(prepare(m))`` with ``prepare`` untimed (drawing the actions).

    :meth:`warm` runs ``warmup`` (>= 1) steps and picks m: ``steps``, or fewer so that a block
    takes about ``budget`` CPU s (at least 1); :meth:`block` times one block of m steps. The
    rows of one size are timed in alternating blocks (:func:`time_rows`), so they see the same
    load on the shared machine.
    """

    def __init__(self, runner, warmup: int):
        self.prepare, self.run = runner
        self.warmup = warmup
        self.cpu: list[float] = []
        self.wall: list[float] = []

    def warm(self, steps: int, budget: float) -> float:
        payload = self.prepare(self.warmup)
        c0 = time.process_time()
        self.run(payload)
        est = (time.process_time() - c0) / self.warmup  # an overestimate: loading compiled code
        if est < budget:  # a cheap step: estimate it again, warm
            payload = self.prepare(1)
            c0 = time.process_time()
            self.run(payload)
            est = max(time.process_time() - c0, 1e-6)
        self.m = max(1, min(steps, int(budget / est)))
        self.slow = est >= budget
        return est

    def block(self) -> None:
        payload = self.prepare(self.m)
        w0, c0 = time.perf_counter(), time.process_time()
        self.run(payload)
        self.cpu.append((time.process_time() - c0) / self.m)
        self.wall.append((time.perf_counter() - w0) / self.m)


def time_rows(rows: list[Timed], repeats: int) -> None:
    """``repeats`` rounds of one block per row (a row slower than its budget a step: at most
    3), so every row's median comes from the same stretch of machine load."""
    for r in range(repeats):
        for t in rows:
            if r < (min(repeats, 3) if t.slow else repeats):
                t.block()


def physics_runner(task, B: int, seed: int):
    """(a): SwarmBatchEnv.step_checked on pre-drawn float64 C-contiguous actions."""
    env = SwarmBatchEnv(task, B, seed=seed)
    env.reset()
    rng = np.random.default_rng(seed)
    shape = (B, env.n_agents, 2)

    def prepare(m):
        return [env.check_actions(rng.uniform(-env.v_max, env.v_max, shape)) for _ in range(m)]

    def block(actions):
        for v in actions:
            env.step_checked(v)

    return prepare, block


def torchrl_runner(task, B: int, seed: int):
    """(b): SwarmChemTorchRLEnv.step on a TensorDict of random actions (the action spec's)."""
    from swarm_chem_env.marl.torchrl_env import SwarmChemTorchRLEnv

    env = SwarmChemTorchRLEnv(task, B, seed=seed)
    return tensordict_runner(env, seed)


def tensordict_runner(env, seed: int):
    """``env.step(td)`` with ``td``'s actions drawn from the env's action spec beforehand."""
    torch.manual_seed(seed)
    td = env.reset()

    def prepare(m):
        return [env.full_action_spec.rand() for _ in range(m)]

    def block(actions):
        for a in actions:
            td.update(a)
            env.step(td)

    return prepare, block


def parallel_runner(task, B: int, seed: int):
    """(c): B swarm_chem_v0 ParallelEnvs stepped in a Python loop with random action dicts."""
    envs = [parallel_env(task.config(), k_neighbours=task.k_neighbours, max_cycles=10**9)
            for _ in range(B)]
    for b, e in enumerate(envs):
        e.reset(seed=seed + b)
    agents = envs[0].possible_agents
    vmax = envs[0].config.world.v_max
    rng = np.random.default_rng(seed)

    def prepare(m):
        v = rng.uniform(-vmax, vmax, (m, B, len(agents), 2)).astype(np.float32)
        return [[dict(zip(agents, v[t, b], strict=True)) for b in range(B)] for t in range(m)]

    def block(actions):
        for step in actions:
            for e, a in zip(envs, step, strict=True):
                e.step(a)

    return prepare, block


def vmas_runner(B: int, n: int, seed: int):
    """(d): VMAS ``dispersion`` with n agents, ``env.step`` on lists of random actions."""
    import vmas

    env = vmas.make_env(VMAS_SCENARIO, num_envs=B, device="cpu", continuous_actions=True,
                        n_agents=n, seed=seed)
    env.reset()

    def prepare(m):
        return [[env.get_random_action(a) for a in env.agents] for _ in range(m)]

    def block(actions):
        for a in actions:
            env.step(a)

    return prepare, block


def vmas_torchrl_runner(B: int, n: int, seed: int):
    """(d'): the same VMAS scenario through TorchRL's VmasEnv wrapper."""
    from torchrl.envs.libs.vmas import VmasEnv

    env = VmasEnv(VMAS_SCENARIO, num_envs=B, continuous_actions=True, n_agents=n,
                  device="cpu", seed=seed)
    return tensordict_runner(env, seed)


def throughput_row(kind: str, label: str, B: int, n: int, t: Timed) -> dict:
    cpu, wall = statistics.median(t.cpu), statistics.median(t.wall)
    agents = B * n
    row = {"row": kind, "what": label, "B": B, "n": n, "agents_x_envs": agents,
           "steps_per_block": t.m, "repeats": len(t.cpu),
           "agent_steps_per_s": agents / cpu, "us_per_agent_step": 1e6 * cpu / agents,
           "agent_steps_per_s_wall": agents / wall, "us_per_agent_step_wall": 1e6 * wall / agents,
           "ms_per_step": 1e3 * cpu}
    print(f"{kind:4s} {label:44s} {B:4d}x{n:<4d} {row['agent_steps_per_s']:12.0f} agent-steps/s "
          f"{row['us_per_agent_step']:9.3f} us/agent-step (wall {row['us_per_agent_step_wall']:.3f}"
          f", {t.m} steps x {len(t.cpu)})", flush=True)
    return row


def size_rows(B: int, n: int, vmas_only: bool, args) -> list[dict]:
    """The rows of one size B x n, warmed one after another, then timed in alternation."""
    task = get_task(TASK_OF[n])
    vm = f"VMAS {VMAS_SCENARIO}"
    specs = [("(a)", f"SwarmBatchEnv.step_checked ({task.name})", physics_runner, task, B)]
    if not vmas_only:
        specs += [("(b)", f"SwarmChemTorchRLEnv.step ({task.name})", torchrl_runner, task, B),
                  ("(c)", f"swarm_chem_v0 ParallelEnv x {B}, Python loop", parallel_runner,
                   task, B)]
    specs.append(("(d)", f"{vm} env.step", vmas_runner, B, n))
    timed = []
    for kind, label, make, *make_args in specs:
        t = Timed(make(*make_args, args.seed), args.warmup_steps(kind))
        est = t.warm(args.steps, args.budget)
        timed.append((kind, label, t))
        if kind == "(d)" and est < 1.0 and not vmas_only:  # the wrapper is cheap to add here
            t2 = Timed(vmas_torchrl_runner(B, n, args.seed), args.warmup_steps(kind))
            t2.warm(args.steps, args.budget)
            timed.append(("(d')", f"{vm} via TorchRL VmasEnv", t2))
    time_rows([t for *_, t in timed], args.repeats)
    return [throughput_row(kind, label, B, n, t) for kind, label, t in timed]


def throughput_rows(sizes, args) -> list[dict]:
    large = [(args.large_batch, 36)] if args.large_batch else []
    large = [s for s in large if s not in sizes]  # VMAS's strength: many envs a step
    rows = []
    for B, n in sizes + large:
        rows += size_rows(B, n, (B, n) in large, args)
    for r in rows:  # cost per agent-step relative to the compiled physics at the same size
        a = next(x for x in rows if x["row"] == "(a)" and x["B"] == r["B"] and x["n"] == r["n"])
        r["vs_physics"] = r["us_per_agent_step"] / a["us_per_agent_step"]
    return rows


def controller_rows(robots, args) -> list[dict]:
    """ms per swarm step of each controller on one swarm's rows (see the module docstring);
    the controllers of one swarm size are timed in alternating blocks."""
    rows = []
    for n in robots:
        task = get_task(TASK_OF[n])
        cases = controller_cases(task, args)
        cases.append(("physics step, SwarmBatchEnv B = 1 (for scale)", task.k_neighbours,
                      physics_runner(task, 1, args.seed)))
        timed = [Timed(fn if isinstance(fn, tuple) else act_runner(fn), 3) for *_, fn in cases]
        for t in timed:
            t.warm(args.controller_steps, args.budget)
        time_rows(timed, args.repeats)
        rows += [controller_row(label, n, k, t) for (label, k, _), t in zip(cases, timed,
                                                                            strict=True)]
    return rows


def act_runner(fn):
    """``fn(step)`` for the steps of a block, under ``torch.no_grad()``."""
    def block(ts):
        with torch.no_grad():
            for t in ts:
                fn(t)

    return range, block


def warm_rows(task, args) -> np.ndarray:
    """One swarm's observation rows after ``controller_warmup`` random steps (neighbourhoods as
    in an episode, not the random start)."""
    env = SwarmBatchEnv(task, 1, seed=args.seed)
    rng = np.random.default_rng(args.seed)
    env.reset()
    for _ in range(args.controller_warmup):
        env.step(rng.uniform(-env.v_max, env.v_max, (1, env.n_agents, 2)))
    return env.obs[0].copy()


def controller_cases(task, args) -> list[tuple]:
    """(label, K, act(step)) of GibbsPolicy on K = gibbs_k rows and the two networks on K rows."""
    n, v_max = task.n_robots, task.config().world.v_max
    g_obs = warm_rows(task.with_options(k_neighbours=task.gibbs_k), args)
    policy = GibbsPolicy(task.config(), seed=args.seed)
    ids = np.arange(n, dtype=np.int64)
    cases = [("GibbsPolicy.act (Metropolis-Hastings)", task.gibbs_k,
              lambda t: policy.act(g_obs, ids, t))]
    obs = warm_rows(task, args)
    for kind in ("deepsets", "mlp"):
        net = PolicyNet(kind, obs.shape[1], 64).eval()
        cases.append((f"PolicyNet('{kind}', hidden 64).mean_action", task.k_neighbours,
                      lambda t, net=net: net.mean_action(torch.from_numpy(obs), v_max)))
    return cases


def controller_row(label: str, n: int, k: int, t: Timed) -> dict:
    cpu, wall = statistics.median(t.cpu), statistics.median(t.wall)
    print(f"     {label:52s} n={n:<4d} K={k:<3d} {1e3 * cpu:9.3f} ms/swarm step "
          f"(wall {1e3 * wall:.3f})", flush=True)
    return {"controller": label, "robots": n, "k_slots": k, "steps_per_block": t.m,
            "repeats": len(t.cpu), "ms_per_swarm_step": 1e3 * cpu,
            "ms_per_swarm_step_wall": 1e3 * wall, "us_per_robot": 1e6 * cpu / n}


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def load_average() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def machine_info(argv, load_start) -> dict:
    import torchrl
    import vmas

    return {"date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "cpu_model": cpu_model(), "cpu_count": os.cpu_count(),
            "load_average_1_5_15_start": load_start, "load_average_1_5_15_end": load_average(),
            "python": platform.python_version(),
            "torch": torch.__version__, "numba": numba.__version__, "numpy": np.__version__,
            "vmas": vmas.__version__, "torchrl": torchrl.__version__,
            "torch_threads": torch.get_num_threads(),
            "numba_threads": int(os.environ["NUMBA_NUM_THREADS"]),
            "command": " ".join(["python benchmarks/bench_marl_env.py", *argv])}


THROUGHPUT_COLUMNS = [
    Column("row"), Column("what"), Column("B"), Column("n"),
    Column("agent_steps_per_s", "agent-steps/s", ",.0f"),
    Column("us_per_agent_step", "µs / agent-step", ".3f"),
    Column("vs_physics", "× (a)", ".2f"),
    Column("us_per_agent_step_wall", "µs / agent-step (wall)", ".3f"),
    Column("steps_x_repeats", "steps × repeats")]
CONTROLLER_COLUMNS = [
    Column("controller"), Column("robots"), Column("k_slots", "K"),
    Column("ms_per_swarm_step", "ms / swarm step", ".3f"),
    Column("us_per_robot", "µs / robot", ".2f"),
    Column("ms_per_swarm_step_wall", "ms / swarm step (wall)", ".3f")]


def write_results(out: Path, rows, crows, info) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for r in rows:
        r["steps_x_repeats"] = f"{r['steps_per_block']} × {r['repeats']}"
    goal = [r for r in rows if r["row"] == "(b)"]
    notes = ["(b) / (a) per agent-step: " + ", ".join(
        f"{r['B']}x{r['n']}: {r['vs_physics']:.2f}" for r in goal) + f" (goal <= {GOAL_TORCHRL})"]
    notes += [f"(d) is VMAS {info['vmas']} scenario '{VMAS_SCENARIO}' (n_agents = n_food = n, "
              "no collisions), its own reward and observations; (d') the same through "
              "torchrl.envs.libs.vmas.VmasEnv, run where one raw VMAS step takes < 1 s.",
              "(c) uses swarm_chem_v0's default reward (molecule-count delta); (a), (b) the "
              "task's census reward. Observations: K = 8 slots.",
              f"Machine: {info['cpu_model']}, {info['cpu_count']} cores, load average (1, 5, "
              f"15 min) {info['load_average_1_5_15_start']} at the start, "
              f"{info['load_average_1_5_15_end']} at the end; torch {info['torch']}, numba "
              f"{info['numba']}, {info['date_utc']}."]
    write_table(out / "throughput", rows, THROUGHPUT_COLUMNS,
                caption="Agent-steps per second of CPU time, random actions, one thread "
                        "(median of the timed blocks; the wall-clock column counts waits for a "
                        "core on the shared machine).", notes=notes)
    write_table(out / "controller_cost", crows, CONTROLLER_COLUMNS,
                caption="One swarm's controller per step, one thread (median; CPU time).",
                notes=["GibbsPolicy reads K = 48 slots (the paper's controller, nothing cut); "
                       "the networks read the K = 8 rows they are trained on; one swarm at a "
                       "time (no batching across swarms)."])
    (out / "machine.json").write_text(json.dumps(info, indent=2) + "\n")


def parse_sizes(text: str) -> list[tuple[int, int]]:
    sizes = []
    for part in text.split(","):
        try:
            B, n = (int(x) for x in part.lower().split("x"))
        except ValueError:
            raise SystemExit(f"--sizes: expected BxN pairs like 64x36,8x180, found "
                             f"{part!r}") from None
        if B < 1 or n not in TASK_OF:
            raise SystemExit(f"--sizes: expected B >= 1 and N in {sorted(TASK_OF)} (the tasks "
                             f"{TASK_OF}), found {part!r}")
        sizes.append((B, n))
    return sizes


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", default="64x36,8x180", help="BxN pairs (N: 36 = water-mini, "
                   "180 = water); default 64x36,8x180")
    p.add_argument("--large-batch", type=int, default=1024, help="also time (a) and VMAS (d) "
                   "alone at this many envs of 36 (0: skip)")
    p.add_argument("--steps", type=int, default=200, help="most timed steps per block")
    p.add_argument("--warmup", type=int, default=20, help="untimed steps first")
    p.add_argument("--repeats", type=int, default=5, help="timed blocks (at most 3 for a row "
                   "whose step takes over --budget); the median is reported")
    p.add_argument("--budget", type=float, default=1.0, help="about this many CPU s per block")
    p.add_argument("--controller-steps", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tiny", action="store_true", help="CI size: 2x36, few steps")
    p.add_argument("--out", default="docs/results/marl/throughput")
    args = p.parse_args(argv)
    if args.tiny:
        args.sizes, args.steps, args.warmup, args.repeats = "2x36", 2, 1, 1
        args.budget, args.controller_steps, args.large_batch = 0.2, 3, 0
    if min(args.steps, args.repeats, args.controller_steps) < 1 or args.warmup < 1:
        p.error("--steps, --repeats, --controller-steps and --warmup must be >= 1")
    args.controller_warmup = min(args.warmup, 50)
    # VMAS at 180 agents takes seconds a step: one warm-up step is enough there
    args.warmup_steps = lambda kind: 1 if kind.startswith("(d") else args.warmup
    return args


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    load_start = load_average()
    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    sizes = parse_sizes(args.sizes)
    print(f"{'row':4s} {'what':44s} {'B x n':9s}  (CPU time; NUMBA_NUM_THREADS=1, torch 1 thread)")
    rows = throughput_rows(sizes, args)
    crows = controller_rows(sorted({n for _, n in sizes}), args)
    info = machine_info(argv, load_start)
    write_results(Path(args.out), rows, crows, info)
    print(json.dumps({"rows": len(rows), "controller_rows": len(crows), "out": args.out,
                      "torchrl_over_physics": {f"{r['B']}x{r['n']}": r["vs_physics"]
                                               for r in rows if r["row"] == "(b)"}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
