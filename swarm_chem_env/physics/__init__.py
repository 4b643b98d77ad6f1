"""The numerics, one concept per module (compiled with numba; no gymnasium/pettingzoo here).

==================  ========================================================================
module              what
==================  ========================================================================
``constraints``     the bond constraints (bound, orbitals) as one value, checked once
``tables``          the species tables (orbitals, bound, mass, charge, precedence,
                    interaction matrices) compiled once from a config, swappable mid-run
``neighbours``      who senses whom: cell-grid neighbour lists within λ, sorted by distance
``bonds``           the Octet-rule bond partition (the authors' ``updateBinding``)
``arena``           the walls: what a robot senses of them and their energy term
``observation``     a robot's local observation row (the env's, the policy's, the core's)
``potential``       the Coulomb–Buckingham pair function Φ(r; Q)
``sampler``         the GRF energy of candidate velocities and the Metropolis–Hastings sampler
``kinematics``      how a commanded velocity becomes motion (holonomic Euler; differential
                    drive with the Gazebo and real-robot heading controllers)
``fixedmath``       exp, log, sin, cos, atan2 from IEEE arithmetic: the same bits everywhere
``rng``             counter-based random draws keyed by (seed, stream, step, robot)
``records``         the kernels' inputs as a few typed records (state, tables, controller,
                    arena, ...): no kernel takes more than eight arguments
``step``            one whole iteration as a single compiled call; n iterations, B swarms
==================  ========================================================================
"""

from .constraints import Constraints

__all__ = ["Constraints"]
