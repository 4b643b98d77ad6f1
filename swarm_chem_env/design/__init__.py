"""Inverse design: which bond constraints make a target molecule or shape.

==============  ==============================================================================
module          what
==============  ==============================================================================
``targets``     the Objective interface and its registry: formula, shape (networkx isomorphism),
                mixture and bridge targets; exact and graded scores of a swarm state
``canonical``   the canonical form of bond constraints (one representative per class of
                settings that behave alike), class ids, the MultiDiscrete action encoding
``episodes``    an episode's record and the one early-stop loop (batches; a simulator is a
                batch of one)
``swarm``       the swarm of a design problem and one scored episode (:func:`run_episode`)
``env``         ``swarm_chem_env/BondDesign-v0``, the Gymnasium env (imports gymnasium)
``vector``      its ``VectorEnv`` (all swarms in one compiled batch per step)
``make``        ``design_vector_env``, the learners' way to the right vector env
``bridge``      bridge targets (``bridge:1.5``, ``bridge:moves``): the bridge swarm with its
                anchors placed, runs scored on their connection checks, the designed rules
``bridge_env``  ``swarm_chem_env/BridgeDesign-v0``, the sibling env for bridges
``tally``       what a designer has seen, its proposal, and the one ranking rule
``designers``  the Designer interface (ask / tell): the exhaustive, random and TPE designers
``search``      the search: a designer driven to its budget over a cached episode executor
``learners``    the learners (risk-seeking PG, per-species, PPO) behind ``train/*.py``
==============  ==============================================================================
"""
