"""Diagnose bridge runs: re-simulate seeds and describe the bond graph at given times.

    python docs/results/bridge/diagnose_bridge.py bridge 1,2,3,4,5,6 \
        199.99,260,299.99,360,399.99,460,500

Per (seed, time), one JSON line: rings (closed, saturated molecules) and the robots in them,
C-like robots holding an anchor / saturated without one / free, each anchor's arm (robots in its
mutual-bond component) and neighbours within λ, the gap between the two anchors' components,
the anchors' distance and the median bonded (non-anchor) distance.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from swarm_chem_env import Simulator


def mutual_edges(st):
    n = st.positions.shape[0]
    lists = [set() for _ in range(n)]
    for i in range(n):
        for s in range(st.bonds.shape[1]):
            lists[i].update(int(j) for j in st.bonds[i, s, :st.bond_counts[i, s]])
    edges = {(i, j) for i in range(n) for j in lists[i] if i < j and i in lists[j]}
    return edges, lists


def components(n, edges):
    parent = list(range(n))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for i, j in edges:
        parent[find(i)] = find(j)
    comp: dict[int, list[int]] = {}
    for i in range(n):
        comp.setdefault(find(i), []).append(i)
    return list(comp.values())


def describe(sim, t):
    st = sim.state
    n = st.positions.shape[0]
    edges, lists = mutual_edges(st)
    comps = components(n, edges)
    a0, a1 = sim.anchor_ids
    deg = np.zeros(n, int)
    for i, j in edges:
        deg[i] += 1
        deg[j] += 1
    out = {"t": t}
    rings = [c for c in comps if len(c) > 1 and sum(1 for i, _ in edges if i in c) >= len(c)]
    out["rings"] = len(rings)
    out["robots_in_rings"] = sum(len(c) for c in rings)

    def has_anchor(i):
        return any(st.anchor[j] and i in lists[j] for j in lists[i])

    c_like = np.flatnonzero(st.species == 1)
    out["C_with_anchor"] = int(sum(has_anchor(i) for i in c_like))
    out["C_saturated_no_anchor"] = int(sum(deg[i] >= 2 and not has_anchor(i) for i in c_like))
    out["C_free"] = int(sum(deg[i] < 2 and not has_anchor(i) for i in c_like))
    arms = []
    for k, a in enumerate((a0, a1)):
        comp = next(c for c in comps if a in c)
        arms.append(comp)
        d = np.linalg.norm(st.positions - st.positions[a], axis=1)
        out[f"a{k}_arm"] = len(comp) - 1
        out[f"a{k}_within_lambda"] = int(((d < sim.config.world.sensing) & (d > 0)).sum())
        out[f"a{k}_nearest"] = round(float(np.sort(d)[1]), 2)
    if arms[0] is arms[1]:
        out["gap"] = 0.0
    else:
        p0, p1 = st.positions[arms[0]], st.positions[arms[1]]
        out["gap"] = round(float(np.linalg.norm(p0[:, None] - p1[None], axis=2).min()), 2)
    out["anchor_dist"] = round(float(np.linalg.norm(st.positions[a0] - st.positions[a1])), 2)
    bl = [np.linalg.norm(st.positions[i] - st.positions[j]) for i, j in edges
          if not (st.anchor[i] or st.anchor[j])]
    out["bond_len_med"] = round(float(np.median(bl)), 3) if bl else None
    return out


def main(argv):
    name, seeds, times = argv[0], [int(x) for x in argv[1].split(",")], argv[2].split(",")
    for seed in seeds:
        sim = Simulator(name, seed=seed)
        dt = sim.config.world.dt
        want = sorted(round(float(t) / dt) for t in times)
        for _ in range(want[-1]):
            sim.step()
            if sim.state.step in want:
                print(name, seed, json.dumps(describe(sim, round(sim.state.step * dt, 2))),
                      flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
