"""Training scripts (CleanRL style: one leaf script per algorithm) for the inverse-design env.

Each is the command line of a learner of :mod:`swarm_chem_env.design.learners`
(``rspg_bond_design.py``, ``marl_bond_design.py``, ``ppo_bond_design.py``, ``evaluate.py``);
nothing imports them: code that trains a learner calls the package's ``main(argv)``.
"""
