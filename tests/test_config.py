"""Config: presets match the authors' files, both YAML formats load, bad input fails clearly."""

from __future__ import annotations

import dataclasses

import pytest

from swarm_chem_env import ConfigError, Species, SwarmConfig, from_reference_yaml, load_config


@pytest.mark.parametrize("name", ["water", "methane", "polyamines", "oxocarbon"])
def test_presets_equal_the_authors_yaml(reference_dir, name):
    ref = from_reference_yaml(reference_dir / f"{name}.yaml", reference_dir / "sim.yaml")
    assert ref == load_config(name)


def test_authors_yaml_quirks(reference_dir):
    cfg = from_reference_yaml(reference_dir / "water.yaml", reference_dir / "sim.yaml")
    # `world: 10` is ignored: the node reads `worldsize`, never set, so W = 5 (spec §2.1, §7.11)
    assert cfg.world.half_width == 5.0
    assert (cfg.world.sensing, cfg.world.safezone, cfg.world.v_max, cfg.world.dt) == (
        0.8, 0.8, 1.0, 0.02)
    assert cfg.species_names == ("hydrogen", "oxygen", "nitrogen", "carbon")  # by `type`
    # robots are created in alphabetical order: carbon, hydrogen, nitrogen, oxygen
    assert [cfg.species[k].name for k in cfg.spawn_blocks] == [
        "carbon", "hydrogen", "nitrogen", "oxygen"]
    assert cfg.n_robots == 180
    assert cfg.species[0].radius == pytest.approx(53.0 * 0.0018)
    # load_config finds sim.yaml beside a species file
    assert load_config(reference_dir / "methane.yaml") == load_config("methane")


def test_paper_constants_in_presets():
    c = load_config("water")
    assert c.controller.mh_iterations == 100 and c.controller.burn_in_index == 60
    assert c.controller.proposal_sigma == 0.2 and c.controller.temperature == 1.0
    assert c.precedence_order == (3, 2, 1, 0)
    ox = load_config("oxocarbon", precedence="charge")
    assert ox.precedence_order == (1, 3, 2, 0)  # O (15) before C (10) by charge


def test_own_yaml_round_trip(tmp_path):
    cfg = load_config("polyamines", seed=9, velocity_bound="l2")
    path = tmp_path / "p.yaml"
    cfg.to_yaml(path)
    assert load_config(path) == cfg
    assert SwarmConfig.from_dict(cfg.to_dict()) == cfg


def test_no_flat_attribute_access_but_flat_replace():
    c = load_config("water")
    assert c.world.sensing == 0.8 and c.controller.mh_iterations == 100
    with pytest.raises(AttributeError):
        c.sensing  # noqa: B018 -- world fields live on c.world only
    d = c.replace(sensing=0.5, proposal_sigma=0.1, seed=3)
    assert (d.world.sensing, d.controller.proposal_sigma, d.seed) == (0.5, 0.1, 3)
    assert c.world.sensing == 0.8  # frozen original untouched
    with pytest.raises(ConfigError, match="unknown field 'sensnig'"):
        c.replace(sensnig=1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.seed = 4  # type: ignore[misc]


def _species(**kw):
    base = dict(name="x", mass=1.0, charge=1.0, count=2, bound=1, orbitals=(1,))
    base.update(kw)
    return Species(**base)


@pytest.mark.parametrize("kw, match", [
    (dict(count=-1), r"count: expected a count >= 0, found -1"),
    (dict(bound=3, orbitals=(2,)), r"bound=3 exceeds the sum of its orbitals \(2\)"),
    (dict(mass="heavy"), r"mass: expected a number, found 'heavy'"),
    (dict(mass=-1.0), r"mass: expected a value > 0"),
    (dict(orbitals=(1, -1)), r"orbitals: expected non-negative capacities"),
    (dict(orbitals="11"), r"orbitals: expected a list of integers"),
    (dict(count=1.5), r"count: expected an integer, found 1.5"),
    (dict(bound=0), r"bound: expected a total bond capacity >= 1"),
])
def test_species_validation(kw, match):
    with pytest.raises(ConfigError, match=match):
        _species(**kw)


def test_swarm_validation():
    h = _species(name="h")
    with pytest.raises(ConfigError, match=r"orbitals has length 1, expected 2"):
        SwarmConfig((h, _species(name="o")))
    with pytest.raises(ConfigError, match="at least one robot"):
        SwarmConfig((_species(count=0),))
    with pytest.raises(ConfigError, match="at least one species"):
        SwarmConfig(())
    lonely = Species("o", 1.0, 1.0, count=3, bound=1, orbitals=(0, 1))
    other = Species("c", 1.0, 1.0, count=3, bound=1, orbitals=(0, 1))
    with pytest.raises(ConfigError, match="species 'o': can bond with nothing"):
        SwarmConfig((lonely, other))
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['colour'\]"):
        SwarmConfig.from_dict({"species": [dict(name="h", mass=1, charge=1, count=2, bound=1,
                                                orbitals=[1], colour="red")]})
    with pytest.raises(ConfigError, match=r"world: unknown key\(s\) \['size'\]"):
        SwarmConfig.from_dict({"species": [dict(name="h", mass=1, charge=1, count=2, bound=1,
                                                orbitals=[1])], "world": {"size": 3}})
    with pytest.raises(ConfigError, match="velocity_bound: expected one of"):
        load_config("water", velocity_bound="l3")
    with pytest.raises(ConfigError, match="preset name"):
        load_config("seawater")


def test_reference_format_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("robots:\n  hydrogen:\n    type: 0\n    mass: 1.0\n    charge: 5.0\n"
                   "    amount: 10\n    bound: 1\n    orbitals: [1]\n")
    with pytest.raises(ConfigError,
                       match=r"robots.hydrogen: expected keys .*, missing \['radius'\]"):
        load_config(bad)
    bad.write_text("robots:\n  hydrogen:\n    type: 0\n    mass: 1.0\n    radius: 5.0\n"
                   "    charge: 5.0\n    amount: many\n    bound: 1\n    orbitals: [1]\n")
    with pytest.raises(ConfigError, match=r"count: expected an integer, found 'many'"):
        load_config(bad)


def test_radii_are_the_species_radii_in_type_order():
    from swarm_chem_env import load_config

    cfg = load_config("methane")
    assert cfg.radii == tuple(float(s.radius) for s in cfg.species)
    assert len(cfg.radii) == cfg.n_species
