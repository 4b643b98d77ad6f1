"""Risk-seeking policy gradient on ``swarm_chem_env/BondDesign-v0``: a learner that designs bond
constraints at the cost of a search.

The library code is :mod:`swarm_chem_env.design.learners.rspg` (its docstring has the options,
outputs and determinism); this script is its command line, imported by nothing::

    .venv/bin/python train/rspg_bond_design.py --help
"""

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # before numba is imported (it reads it then)

from swarm_chem_env.design.learners.rspg import main  # noqa: E402

if __name__ == "__main__":
    main()
