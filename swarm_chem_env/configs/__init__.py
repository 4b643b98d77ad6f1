"""Configuration: the dataclasses (:mod:`.schema`), the authors' YAML format (:mod:`.authors`),
the paper's experiments (:mod:`.presets`), and :func:`load_config`, which takes any of them."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import presets
from .authors import from_reference_dicts, from_reference_yaml, read_yaml
from .presets import PRESETS
from .schema import (
    AUTHORS_RADIUS_TO_METRES,
    AnchorMove,
    ConfigError,
    ControllerConfig,
    Species,
    SwarmConfig,
    WorldConfig,
)

__all__ = ["AnchorMove", "ConfigError", "ControllerConfig", "Species", "SwarmConfig", "WorldConfig",
           "AUTHORS_RADIUS_TO_METRES", "PRESETS", "from_reference_yaml", "load_config"]


def load_config(spec: str | Path | SwarmConfig | Mapping, **overrides: Any) -> SwarmConfig:
    """A :class:`SwarmConfig` from a preset name, a YAML path (ours or the authors'), a mapping
    (ours, or the authors' with a ``robots`` table) or a config; keyword ``overrides`` go through
    :meth:`SwarmConfig.replace`."""
    if isinstance(spec, SwarmConfig):
        cfg = spec
    elif isinstance(spec, Mapping):
        if "robots" in spec:
            cfg = from_reference_dicts(spec, None, name=str(spec.get("name", "custom")))
        else:
            cfg = SwarmConfig.from_dict(spec)
    elif isinstance(spec, (str, Path)):
        s = str(spec)
        if s in PRESETS:
            cfg = presets.get(s)
        elif s.endswith((".yaml", ".yml")) or Path(s).exists():
            doc = read_yaml(Path(s))
            if isinstance(doc, Mapping) and "robots" in doc:
                sim = Path(s).with_name("sim.yaml")
                cfg = from_reference_dicts(doc, read_yaml(sim) if sim.is_file() else None,
                                           Path(s).stem)
            else:
                cfg = SwarmConfig.from_dict(doc, where=s)
        else:
            raise ConfigError(
                f"config {s!r}: expected a preset name {sorted(PRESETS)} or a YAML file, "
                "found neither"
            )
    else:
        raise ConfigError(f"config: expected a preset name, YAML path, mapping or SwarmConfig, "
                          f"found {type(spec).__name__!r}")
    return cfg.replace(**overrides) if overrides else cfg
