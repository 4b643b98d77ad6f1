"""Shared-parameter IPPO / MAPPO on a multi-agent swarm task (TorchRL).

The library code is :mod:`swarm_chem_env.marl.ppo`; this script is its command line, imported
by nothing::

    .venv/bin/python train/marl_ppo.py --help
"""

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # before numba is imported (it reads it then)

from swarm_chem_env.marl.ppo import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
