"""The authors' YAML format (spec §3), loaded unchanged.

``config/<experiment>.yaml`` holds the ``robots:`` table (type, mass, radius, charge, amount,
bound, orbitals per species name); ``sim.yaml`` the flat scalars the authors' node reads
(sensing, safezone, velocity, dt, worldsize, seed) and GUI/logging keys it reads but that do not
change the model. As in the authors' node, ``world: 10`` is ignored (the node reads
``worldsize``, so W = 5), ``radius`` is converted from drawing units to metres, and the
controller constants are the code's.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .schema import (
    AUTHORS_RADIUS_TO_METRES,
    ConfigError,
    Species,
    SwarmConfig,
    WorldConfig,
    check_keys,
    fail,
    number,
)

__all__ = ["from_reference_yaml", "from_reference_dicts", "read_yaml"]

_REF_ROBOT_KEYS = ("type", "mass", "radius", "charge", "amount", "bound", "orbitals")
# sim.yaml scalars: the ones the node reads, and the GUI/logging ones it reads but we ignore.
_REF_SIM_MAP = {"sensing": "sensing", "safezone": "safezone", "velocity": "v_max", "dt": "dt",
                "worldsize": "half_width"}
_REF_SIM_IGNORED = ("gui", "show_velocity", "show_sensing", "show_id", "show_obstacles",
                    "show_bounding", "babystep", "log", "iterations", "world")


def from_reference_dicts(species_doc: Mapping, sim_doc: Mapping | None, name: str) -> SwarmConfig:
    where = "robots"
    robots = species_doc.get("robots")
    if not isinstance(robots, Mapping) or not robots:
        raise fail(where, "a non-empty mapping of species name -> parameters", robots)
    extra = [k for k in species_doc if k != "robots"]
    sim = dict(sim_doc or {})
    if sim_doc is None and extra:  # a single file holding both tables
        sim = {k: species_doc[k] for k in extra if k != "name"}
    entries = []
    for sname, params in robots.items():
        w = f"robots.{sname}"
        if not isinstance(params, Mapping):
            raise fail(w, "a mapping of type, mass, radius, charge, amount, bound, orbitals",
                        params)
        check_keys(w, params, _REF_ROBOT_KEYS + ("anchor",))
        missing = [k for k in _REF_ROBOT_KEYS if k not in params]
        if missing:
            raise ConfigError(f"{w}: expected keys {list(_REF_ROBOT_KEYS)}, missing {missing}")
        t = number(f"{w}.type", params["type"], integer=True)
        entries.append((t, str(sname), params))
    types = sorted(t for t, _, _ in entries)
    if types != list(range(len(entries))):
        raise fail("robots.*.type", f"type indices 0..{len(entries) - 1}, each once", types)
    species = []
    for _t, sname, p in sorted(entries, key=lambda e: e[0]):
        species.append(Species(
            name=sname, mass=p["mass"], charge=p["charge"], count=p["amount"], bound=p["bound"],
            orbitals=tuple(p["orbitals"]) if isinstance(p["orbitals"], list) else p["orbitals"],
            radius=number(f"robots.{sname}.radius", p["radius"], positive=True)
            * AUTHORS_RADIUS_TO_METRES,
            anchor=bool(p.get("anchor", False)),
        ))
    check_keys("sim.yaml", sim, tuple(_REF_SIM_MAP) + _REF_SIM_IGNORED + ("seed",))
    world = {_REF_SIM_MAP[k]: v for k, v in sim.items() if k in _REF_SIM_MAP}
    seed = sim.get("seed", 1)
    return SwarmConfig(species=tuple(species), world=WorldConfig(**world), seed=seed, name=name)


def from_reference_yaml(species_path: str | Path, sim_path: str | Path | None = None,
                        *, name: str | None = None) -> SwarmConfig:
    """Load the authors' YAML files unchanged (spec §3).

    ``species_path`` holds the ``robots:`` table (type, mass, radius, charge, amount, bound,
    orbitals); ``sim_path`` the flat ``sim.yaml`` scalars (sensing, safezone, velocity, dt, seed).
    As in the authors' node, ``world: 10`` is ignored (the node reads ``worldsize``, so W = 5),
    ``radius`` is converted from drawing units to metres, and controller constants are the code's.
    """
    species_path = Path(species_path)
    sdoc = read_yaml(species_path)
    simdoc = read_yaml(Path(sim_path)) if sim_path is not None else None
    return from_reference_dicts(sdoc, simdoc, name or species_path.stem)



def read_yaml(path: Path) -> Any:
    """The parsed YAML document at ``path``; a :class:`ConfigError` naming the file otherwise."""
    import yaml

    if not path.is_file():
        raise ConfigError(f"config file {str(path)!r}: expected an existing YAML file, found none")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {str(path)!r}: not valid YAML ({exc})") from None
