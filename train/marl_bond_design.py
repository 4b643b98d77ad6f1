"""Independent risk-seeking learners, one per species, on the per-type PettingZoo env.

The library code is :mod:`swarm_chem_env.design.learners.per_species` (its docstring and
:mod:`~swarm_chem_env.design.learners.rspg`'s have the options and outputs); this script is
its command line, imported by nothing::

    .venv/bin/python train/marl_bond_design.py --help
"""

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # before numba is imported (it reads it then)

from swarm_chem_env.design.learners.per_species import main  # noqa: E402

if __name__ == "__main__":
    main()
