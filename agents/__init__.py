"""The baseline policies, under the name the repository's layout gives them.

The code lives in :mod:`swarm_chem_env.agents`; this package re-exports it so that
``from agents import GibbsPolicy`` keeps working. New code: ``from swarm_chem_env.agents
import GibbsPolicy`` (no generic top-level name to collide with another project's).
"""

from swarm_chem_env.agents import GibbsPolicy, RandomPolicy

__all__ = ["GibbsPolicy", "RandomPolicy"]
