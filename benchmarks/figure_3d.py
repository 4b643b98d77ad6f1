"""water-3d assembling: a GIF of the turning cube and a matplotlib 3-D snapshot, for the docs.

Runs ``water-3d`` from seed 1 for ``--steps`` iterations (default 1200, when the molecules have
formed), draws a frame every ``--every`` iterations through the turning view (one full turn over
the run: :class:`swarm_chem_env.render.projection.View3D`), writes them as a GIF, and draws the
last state as a 3-D matplotlib figure (:func:`swarm_chem_env.render.figures.plot_scene_3d`).
Prints the final metrics and census, then one JSON object.

    python benchmarks/figure_3d.py --out docs/figures          # water_3d.gif, water_3d.png
    python benchmarks/figure_3d.py --steps 40 --every 10 --out /tmp/f3   # a smoke check
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from swarm_chem_env import Simulator
from swarm_chem_env.render import Scene, animate
from swarm_chem_env.render.figures import new_figure, plot_scene
from swarm_chem_env.render.projection import View3D


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="water-3d")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--steps", type=int, default=1200)
    ap.add_argument("--every", type=int, default=8, help="iterations between frames")
    ap.add_argument("--size", type=int, default=360, help="frame side (pixels)")
    ap.add_argument("--out", type=Path, default=Path("docs/figures"))
    args = ap.parse_args()
    if args.steps < 1 or args.every < 1 or args.size < 64:
        ap.error("--steps and --every: expected >= 1, --size: expected >= 64 pixels")
    sim = Simulator(args.preset, seed=args.seed)
    if sim.config.world.dim != 3:
        ap.error(f"--preset: expected a 3-D preset (world.dim 3), found {args.preset!r}")
    scene = Scene.from_config(sim.config)
    name = args.preset.replace("-", "_")
    args.out.mkdir(parents=True, exist_ok=True)

    def frames():
        while True:
            st, m = sim.state, sim.metrics()
            yield scene.frame(st.positions, st.species, st.bonds, st.bond_counts, st.bounded,
                              step=st.step, text=f"molecules {m.molecules}",
                              size=(args.size, args.size),
                              view=View3D.at(st.step, turn_steps=args.steps))
            if st.step >= args.steps:
                return
            sim.run(min(args.every, args.steps - st.step))

    gif = animate(frames(), args.out / f"{name}.gif", fps=15)
    st, m = sim.state, sim.metrics()
    fig = new_figure((5.0, 5.0))
    ax = fig.add_subplot(projection="3d")
    plot_scene(ax, Scene.from_config(sim.config), st.positions, st.species, st.bonds,
               st.bond_counts, bounded=st.bounded,
               title=f"{args.preset}, seed {args.seed}, iteration {m.iteration}: "
                     f"{m.molecules} molecules")
    png = args.out / f"{name}.png"
    fig.savefig(png, dpi=100, bbox_inches="tight")
    out = {"preset": args.preset, "seed": args.seed, "steps": st.step,
           "molecules": m.molecules, "remaining_bonds": m.remaining_bonds,
           "census": sim.census(), "gif": str(gif), "png": str(png)}
    print(f"{args.preset} seed {args.seed}: {m.molecules} molecules, {m.remaining_bonds} "
          f"remaining bonds after {st.step} iterations; census {out['census']}")
    print(f"wrote {gif} and {png}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
