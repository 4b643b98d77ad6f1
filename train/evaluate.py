"""Evaluate a saved bond-design policy (``train/ppo_bond_design.py``'s ``model.zip`` or a
checkpoint) on a target — one it was trained on or not.

The library code is :mod:`swarm_chem_env.design.learners.evaluate` (its docstring has the options,
outputs and determinism); this script is its command line, imported by nothing::

    .venv/bin/python train/evaluate.py --help
"""

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # before numba is imported (it reads it then)

from swarm_chem_env.design.learners.evaluate import main  # noqa: E402

if __name__ == "__main__":
    main()
