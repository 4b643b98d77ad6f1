"""Multi-agent RL on the swarm: named tasks, a batched env, trainers and evaluation.

- :mod:`.tasks`: the task registry (``water-mini``, ``methane-mini``, ``polyamines-mini`` and
  the paper's ``water`` / ``methane`` for transfer);
- :mod:`.batch`: :class:`SwarmBatchEnv`, B swarms stepped in one compiled call (numpy only);
- :mod:`.torchrl_env` (needs the ``torchrl`` extra): the batched env as a TorchRL ``EnvBase`` with
  batch size ``[B]`` and an agent dimension, as VMAS exposes its scenarios;
- :mod:`.models`, :mod:`.ppo`, :mod:`.imitation` (torch): shared-parameter IPPO / MAPPO on
  TorchRL's losses with an MLP or a DeepSets neighbour encoder, and behaviour cloning of
  ``GibbsPolicy``;
- :mod:`.evaluate`: any controller on a task over fresh seeds — curves and tables.
"""

from .batch import SwarmBatchEnv
from .tasks import REWARDS, TASKS, Task, get_task, register_task

__all__ = ["SwarmBatchEnv", "Task", "TASKS", "REWARDS", "get_task", "register_task"]
