"""Baseline policies for the swarm_chem_v0 ParallelEnv: the paper's Gibbs controller, random."""

from .gibbs import GibbsPolicy, RandomPolicy

__all__ = ["GibbsPolicy", "RandomPolicy"]
