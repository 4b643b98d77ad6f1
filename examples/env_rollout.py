"""Step the ``swarm_chem_v0`` ParallelEnv with the paper's controller (``GibbsPolicy``).

Prints the final metrics as one JSON object with the same keys as ``swarm-chem simulate`` — for
the same preset, seed and number of steps the two print the same numbers (the policy reproduces
the built-in controller bit for bit while no robot has more than ``--k`` neighbours in range) —
and, with ``--compare``, runs the simulator too and says whether the trajectories are identical.

    python examples/env_rollout.py water --steps 5000 --seed 3
    python examples/env_rollout.py water --steps 5000 --seed 3 --compare
    swarm-chem simulate water --steps 5000 --seed 3          # the same JSON
    python examples/env_rollout.py water --steps 600 --gif water.gif   # needs the media extra
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # agents/ from a plain checkout

from agents import GibbsPolicy  # noqa: E402
from swarm_chem_env import Simulator  # noqa: E402
from swarm_chem_env.envs import parallel_env, record_episode  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="water", help="preset name or YAML path")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--k", type=int, default=48, help="k_neighbours of the env (default 48)")
    ap.add_argument("--compare", action="store_true",
                    help="also run the core simulator and compare the final states")
    ap.add_argument("--gif", type=Path, default=None,
                    help="instead, record the episode to this .gif/.mp4 (every 10th frame)")
    args = ap.parse_args()
    if args.steps < 1:
        ap.error("--steps must be >= 1")

    env = parallel_env(args.preset, k_neighbours=args.k, max_cycles=args.steps,
                       render_mode="rgb_array" if args.gif else None)
    policy = GibbsPolicy(env.config, seed=args.seed)
    if args.gif:
        path = record_episode(env, policy, args.gif, steps=args.steps, seed=args.seed)
        print(f"wrote {path}", file=sys.stderr)
        return 0

    obs, infos = env.reset(seed=args.seed)
    while env.agents:
        obs, rewards, terminations, truncations, infos = env.step(policy(obs))
    info = infos[env.possible_agents[0]]
    # infos hold numpy scalars: int()/float() for JSON; the census is env.census()
    print(json.dumps({"preset": env.config.name, "steps": int(info["iteration"]) + 1,
                      "seed": args.seed, "molecules": int(info["molecules"]),
                      "remaining_bonds": int(info["remaining_bonds"]),
                      "velocity_error": float(info["velocity_error"]), "census": env.census()}))
    if args.compare:
        sim = Simulator(env.config, args.seed)
        sim.run(args.steps)
        a, b = env.unwrapped.sim.state, sim.state
        same = (np.array_equal(a.positions, b.positions)
                and np.array_equal(a.velocities, b.velocities)
                and np.array_equal(a.bonds, b.bonds))
        print(f"env + GibbsPolicy vs Simulator after {args.steps} steps: "
              f"{'bit-identical' if same else 'DIFFERENT'} positions, velocities, bonds",
              file=sys.stderr)
        return 0 if same else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
