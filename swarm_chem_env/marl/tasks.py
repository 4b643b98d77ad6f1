"""Named multi-agent tasks on the swarm: a small registry, as VMAS has scenarios.

A :class:`Task` fixes everything a training run and its evaluation must agree on: the swarm (a
paper preset, or a smaller copy of one at the paper's density), the horizon, the number of
neighbour slots K of the observation, the reward, the target molecule whose *complete* copies
are the score, and what "solved" means. Every task keeps the paper's four species types in the
observation (S = 4: hydrogen, oxygen, nitrogen, carbon; absent ones have count 0), so one shared
policy sees the same row layout on every task and can run unchanged on another swarm size.

==================  =====================  ========  ===  ==========  ===========================
task                swarm                  horizon   K    target      solved when (at horizon)
==================  =====================  ========  ===  ==========  ===========================
``water-mini``      24 H + 12 O, W 2.236   500       8    H2O (12)    >= 11 complete H2O
``methane-mini``    24 H + 6 C, W 2.041    500       8    CH4 (6)     >= 5 complete CH4
``polyamines-mini`` 24 H + 6 N + 6 C,      500       8    C2H8N2 (3)  >= 2 complete C2H8N2
                    W 2.236
``water``           the paper's 180        5000      8    H2O (60)    >= 57 complete H2O
``methane``         the paper's 180        5000      8    CH4 (36)    >= 34 complete CH4
==================  =====================  ========  ===  ==========  ===========================

The arena half-width is W = 5·√(N / 180) m: the paper's density (180 robots in a 10 m square).
The full-size tasks are for evaluation and transfer (a policy trained on a mini task run on the
paper's swarm). K = 8 is the slots a learned policy reads (its eight nearest neighbours);
``GibbsPolicy`` is evaluated as the paper's controller, with ``gibbs_k`` = 48 slots (the env's
default: nothing is cut in the paper's presets), on every task.

The reward (:data:`REWARDS`) is computed batched by :class:`~swarm_chem_env.marl.SwarmBatchEnv`:

- ``"census"`` (default): per robot, 1 while it belongs to a complete target molecule, else 0 —
  dense and local, so an episode's return is the robot-steps spent in finished molecules (fast
  assembly earns more);
- ``"census_delta"``: team, the change in the number of complete target molecules;
- ``"molecules_delta"``: team, the change of the paper's molecule metric
  (:class:`~swarm_chem_env.envs.rewards.MoleculeCountReward` ``"delta"``);
- ``"bond_satisfaction"``: per robot, bonds held / capacity
  (:class:`~swarm_chem_env.envs.rewards.BondSatisfactionReward`).

Numpy only: no torch, gymnasium or pettingzoo here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..chemistry import parse_atoms
from ..configs import SwarmConfig, load_config

__all__ = ["Task", "TASKS", "REWARDS", "get_task", "register_task", "target_counts"]

REWARDS = ("census", "census_delta", "molecules_delta", "bond_satisfaction")


def _paper_density(preset: str, **counts: int) -> SwarmConfig:
    c = load_config(preset).with_counts(**counts)
    n = sum(s.count for s in c.species)
    return c.replace(half_width=5.0 * math.sqrt(n / 180.0), name=f"{preset}-mini")


@dataclass(frozen=True)
class Task:
    """One named task (see the module docstring).

    name : registry key; preset : the paper preset the swarm copies; counts : robot counts by
    species (empty: the preset's own); horizon : steps per episode (all swarms truncate
    together); k_neighbours : neighbour slots K of the observation; target : the molecule
    formula whose complete copies are scored (Hill order); reward : one of :data:`REWARDS`;
    solved_at : complete target molecules at the horizon that count as solved;
    gibbs_k : neighbour slots given to ``GibbsPolicy`` when it is evaluated on this task.
    """

    name: str
    preset: str
    counts: tuple[tuple[str, int], ...]
    horizon: int
    k_neighbours: int
    target: str
    solved_at: int
    reward: str = "census"
    gibbs_k: int = 48
    doc: str = ""

    def config(self) -> SwarmConfig:
        """The task's swarm as a :class:`~swarm_chem_env.configs.SwarmConfig`."""
        if not self.counts:
            return load_config(self.preset)
        return _paper_density(self.preset, **dict(self.counts))

    @property
    def n_robots(self) -> int:
        return sum(s.count for s in self.config().species)

    @property
    def max_target(self) -> int:
        """The most complete target molecules the swarm's composition allows."""
        c = self.config()
        need = target_counts(c, self.target)
        have = [s.count for s in c.species]
        return min(have[k] // need[k] for k in range(len(need)) if need[k] > 0)

    def with_options(self, **changes) -> Task:
        """A copy with fields changed (e.g. ``horizon=100`` for a smoke run)."""
        return dataclasses.replace(self, **changes)


def target_counts(config: SwarmConfig, formula: str) -> tuple[int, ...]:
    """Per species type, how many robots of that type one ``formula`` molecule holds (types
    sharing a symbol: the first of them; the paper's presets give each type its own)."""
    symbols = config.symbols
    out = [0] * len(symbols)
    try:
        atoms = parse_atoms(formula, symbols)
    except ValueError:
        atoms = []
    if not atoms:
        raise ValueError(f"target: expected a formula over the config's symbols {symbols}, "
                         f"found {formula!r}")
    for sym, n in atoms:
        out[symbols.index(sym)] += n
    return tuple(out)


TASKS: dict[str, Task] = {}


def register_task(task: Task) -> Task:
    """Add ``task`` to :data:`TASKS` (its name must be new); returns it."""
    if task.name in TASKS:
        raise ValueError(f"register_task: a task named {task.name!r} exists; pick another name")
    if task.reward not in REWARDS:
        raise ValueError(f"task {task.name!r}: reward expected one of {list(REWARDS)}, found "
                         f"{task.reward!r}")
    target_counts(task.config(), task.target)
    TASKS[task.name] = task
    return task


def get_task(task) -> Task:
    """A :class:`Task` from its name (or the task itself)."""
    if isinstance(task, Task):
        return task
    t = TASKS.get(task)
    if t is None:
        raise ValueError(f"task: expected one of {sorted(TASKS)}, found {task!r}; see "
                         "swarm_chem_env.marl.tasks")
    return t


register_task(Task("water-mini", "water", (("hydrogen", 24), ("oxygen", 12)), 500, 8, "H2O",
                   11, doc="24 H + 12 O at the paper's density: at most 12 H2O"))
register_task(Task("methane-mini", "methane", (("hydrogen", 24), ("carbon", 6)), 500, 8,
                   "CH4", 5, doc="24 H + 6 C at the paper's density: at most 6 CH4"))
register_task(Task("polyamines-mini", "polyamines",
                   (("hydrogen", 24), ("nitrogen", 6), ("carbon", 6)), 500, 8, "C2H8N2", 2,
                   doc="24 H + 6 N + 6 C at the paper's density: at most 3 C2H8N2"))
register_task(Task("water", "water", (), 5000, 8, "H2O", 57, gibbs_k=48,
                   doc="the paper's 120 H + 60 O (Sec. IV-A): at most 60 H2O"))
register_task(Task("methane", "methane", (), 5000, 8, "CH4", 34, gibbs_k=48,
                   doc="the paper's 144 H + 36 C (Sec. IV-A): at most 36 CH4"))
