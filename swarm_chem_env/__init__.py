"""swarm_chem_env: chemistry-inspired pattern formation with robotic swarms.

Physics and bond rules (numpy/numba) live in this package's core modules; the PettingZoo and
Gymnasium adapters are imported lazily (``swarm_chem_env.parallel_env``, ``swarm_chem_env.env``)
so that the core never imports them.
"""

from __future__ import annotations

from .configs import (
    PRESETS,
    ConfigError,
    ControllerConfig,
    Species,
    SwarmConfig,
    WorldConfig,
    from_reference_yaml,
    load_config,
)
from .physics.constraints import Constraints
from .simulator import RunResult, Simulator, StepMetrics, run_swarm
from .state import StateFileError, SwarmState, load_state, save_state
from .swarm_batch import SwarmBatch

__version__ = "0.1.0"

__all__ = [
    "ConfigError", "Constraints", "ControllerConfig", "Species", "SwarmConfig", "WorldConfig",
    "from_reference_yaml", "load_config", "PRESETS", "RunResult", "Simulator", "StepMetrics",
    "run_swarm", "SwarmBatch", "SwarmState", "StateFileError", "load_state", "save_state", "parallel_env",
    "env", "__version__",
]


def __getattr__(name):
    if name in ("parallel_env", "env", "raw_env"):
        from .envs import parallel as _p

        return getattr(_p, name)
    raise AttributeError(f"module 'swarm_chem_env' has no attribute {name!r}")


def _register_gymnasium_envs() -> None:
    """``gymnasium.make("swarm_chem_env/BondDesign-v0", ...)`` after ``import swarm_chem_env``
    (the entry point is a string: the env module loads only when the env is made)."""
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:  # pragma: no cover - gymnasium is a core dependency
        return
    if "swarm_chem_env/BondDesign-v0" not in registry:
        register(id="swarm_chem_env/BondDesign-v0",
                 entry_point="swarm_chem_env.design.env:BondDesignEnv",
                 vector_entry_point="swarm_chem_env.design.vector:BondDesignVectorEnv")
    if "swarm_chem_env/BridgeDesign-v0" not in registry:
        register(id="swarm_chem_env/BridgeDesign-v0",
                 entry_point="swarm_chem_env.design.bridge_env:BridgeDesignEnv",
                 vector_entry_point="swarm_chem_env.design.bridge_env:BridgeDesignVectorEnv")


_register_gymnasium_envs()
