"""The compiled kernels' inputs as a few typed records (numba takes namedtuples of arrays and
scalars as arguments, and unpacks them at no cost).

Every kernel of the step reads its inputs from these records instead of long positional lists;
no kernel takes more than eight arguments. A record is the same for one swarm and for B swarms
(then every per-swarm array has a leading axis b):

=================  =========================================================================
record             fields
=================  =========================================================================
:data:`StepState`  the swarm's arrays a step reads and changes: positions, velocities,
                   headings (changed in place), species, anchors, the bond lists (replaced)
:data:`StepTables` the species tables: each robot's bound (int32), orbitals (S, S), the
                   types' bounds (S,), the bond precedence, masses, the pair table
:data:`StepControl` the controller: sensing range λ, float and int parameters
                   (:func:`.sampler.controller_params`), robot ids (the draws' streams),
                   the run seed (uint64)
:data:`StepArena`  the arena's parameters, each robot's kinematics kind, the kinematics gains
:data:`Motion`     the move's constants: dt, v_max, whether the bound is l2
:data:`Partition`  a bond partition: bond lists (n, S, M), counts (n, S), saturated (n,)
:data:`Sensed`     neighbour lists (CSR start (n + 1,), index) and the rows' neighbour slots
:data:`Walls`      the arena as an observation row sees it: kind, parameters, features F
:data:`Sampler`    the sampler's tables: float and int parameters, masses, the pair table,
                   the arena's parameters (what :func:`.sampler.gibbs_velocities` reads
                   besides the rows, robot ids, step and seed)
=================  =========================================================================
"""

from __future__ import annotations

from collections import namedtuple

__all__ = ["Motion", "Partition", "Sampler", "Sensed", "StepArena", "StepControl",
           "StepState", "StepTables", "Walls"]

StepState = namedtuple("StepState", "pos vel heading species anchor bonds counts bounded")
StepTables = namedtuple("StepTables", "bound_r orbitals bound_t prec mass pair")
StepControl = namedtuple("StepControl", "lam fparams iparams ids seed")
StepArena = namedtuple("StepArena", "params kinds kparams")
Motion = namedtuple("Motion", "dt vmax l2")
Partition = namedtuple("Partition", "bonds counts bounded")
Sensed = namedtuple("Sensed", "start index k_slots")
Walls = namedtuple("Walls", "kind params n_wall")
Sampler = namedtuple("Sampler", "fparams iparams mass pair arena_params")
