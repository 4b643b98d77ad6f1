"""Evaluate a saved bond-design policy (``train/ppo_bond_design.py``'s ``model.zip`` or a
checkpoint) on a target — one it was trained on or not.

The library code is :mod:`swarm_chem_env.design.learners.evaluate` (its docstring has the options,
outputs and determinism); this script is its command line, imported by nothing::

    .venv/bin/python train/evaluate.py --help
"""

import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # before numba is imported (it reads it then)

if __package__ in (None, ""):  # run as a file: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarm_chem_env.design.learners.evaluate import main  # noqa: E402

if __name__ == "__main__":
    main()
