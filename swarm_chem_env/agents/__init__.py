"""Baseline policies for the swarm_chem_v0 ParallelEnv: the paper's Gibbs controller, random.

``from swarm_chem_env.agents import GibbsPolicy`` (the repository's top-level ``agents``
package re-exports them: ``from agents import GibbsPolicy`` works too).
"""

from .gibbs import GibbsPolicy, RandomPolicy

__all__ = ["GibbsPolicy", "RandomPolicy"]
