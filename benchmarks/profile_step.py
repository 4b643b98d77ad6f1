"""Where one iteration's time goes: each stage of the compiled step timed alone, one thread.

    python benchmarks/profile_step.py                 # water (180 robots) at steady state and
                                                      # the 36-robot design swarm, µs per stage
    python benchmarks/profile_step.py --json

Stages, in the order the fused step runs them (:func:`swarm_chem_env.physics.step.advance`):
neighbour lists (cell grid, sorted by distance), visibility (line of sight; nothing in a
square arena), bond partition, observation rows, the GRF–MH sampler (200 normal draws, the
energies of 101 candidates, the chain), the move, the metrics. Each is called on the same
snapshot state repeatedly (the median of ``--reps``), and the fused step is timed on the same
state for the total (its difference from the stages' sum is the per-call overhead). The
sampler's own split is measured by running it with the pair terms turned off (no neighbours in
the rows) and by running its random draws alone (200 normals and 100 −ln U per robot, as the
sampler makes them). Last, per swarm: how much faster the fused step would be if the draws, or
the whole sampler without its pair terms, took no time (the ceiling of any work on them).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from swarm_chem_env import Simulator  # noqa: E402
from swarm_chem_env.design.swarm import design_swarm  # noqa: E402
from swarm_chem_env.metrics import swarm_metrics_kernel  # noqa: E402
from swarm_chem_env.physics.arena import visible_neighbours  # noqa: E402
from swarm_chem_env.physics.bonds import bond_partition_kernel  # noqa: E402
from swarm_chem_env.physics.neighbours import neighbour_lists  # noqa: E402
from swarm_chem_env.physics.observation import build_observations  # noqa: E402
from swarm_chem_env.physics.potential import phi  # noqa: E402
from swarm_chem_env.physics.records import Motion, Partition, Sampler, Sensed, Walls  # noqa: E402
from swarm_chem_env.physics.sampler import gibbs_velocities  # noqa: E402
from swarm_chem_env.physics.step import advance, integrate  # noqa: E402


def _pair_loop_kernel():
    import math

    import numba

    @numba.njit(error_model="numpy")
    def loop(reps, n1, u, v, cx, cy):
        # the sampler's float32 pair loop for an attracting neighbour, alone: one Φ (a sqrt and
        # a division) and the out-of-range flag per candidate
        udx = np.empty(n1, np.float32)
        udy = np.empty(n1, np.float32)
        E = np.zeros(n1, np.float32)
        pen = np.zeros(n1, np.float32)
        for k in range(n1):
            udx[k] = u[k]
            udy[k] = v[k]
        one, eps, phs = np.float32(1.0), np.float32(1e-9), np.float32(0.5)
        lam, zero, code = np.float32(1.0), np.float32(0.0), np.float32(1.0)
        A, B, C = np.float32(-0.13), np.float32(0.163), np.float32(0.0021)
        qk, ps = np.float32(-13.9), np.float32(0.7)
        for r in range(reps):
            c0 = cx[r % cx.shape[0]]
            c1 = cy[r % cy.shape[0]]
            for k in range(n1):
                dx = c0 + udx[k]
                dy = c1 + udy[k]
                d = ps * (math.sqrt(dx * dx + dy * dy) + eps)
                E[k] += phi(phs * d, qk, A, B, C, one)
                pen[k] = max(pen[k], code if d > lam else zero)
        return E[0] + pen[0]

    return loop


@functools.cache
def _draws_kernel():
    import numba

    from swarm_chem_env.physics.rng import (
        STREAM_MH,
        fill_neg_log_uniforms,
        fill_normals,
        robot_key,
    )

    @numba.njit
    def draws(ids, step, seed, n1):
        # the sampler's random draws alone, as it makes them: per robot 2(n1 − 1) normals and
        # n1 − 1 thresholds −ln U
        z = np.empty(2 * (n1 - 1))
        bits = np.empty(2 * (n1 - 1), np.uint64)
        thr, fbits, expo = np.empty(n1), np.empty(n1), np.empty(n1, np.int64)
        acc = 0.0
        for i in range(ids.shape[0]):
            key = robot_key(seed, STREAM_MH, step, ids[i])
            fill_normals(key, z, bits)
            fill_neg_log_uniforms(key, thr, fbits, expo)
            acc += z[0] + thr[1]
        return acc

    return draws


def ceilings(us: dict) -> dict:
    """How much faster the fused step could get if a part of the sampler took no time."""
    total = us["fused step"]
    return {part: round(total / max(total - us[part], 1e-9), 2)
            for part in ("sampler draws", "sampler without pair terms")}


def pair_loop_ns(n1: int = 104, reps: int = 20000) -> float:
    """ns per pair term of the sampler's float32 loop run alone (no set-up, hot caches)."""
    g = np.random.default_rng(0)
    u = (g.random(n1) * 0.01).astype(np.float32)
    v = (g.random(n1) * 0.01).astype(np.float32)
    cx = (g.random(32) + 0.2).astype(np.float32)
    cy = g.random(32).astype(np.float32)
    loop = _pair_loop_kernel()
    return _median_us(lambda: loop(reps, n1, u, v, cx, cy), 20) * 1e3 / (reps * n1)


def _median_us(fn, reps: int) -> float:
    fn()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts) * 1e6)


def profile(sim: Simulator, reps: int) -> dict:
    st, t, c = sim.state, sim.tables, sim.config
    k = sim.kernel_inputs
    f, i = k.f_params, k.i_params
    ap, kind = k.arena_params, sim.arena.kind
    lam = c.world.sensing
    start, index, _ = neighbour_lists(st.positions, lam)
    start, index = visible_neighbours(kind, ap, st.positions, start, index)
    nb, nc, nbd = bond_partition_kernel(st.species, t.orbitals, t.bound, t.precedence, st.bonds,
                                        st.bond_counts, start, index)
    kmax = int(np.max(np.diff(start)))
    obs = np.empty((sim.n, sim.obs_layout(kmax).size), np.float32)

    records = sim.step_records()
    part, sensed = Partition(nb, nc, nbd), Sensed(start, index, kmax)
    walls = Walls(kind, ap, sim.arena.n_features)

    def build():
        build_observations(records[0], t.orbitals, part, sensed, walls, obs)

    build()
    step = np.int64(st.step)
    seed = np.uint64(st.seed)

    tables = Sampler(f, i, t.mass, t.pair, ap)

    def sample(o=obs):
        return gibbs_velocities(o, k.ids, step, seed, tables)

    v = sample()
    lone = obs.copy()
    nbase = 3 + 3 * c.n_species + sim.arena.n_features
    lone[:, nbase:] = 0.0  # no neighbour slots: the sampler without its pair terms
    pos, vel, hd = st.positions.copy(), st.velocities.copy(), st.heading.copy()

    def fused():
        p, q, h = pos.copy(), vel.copy(), hd.copy()
        advance(records[0]._replace(pos=p, vel=q, heading=h), *records[1:], step)

    stages = {
        "neighbour lists": lambda: neighbour_lists(st.positions, lam),
        "visibility": lambda: visible_neighbours(kind, ap, st.positions, start, index),
        "bond partition": lambda: bond_partition_kernel(st.species, t.orbitals, t.bound,
                                                        t.precedence, st.bonds, st.bond_counts,
                                                        start, index),
        "observation rows": build,
        "sampler": sample,
        "move": lambda: integrate(records[0]._replace(pos=pos.copy(), vel=vel.copy(),
                                                      heading=hd.copy()),
                                  records[3], v, Motion(c.world.dt, c.world.v_max, False)),
        "metrics": lambda: swarm_metrics_kernel(vel, nb, nc, nbd, k.bound),
    }
    us = {k: _median_us(fn, reps) for k, fn in stages.items()}
    us["sampler without pair terms"] = _median_us(lambda: sample(lone), reps)
    n1 = c.controller.mh_iterations + 1
    draws = _draws_kernel()
    us["sampler draws"] = _median_us(lambda: draws(k.ids, step, seed, n1), reps)
    us["fused step"] = _median_us(fused, reps)
    pairs = int(np.sum(np.diff(start)))
    terms = pairs * ((n1 + 7) // 8 * 8)
    per_term = (us["sampler"] - us["sampler without pair terms"]) * 1e3 / max(terms, 1)
    return {"robots": sim.n, "neighbours per robot": pairs / sim.n, "pair terms": terms,
            "ns per pair term in the sampler": round(per_term, 2),
            "us": {k: round(x, 1) for k, x in us.items()},
            "step speed-up if it took no time": ceilings(us)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warmup", type=int, default=5000, help="water steps before timing")
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = {}
    water = Simulator("water", seed=1)
    water.advance(args.warmup)
    out["water (steady)"] = profile(water, args.reps)
    small = Simulator(design_swarm("H2O"), seed=1)
    orb = np.array([[0, 1], [2, 0]])
    small.set_constraints(bound=np.array([1, 2]), orbitals=orb)
    small.advance(500)
    out["design H2O (36 robots)"] = profile(small, args.reps * 5)
    out["pair loop alone, ns per term"] = round(pair_loop_ns(), 2)
    for name, r in out.items():
        if not isinstance(r, dict):
            continue
        total = r["us"]["fused step"]
        print(f"{name}: {r['robots']} robots, {r['neighbours per robot']:.1f} neighbours per "
              f"robot, {r['pair terms']} pair terms, "
              f"{r['ns per pair term in the sampler']:.2f} ns per pair term (with set-up)")
        for k, x in r["us"].items():
            print(f"  {k:28s} {x:9.1f} µs  {100 * x / total:5.1f} %")
        print("  the fused step, if this took no time: " + ", ".join(
            f"{part} {x:.2f}x" for part, x in r["step speed-up if it took no time"].items()))
    print(f"the float32 pair loop alone (one neighbour, 104 candidates, hot caches): "
          f"{out['pair loop alone, ns per term']:.2f} ns per term")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
