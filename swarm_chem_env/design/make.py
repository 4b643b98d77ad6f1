"""The learners' way to the right vector design env for their options (imports gymnasium).

:func:`design_vector_env` reads what the objective declares (:func:`.targets.objective_class`):
an objective scored on a run (a bridge) gets :class:`~.bridge_env.BridgeDesignVectorEnv`, one
scored on a state :class:`~.vector.BondDesignVectorEnv` (or, with ``composition``,
:class:`~.vector.SequentialDesignVectorEnv`). It sits above both env modules, so neither
imports the other's dispatch.
"""

from __future__ import annotations

from typing import Any

from .bridge_env import BridgeDesignVectorEnv
from .targets import objective_class
from .vector import BondDesignVectorEnv, SequentialDesignVectorEnv

__all__ = ["design_vector_env"]


def design_vector_env(num_envs: int = 8, **env_kwargs: Any):
    """The vector design env for ``env_kwargs``: a :class:`~.bridge_env.BridgeDesignVectorEnv`
    for bridge targets (``"bridge:1.5"``, a list of them), a :class:`SequentialDesignVectorEnv`
    with ``composition``, else a :class:`BondDesignVectorEnv`. All have the ``decide`` verb of
    the learners."""
    t = env_kwargs.get("target", "H2O")
    first = t[0] if isinstance(t, (list, tuple)) and t else t
    if objective_class(first).scored_on == "run":
        return BridgeDesignVectorEnv(num_envs, **env_kwargs)
    if env_kwargs.get("composition") is not None:
        return SequentialDesignVectorEnv(num_envs, **env_kwargs)
    return BondDesignVectorEnv(num_envs, **env_kwargs)
