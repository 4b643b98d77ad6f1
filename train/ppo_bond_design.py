"""PPO (Stable-Baselines3) on ``swarm_chem_env/BondDesign-v0``: learn the bond constraints that make
a target molecule or shape.

The library code is :mod:`swarm_chem_env.design.learners.ppo` (its docstring has the options,
outputs and determinism); this script is its command line, imported by nothing::

    .venv/bin/python train/ppo_bond_design.py --help
"""

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # before numba is imported (it reads it then)

from swarm_chem_env.design.learners.ppo import main  # noqa: E402

if __name__ == "__main__":
    main()
