"""PettingZoo adapters over the simulator (this subpackage, unlike the core, imports pettingzoo).

- :mod:`.parallel` — ``swarm_chem_v0``: ``parallel_env`` (ParallelEnv), ``env`` (AEC),
  ``raw_env``, ``agent_names``, ``record_episode``;
- :mod:`.rewards` — ``MoleculeCountReward``, ``BondSatisfactionReward``.
"""

from .parallel import (
    SwarmChemParallelEnv,
    agent_names,
    env,
    parallel_env,
    raw_env,
    record_episode,
)
from .rewards import BondSatisfactionReward, MoleculeCountReward

__all__ = ["SwarmChemParallelEnv", "agent_names", "env", "parallel_env", "raw_env",
           "record_episode", "BondSatisfactionReward", "MoleculeCountReward"]
