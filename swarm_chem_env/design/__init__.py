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
``search``      exhaustive, random and TPE (Optuna) search over the canonical classes, cached
==============  ==============================================================================
"""
