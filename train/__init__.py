"""Training scripts (CleanRL style: one file per algorithm) for the inverse-design env.

``train/ppo_bond_design.py`` trains SB3 PPO on ``swarm_chem_env/BondDesign-v0``;
``train/evaluate.py`` evaluates a saved policy on a target, trained on or not.
"""
