"""Inverse design: which bond constraints make a target molecule or shape.

==============  ==============================================================================
module          what
==============  ==============================================================================
``targets``     formula, shape (networkx isomorphism) and mixture targets; exact and graded
                scores of a swarm state
``canonical``   the canonical form of bond constraints (one representative per class of
                settings that behave alike), class ids, the MultiDiscrete action encoding
``swarm``       the swarm of a design problem and one scored episode (:func:`run_episode`)
``env``         ``swarm_chem_env/BondDesign-v0``, the Gymnasium env (imports gymnasium)
``vector``      its ``VectorEnv`` (all swarms in one compiled batch per step) and
                ``design_vector_env``, the learners' way to the right vector env
``bridge``      bridge targets (``bridge:1.5``, ``bridge:moves``): the bridge swarm with its
                anchors placed, runs scored on their connection checks, the designed rules
``bridge_env``  ``swarm_chem_env/BridgeDesign-v0``, the sibling env for bridges
``search``      exhaustive, random and TPE (Optuna) search over the canonical classes, cached
==============  ==============================================================================
"""
