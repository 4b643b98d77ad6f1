"""Pages generated from the code at docs build time (``docs/conf.py`` runs :func:`write_all`).

- ``_generated/cli.md``: every ``swarm-chem`` parser's ``--help``, exactly as the CLI prints it;
- ``_generated/config.md``: every YAML key of a config (species, world, controller, the swarm
  itself, anchor moves) with its type, default and meaning;
- ``_generated/presets.md``: the presets' swarms (species, counts, bounds, capacities);
- ``_generated/envs/*.md``: one card per environment, its import line, agents, spaces and
  arguments measured on a constructed env, and the module docstring (autodoc).

The output directory is git-ignored; nothing here is hand-edited. ``tests/test_docs.py`` checks
that every config field has a meaning here, so a new key cannot go undocumented.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import inspect
import io
import re
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np

# Meanings of the config keys that carry no inline comment in swarm_chem_env/configs/schema.py
# (those that do are read from the comment). Units in brackets.
MEANINGS = {
    "Species.name": "species name (robot names `<name>_<k>` in the env)",
    "Species.mass": "mass (the kinetic energy term's weight) [arbitrary units]",
    "Species.charge": "charge c_i of the Coulomb–Buckingham pair term [arbitrary units]",
    "Species.count": "robots of this species",
    "Species.bound": "bound B^max: total bonds one robot may hold (its valence), 0..max_bond",
    "Species.orbitals": "capacities: orbitals[k] = most bonds towards species k, one per "
                        "species of the table, 0..max_bond",
    "Species.radius": "drawing radius, figures only [m]",
    "Species.anchor": "an anchor robot: never moves (the bridge experiment)",
    "Species.symbol": "chemical symbol used in formulas (default: from the name)",
    "WorldConfig.dim": "spatial dimensions: 2 (the plane) or 3 (the cube [−W, W]³; square "
                       "arena and holonomic robots only)",
    "WorldConfig.arena": '`"square"` (four wall offsets) or `"polygon"` (ray-cast walls)',
    "WorldConfig.walls": "polygon arena: closed polygons of (x, y) vertices [m]; "
                         "default the square of half_width",
    "WorldConfig.n_rays": "polygon arena: wall-sensing rays per robot",
    "WorldConfig.ray_step": "polygon arena: angle between rays [rad]",
    "WorldConfig.ray_range": "polygon arena: ray range [m]; default λ (sensing)",
    "WorldConfig.wall_cutoff": "polygon arena: wall points counted within this [m]; "
                               "default 2·safezone",
    "WorldConfig.line_of_sight": "polygon arena: neighbours behind a wall edge are hidden",
    "WorldConfig.kinematics": '`"holonomic"`, `"unicycle-gazebo"` or `"unicycle-real"` '
                              "for every species without its own",
    "ControllerConfig.temperature": "temperature T of the Gibbs distribution",
    "ControllerConfig.out_of_range_penalty": "energy given to a candidate velocity that would "
                                             "leave an attracting neighbour beyond λ",
    "ControllerConfig.velocity_bound": '`"linf"` per-axis clip (code) or `"l2"` (paper text)',
    "ControllerConfig.precedence": '`"index"` partner types by index (code) or `"charge"`',
    "ControllerConfig.kinetic": '`"band"` (code) or `"bonded"` (paper text) consensus term',
    "ControllerConfig.interaction": '`"code"` interaction rule or `"paper"`',
    "ControllerConfig.precision": '`"float32"` (default) or `"float64"` pair-term arithmetic',
    "SwarmConfig.species": "the species table (a list of species, type index = position)",
    "SwarmConfig.world": "the world table",
    "SwarmConfig.controller": "the controller table",
    "SwarmConfig.seed": "default run seed",
    "SwarmConfig.name": "config name (printed as `preset`)",
    "SwarmConfig.spawn_order": '`"name"`: robots created species by species in alphabetical '
                               'order of names (the authors\' node); `"index"`: type order',
    "SwarmConfig.max_bond": "largest capacity and bound, the width of the bond lists "
                            "(default 4)",
    "AnchorMove.t": "simulated time of the move [s]",
    "AnchorMove.anchor": "index of the anchor among the anchors (id order)",
    "AnchorMove.position": "jump to this (x, y) [m]",
    "AnchorMove.velocity": "or move at this (vx, vy) [m/s] ...",
    "AnchorMove.until": "... until this time [s]",
}


def _fields_with_comments(cls) -> list[tuple[str, str, str, str]]:
    """(name, type, default, meaning) for every dataclass field of ``cls``."""
    comments = {}
    for line in inspect.getsource(cls).splitlines():
        m = re.match(r"\s+(\w+): [^=#]+(?:=[^#]*)?#\s*(.+)$", line)
        if m:
            comments[m.group(1)] = m.group(2).strip()
    rows = []
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            default = f"`{f.default!r}`"
        elif f.default_factory is not dataclasses.MISSING:
            default = "(table)"
        else:
            default = "required"
        meaning = MEANINGS.get(f"{cls.__name__}.{f.name}") or comments.get(f.name)
        if meaning is None:
            raise KeyError(f"config key {cls.__name__}.{f.name} has no meaning: add it to "
                           "docs/generate.py MEANINGS or as a comment in configs/schema.py")
        typ = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
        rows.append((f.name, typ.replace("|", "\\|"), default, meaning.replace("|", "\\|")))
    return rows


def config_page() -> str:
    from swarm_chem_env.configs import schema

    out = ["# Configuration keys", "",
           "Generated from `swarm_chem_env/configs/schema.py`. A YAML config has the top-level "
           "keys of the swarm table, a `species` list, and `world` and `controller` tables; "
           "`swarm-chem simulate FILE.yaml` and `load_config(\"FILE.yaml\")` read it, "
           "`SwarmConfig.to_dict()` writes it. Omitted keys take the default. The authors' "
           "own YAML format (`robots:` …) loads unchanged too.", ""]
    for key, cls in (("top level", schema.SwarmConfig), ("`species:` (one entry each)",
                                                        schema.Species),
                     ("`world:`", schema.WorldConfig), ("`controller:`", schema.ControllerConfig),
                     ("`anchor_schedule:` (one entry per move)", schema.AnchorMove)):
        out += [f"## {key}", "", "| key | type | default | meaning |", "|---|---|---|---|"]
        out += [f"| `{n}` | `{t}` | {d} | {m} |" for n, t, d, m in _fields_with_comments(cls)]
        out.append("")
    out += ["## A complete example", "", "The `water` preset written as YAML "
            "(`load_config(\"water\").to_dict()`):", "", "```yaml"]
    import yaml

    from swarm_chem_env import load_config

    out += [yaml.safe_dump(load_config("water").to_dict(), sort_keys=False).rstrip(), "```", ""]
    return "\n".join(out)


def presets_page() -> str:
    from swarm_chem_env import PRESETS, load_config

    out = ["# Presets", "", "Generated from `swarm_chem_env.configs.presets`. Any name works "
           "wherever a config is taken (`swarm-chem simulate NAME`, `load_config(NAME)`, "
           "`parallel_env(NAME)`). Constraints are written in the "
           "[notation of the concepts page](../concepts.md#constraint-notation).", "",
           "| preset | robots | species (count) | constraints | arena | kinematics |",
           "|---|---:|---|---|---|---|"]
    for name in PRESETS:
        cfg = load_config(name)
        present = [s for s in cfg.species if s.count > 0]
        species = ", ".join(f"{s.name} ({s.count})" for s in present)
        idx = [k for k, s in enumerate(cfg.species) if s.count > 0]
        text = " ".join(
            f"{cfg.symbols[i]}:{cfg.species[i].bound}["
            + " ".join(f"{cfg.symbols[j]}{cfg.species[i].orbitals[j]}" for j in idx) + "]"
            for i in idx)
        n = sum(s.count for s in cfg.species)
        out.append(f"| `{name}` | {n} | {species} | `{text}` | {cfg.world.arena}, "
                   f"W = {cfg.world.half_width} m | {cfg.world.kinematics} |")
    out.append("")
    return "\n".join(out)


def _walk_parsers(parser: argparse.ArgumentParser, path: list[str]):
    yield path, parser
    for action in parser._actions:  # argparse keeps subparsers only here
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk_parsers(sub, [*path, name])


def cli_page() -> str:
    from swarm_chem_env.cli import build_parser

    out = ["# Command line: `swarm-chem`", "",
           "Generated from the parsers (`swarm_chem_env.cli.build_parser`): each section is the "
           "command's `--help`, as printed.", ""]
    for path, parser in _walk_parsers(build_parser(), ["swarm-chem"]):
        buf = io.StringIO()
        with redirect_stdout(buf):
            parser.print_help()
        out += [f"## `{' '.join(path)}`", "", "```text", buf.getvalue().rstrip(), "```", ""]
    return "\n".join(out)


def _space(space) -> str:
    from gymnasium import spaces

    if isinstance(space, spaces.Box):
        lo, hi = np.min(space.low), np.max(space.high)
        return f"`Box({lo:g}..{hi:g}, shape={space.shape}, {space.dtype})`"
    return f"`{space!r}`"


def _signature(obj) -> str:
    sig = inspect.signature(obj)
    params = [p for p in sig.parameters.values() if p.name != "self"]
    return ", ".join(f"`{p.name}={p.default!r}`" if p.default is not p.empty else f"`{p.name}`"
                     for p in params)


def _card(title: str, rows: list[tuple[str, str]], module: str | None, intro: str) -> str:
    out = [f"# {title}", "", intro, "", "| | |", "|---|---|"]
    out += [f"| {k} | {v} |" for k, v in rows]
    if module is not None:
        out += ["", "## From the module's docstring", "", "```{eval-rst}",
                f".. automodule:: {module}", "   :no-members:", "```"]
    return "\n".join([*out, ""])


def env_cards() -> dict[str, str]:
    import gymnasium as gym

    import swarm_chem_env
    from swarm_chem_env.design.parallel import BondDesignParallelEnv
    from swarm_chem_env.envs.parallel import raw_env

    cards = {}
    pe = swarm_chem_env.parallel_env("water")
    a0 = pe.possible_agents[0]
    common = [("Agents (water)", f"{len(pe.possible_agents)}: `{pe.possible_agents[0]}` … "
                                 f"`{pe.possible_agents[-1]}`"),
              ("Action space", _space(pe.action_space(a0))),
              ("Observation space", _space(pe.observation_space(a0))),
              ("State space", _space(pe.state_space)),
              ("Arguments", "`config` (preset, YAML path or `SwarmConfig`), "
                            + _signature(raw_env.__init__).split(", ", 1)[1])]
    cards["swarm_chem_v0"] = _card(
        "`swarm_chem_v0` (PettingZoo ParallelEnv)",
        [("Import", "`from swarm_chem_env import parallel_env`"), ("API", "Parallel"), *common],
        "swarm_chem_env.envs.parallel",
        "One agent per robot; the agents' velocity commands replace the paper's controller. "
        "Values below measured on `parallel_env(\"water\")`. Stepped with "
        "`swarm_chem_env.agents.GibbsPolicy` it follows the simulator bit for bit "
        "([tutorial](../../tutorials/gibbs.md)).")
    cards["swarm_chem_v0_aec"] = _card(
        "`swarm_chem_v0`, AEC form", [("Import", "`from swarm_chem_env import env`"),
                                      ("API", "AEC (PettingZoo `parallel_to_aec` of the parallel "
                                              "env)"), *common],
        None,
        "The same env stepped one agent at a time: `swarm_chem_env.env(\"water\")`, "
        "PettingZoo's `parallel_to_aec` of the parallel env; every argument, space, reward and "
        "info is the [parallel card](swarm_chem_v0.md)'s.")
    de = gym.make("swarm_chem_env/BondDesign-v0", target="H2O")
    cards["bond_design"] = _card(
        "`swarm_chem_env/BondDesign-v0` (Gymnasium)",
        [("Import", '`import swarm_chem_env; gymnasium.make("swarm_chem_env/BondDesign-v0", '
                    'target="H2O")`'),
         ("Agents", "one designer"), ("Action space (H2O: 2 species)", _space(de.action_space)),
         ("Observation space (H2O)", _space(de.observation_space)),
         ("Vector form", '`gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`; '
                         "SB3: `swarm_chem_env.design.sb3.BondDesignVecEnv`"),
         ("Arguments", _signature(type(de.unwrapped).__init__))],
        "swarm_chem_env.design.env",
        "The bond constraints as one action; the reward is how well the swarm, run by the "
        "paper's controller, makes the target ([target grammar](../../reference/targets.md)).")
    be = gym.make("swarm_chem_env/BridgeDesign-v0", target="bridge:1.5")
    cards["bridge_design"] = _card(
        "`swarm_chem_env/BridgeDesign-v0` (Gymnasium)",
        [("Import", '`gymnasium.make("swarm_chem_env/BridgeDesign-v0", target="bridge:1.5")`'),
         ("Agents", "one designer"), ("Action space", _space(be.action_space)),
         ("Observation space", _space(be.observation_space)),
         ("Arguments", _signature(type(be.unwrapped).__init__))],
        "swarm_chem_env.design.bridge_env",
        "The constraints that make the bridge swarm link its two anchors.")
    me = BondDesignParallelEnv(target="C2H8N2")
    cards["bond_design_parallel"] = _card(
        "Per-species bond design (PettingZoo ParallelEnv)",
        [("Import", "`from swarm_chem_env.design.parallel import BondDesignParallelEnv`"),
         ("Agents (C2H8N2)", ", ".join(f"`{a}`" for a in me.possible_agents)),
         ("Action space (per agent)", _space(me.action_space(me.possible_agents[0]))),
         ("Observation space (per agent)", _space(me.observation_space(me.possible_agents[0]))),
         ("Arguments", "those of `BondDesign-v0`")],
        "swarm_chem_env.design.parallel",
        "`BondDesign-v0` with one agent per species, each choosing its own row.")
    if importlib.util.find_spec("swarm_chem_env.marl") is not None:
        cards["marl"] = _marl_card()
    return cards


def _marl_card() -> str:
    """The batched multi-agent env's card (the multi-agent RL pages hold its tasks, results)."""
    from swarm_chem_env import marl

    rows = [("Import", "`from swarm_chem_env.marl import SwarmBatchEnv, TASKS`"),
            ("Kind", "B swarms of one task stepped in one compiled call (numpy); a TorchRL "
                     "`EnvBase` form in `swarm_chem_env.marl.torchrl_env`"),
            ("Tasks", ", ".join(f"`{t}`" for t in marl.TASKS)),
            ("Arguments", _signature(marl.SwarmBatchEnv.__init__))]
    return _card("`swarm_chem_env.marl.SwarmBatchEnv` (batched multi-agent env)", rows,
                 "swarm_chem_env.marl.batch",
                 "The multi-agent RL side: one shared controller for every robot of B swarms "
                 "at once. The multi-agent RL pages describe the tasks, the rewards and the "
                 "results.")


def write_all(out: Path) -> None:
    """Write every generated page under ``out`` (only files whose text changed)."""
    pages = {"cli.md": cli_page(), "config.md": config_page(), "presets.md": presets_page()}
    pages.update({f"envs/{k}.md": v for k, v in env_cards().items()})
    for rel, text in pages.items():
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


def capacity_figure(path: Path) -> None:
    """The concepts page's figure: the polyamine preset's capacity matrix and bounds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from swarm_chem_env import load_config

    cfg = load_config("polyamines")
    idx = [k for k, s in enumerate(cfg.species) if s.count > 0]
    sym = [cfg.symbols[k] for k in idx]
    orb = np.array([[cfg.species[i].orbitals[j] for j in idx] for i in idx])
    bound = [cfg.species[i].bound for i in idx]
    fig, ax = plt.subplots(figsize=(4.6, 2.9), dpi=120)
    ax.imshow(orb, cmap="Blues", vmin=0, vmax=5)
    for i in range(len(idx)):
        for j in range(len(idx)):
            ax.text(j, i, str(orb[i, j]), ha="center", va="center", fontsize=13)
        ax.text(len(idx) - 0.1, i, f"B = {bound[i]}", ha="left", va="center", fontsize=12)
    ax.set_xticks(range(len(idx)), [f"towards {s}" for s in sym])
    ax.set_yticks(range(len(idx)), [f"{s} robot" for s in sym])
    ax.set_xlim(-0.5, len(idx) + 0.6)
    ax.tick_params(length=0)
    for side in ax.spines.values():
        side.set_visible(False)
    ax.set_title("polyamines: " + " ".join(
        f"{s}:{b}[" + " ".join(f"{t}{orb[i, j]}" for j, t in enumerate(sym)) + "]"
        for i, (s, b) in enumerate(zip(sym, bound, strict=True))), fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":  # python docs/generate.py: redraw the committed figure
    capacity_figure(Path(__file__).resolve().parent / "figures" / "capacity_matrix.png")
