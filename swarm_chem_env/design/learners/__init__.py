"""The bond-design learners, as a library (the scripts in ``train/`` are their command lines).

- :mod:`.options`: the options every design learner takes (:class:`~.options.DesignEnvArgs`,
  parsed by :func:`~.options.parse_args`) and the env keyword arguments they make;
- :mod:`.rspg`: the risk-seeking policy-gradient learner (``train/rspg_bond_design.py``);
- :mod:`.per_species`: independent risk-seeking learners, one per species
  (``train/marl_bond_design.py``);
- :mod:`.ppo`: Stable-Baselines3 PPO (``train/ppo_bond_design.py``) and :mod:`.evaluate`, a
  saved PPO policy on a target (``train/evaluate.py``).

Each has ``main(argv) -> summary``, the script's command line as a function. What a learner has
seen is a tally of :mod:`swarm_chem_env.design.tally`, ranked by the same rule as the searches.
The risk-seeking and per-species learners are also
:class:`~swarm_chem_env.design.designers.Designer` objects (``ask(k)`` / ``tell(evaluations)``):
``swarm-chem design search --method rspg`` drives the first on the search's evaluation.
Importing this package needs neither torch nor Stable-Baselines3; training does.
"""
