"""The emergent behaviour of the authors' model (spec §6), measured on our simulator.

Water (and methane, polyamines) gather into one blob of molecules that travels diagonally at
about 1.0–1.2 m/s and bounces from corner to corner; oxocarbon does not merge (no hydrogen
attraction) and ends as rings (every O and C needs exactly two bonds), moving at about 0.77 m/s.

    python examples/emergent_behaviour.py --steps 10000 --seed 4
"""

from __future__ import annotations

import argparse

import numpy as np

from swarm_chem_env import Simulator
from swarm_chem_env.metrics import bond_graph_is_mutual


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("presets", nargs="*", default=["water", "oxocarbon"])
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=4)
    ap.add_argument("--every", type=int, default=2000)
    args = ap.parse_args()
    print("preset      iter  molec  remain  vel.err  speed  >1m/s  mean velocity    "
          "centroid        Rg   nbrs  mutual")
    for preset in args.presets:
        sim = Simulator(preset, seed=args.seed)
        for t in range(1, args.steps + 1):
            m = sim.step()
            if t % args.every:
                continue
            st = sim.state
            speed = np.linalg.norm(st.velocities, axis=1)
            c = st.positions.mean(0)
            rg = np.sqrt(((st.positions - c) ** 2).sum(1).mean())
            nbrs = np.diff(sim.sense().nbr_start).mean()
            mv = st.velocities.mean(0)
            print(f"{preset:10s} {t:5d}  {m.molecules:5d}  {m.remaining_bonds:6d}  "
                  f"{m.velocity_error:7.3f}  {speed.mean():5.2f}  {(speed > 1).mean():5.2f}  "
                  f"({mv[0]:+.2f}, {mv[1]:+.2f})   ({c[0]:+.1f}, {c[1]:+.1f})   {rg:5.2f}  "
                  f"{nbrs:5.1f}  {bond_graph_is_mutual(st.bonds, st.bond_counts):.3f}")
        print(f"{preset} census at {args.steps}: {sim.census()}")


if __name__ == "__main__":
    main()
