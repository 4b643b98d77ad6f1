"""The paper's experiments as presets, with the values the authors actually ran.

Species tables follow the authors' HEAD config files (spec §3), not the paper's illustrative
charges (paper Sec. IV-A gives H 1, O 2, N 3, C 4; the code runs H 5/8, O 15, N 11, C 15/11/10).
World and controller use the code's constants (spec §2.6): W = 5, λ = safezone = 0.8, v_max = 1,
dt = 0.02, 100 MH proposals, σ = 0.2, burn-in 60 of 101. Every preset has 180 robots except
the bridge presets.

Type indices are fixed across presets as in the authors' files: 0 hydrogen, 1 oxygen,
2 nitrogen, 3 carbon; absent species are kept with count 0 (they still define the orbital layout).
"""

from __future__ import annotations

import dataclasses

from .schema import (
    AUTHORS_RADIUS_TO_METRES,
    AnchorMove,
    ControllerConfig,
    Species,
    SwarmConfig,
    WorldConfig,
)

__all__ = ["PRESETS", "get", "water", "methane", "polyamines", "oxocarbon", "bridge",
           "bridge_real", "bridge_numerical", "BRIDGE_MOVES", "BRIDGE_DURATION", "water_3d",
           "methane_3d", "polyamines_3d", "in_3d", "half_width_3d"]

_R = AUTHORS_RADIUS_TO_METRES  # the authors' drawing radii 53/60/65/70 -> metres


def _table(h, o, n, c) -> tuple[Species, ...]:
    """(count, charge, orbitals[H,O,N,C], bound) for hydrogen, oxygen, nitrogen, carbon."""
    spec = (("hydrogen", 1.0, 53.0, h), ("oxygen", 16.0, 60.0, o),
            ("nitrogen", 14.0, 65.0, n), ("carbon", 12.0, 70.0, c))
    return tuple(
        Species(name=name, mass=mass, charge=q, count=cnt, bound=bound, orbitals=tuple(orb),
                radius=rad * _R)
        for name, mass, rad, (cnt, q, orb, bound) in spec
    )


def water() -> SwarmConfig:
    """Water, paper Sec. IV-A / Fig. 3a: 120 H + 60 O -> at most 60 H2O (H–H bonds allowed).

    Authors' config/water.yaml: H charge 5, O charge 15; H [1,1,1,1]/1, O [2,0,0,0]/2.
    """
    return SwarmConfig(_table(h=(120, 5.0, (1, 1, 1, 1), 1), o=(60, 15.0, (2, 0, 0, 0), 2),
                              n=(0, 3.0, (3, 0, 0, 1), 3), c=(0, 4.0, (4, 0, 0, 0), 4)),
                       name="water")


def methane() -> SwarmConfig:
    """Methane, paper Sec. IV-A / Fig. 3b: 144 H + 36 C -> at most 36 CH4.

    Authors' config/methane.yaml: H charge 5, C charge 15; C [4,0,0,0]/4.
    """
    return SwarmConfig(_table(h=(144, 5.0, (1, 1, 1, 1), 1), o=(0, 15.0, (2, 0, 0, 0), 2),
                              n=(0, 15.0, (3, 0, 0, 1), 3), c=(36, 15.0, (4, 0, 0, 0), 4)),
                       name="methane")


def polyamines() -> SwarmConfig:
    """Polyamines, paper Sec. IV-A / Fig. 3c: 120 H + 30 N + 30 C -> at most 15 H2N–CH2–CH2–NH2.

    Authors' config/polyamines.yaml after the 2022-05-16 fix (spec §7.6): H charge 8, N and C 11;
    N [2,0,0,1]/3, C [2,0,1,1]/4 (the paper's text lists the older N tuple).
    """
    return SwarmConfig(_table(h=(120, 8.0, (1, 1, 1, 1), 1), o=(0, 15.0, (2, 0, 0, 0), 2),
                              n=(30, 11.0, (2, 0, 0, 1), 3), c=(30, 11.0, (2, 0, 1, 1), 4)),
                       name="polyamines")


def oxocarbon() -> SwarmConfig:
    """Oxocarbons, paper Sec. IV-A / Fig. 3d: 130 O + 50 C, no hydrogen.

    Authors' config/oxocarbon.yaml: O charge 15, C charge 10; O [0,2,0,1]/2, C [0,2,0,0]/2.
    Precedence by type index makes C partners win for O even though O's charge is higher
    (spec §2.3); ``precedence="charge"`` gives the paper's rule.
    """
    return SwarmConfig(_table(h=(0, 5.0, (1, 1, 1, 1), 1), o=(130, 15.0, (0, 2, 0, 1), 2),
                              n=(0, 10.0, (3, 0, 0, 1), 3), c=(50, 10.0, (0, 2, 0, 0), 2)),
                       name="oxocarbon")


def _bridge_species(mass_factor: float) -> tuple[Species, ...]:
    """Types as the authors' bridge nodes (spec §5): 0 O-like [O 2, C 1, anchor 0]/2, 1 C-like
    [O 2, C 0, anchor 1]/2, 2 anchor [1, 1, 0]/1 (m 200, charge 40)."""
    return (
        Species("o_like", mass=mass_factor * 16.0, charge=6.0, count=13, bound=2,
                orbitals=(2, 1, 0), radius=0.05, symbol="O"),
        Species("c_like", mass=mass_factor * 12.0, charge=7.8, count=5, bound=2,
                orbitals=(2, 0, 1), radius=0.05, symbol="C"),
        Species("anchor", mass=200.0, charge=40.0, count=2, bound=1, orbitals=(1, 1, 0),
                radius=0.06, anchor=True, symbol="X"),
    )


#: the Gazebo model's pair and anchor rules (spec §5), as options of the one controller
_GAZEBO_CONTROLLER = dict(hydrogen_type=None, nonbonded_strength=-0.01, pair_scale=1.44,
                          pair_scale_bonded=1.44 * 0.7, pair_scale_anchor=1.44 * 0.6,
                          phi_scale=0.8, anchor_penalty=1.0e8, anchor_bonded_factor=1.0)

#: the anchor moves of our bridge runs (the paper's Fig. 5 moves the flagged robots three times,
#: by hand, at times and to places it does not give): every 100 s once the first 200 s are up
BRIDGE_MOVES = (
    AnchorMove(t=200.0, anchor=1, position=(0.35, 0.25)),
    AnchorMove(t=300.0, anchor=0, position=(-0.95, 0.85)),
    AnchorMove(t=400.0, anchor=1, position=(0.9, -0.65)),
)
#: simulated seconds of a bridge run: the last move plus 100 s
BRIDGE_DURATION = 500.0


def bridge() -> SwarmConfig:
    """The bridge of paper Sec. IV-C / Fig. 5, as the authors' Gazebo node runs it (spec §5).

    20 differential-drive HeRo robots: 2 anchors (ids 0, 1, at the launch file's
    (−1.28, −1.01) and (−0.89, −0.75), never moving unless moved), 5 C-like (ids 2–6) and 13
    O-like (ids 7–19) scattered at rest over ±1.7 m with seeded headings; the 3.9 m square arena
    as a polygon sensed by 32 rays (every 0.2 rad, range λ) with line of sight; λ 0.5,
    safezone 0.15, v_max 0.12, dt 0.01, σ 0.03; the Gazebo heading controller (linear ≤ 0.08,
    angular 4.5·heading error); the Gazebo pair rules (distances ×1.44, bonded ×0.7, towards an
    anchor ×0.6, Φ at 0.8·d; non-bonded −0.01, no hydrogen rule, bonded to an anchor
    c_i·c_anchor, penalty 10⁸ towards an anchor). The anchors are moved as
    :data:`BRIDGE_MOVES` says (our choice: the paper gives no times or places).
    """
    world = WorldConfig(half_width=1.95, sensing=0.5, safezone=0.15, v_max=0.12, dt=0.01,
                        init_spread=1.7 / 1.95, init_velocity_spread=0.0, arena="polygon",
                        n_rays=32, ray_step=0.2, kinematics="unicycle-gazebo")
    controller = ControllerConfig(proposal_sigma=0.03, **_GAZEBO_CONTROLLER)
    return SwarmConfig(_bridge_species(1.4), world=world, controller=controller, name="bridge",
                       spawn_order="name",
                       anchor_positions=((-1.28, -1.01), (-0.89, -0.75)),
                       anchor_schedule=BRIDGE_MOVES)


#: the real robots' arena: the measured quadrilateral, about 1.8 × 1.4 m (spec §5; our vertices)
REAL_ARENA = ((-0.9, -0.7), (0.9, -0.72), (0.88, 0.7), (-0.92, 0.68))


def bridge_real() -> SwarmConfig:
    """The real-robot bridge (paper Fig. 6, spec §5): 2 anchor blocks, 2 C-like + 3 O-like HeRo
    robots in a quadrilateral arena of about 1.8 × 1.4 m; λ 0.5, safezone 0.12, v_max 0.20,
    dt 0.01, σ 0.05, masses 2.4·16 and 2.4·12, the real robots' heading controller
    (linear 0.25·‖v‖ in [0.045, 0.075], 0.045 while the heading error exceeds 5°; angular =
    the heading error). Our anchor places and moves (the paper shows them moved by hand)."""
    sp = _bridge_species(2.4)
    sp = (dataclasses.replace(sp[0], count=3), dataclasses.replace(sp[1], count=2), sp[2])
    world = WorldConfig(half_width=0.92, sensing=0.5, safezone=0.12, v_max=0.20, dt=0.01,
                        init_spread=0.75, init_velocity_spread=0.0, arena="polygon",
                        walls=(REAL_ARENA,), n_rays=32, ray_step=0.2, kinematics="unicycle-real")
    controller = ControllerConfig(proposal_sigma=0.05, **_GAZEBO_CONTROLLER)
    moves = (AnchorMove(t=120.0, anchor=1, position=(0.55, 0.35)),
             AnchorMove(t=240.0, anchor=0, position=(-0.6, 0.4)))
    return SwarmConfig(sp, world=world, controller=controller, name="bridge-real",
                       spawn_order="name", anchor_positions=((-0.45, -0.3), (0.25, -0.3)),
                       anchor_schedule=moves)


def bridge_numerical() -> SwarmConfig:
    """The bridge's capacities in the numerical model (the version before the Gazebo variant).

    Bridge / chain with static anchors, paper Sec. IV-C (Gazebo, spec §5), in the planar sim.

    Three types as in the authors' grf_ros_gazebo.cpp: 0 O-like [O 2, C 1, anchor 0]/2,
    1 C-like [O 2, C 0, anchor 1]/2, 2 anchor [1, 1, 0]/1 (m 200, charge 40, frozen). 13 O-like,
    5 C-like, 2 anchors: the target structure is anchor–C–O–…–O–C–anchor. The arena is the
    Gazebo square of side 3.9 m; λ 0.5, safezone 0.15, v_max 0.12, dt 0.01, σ 0.03. The Gazebo
    code's own distance scalings and anchor rules (spec §5) are not modelled: this runs the
    numerical simulator's potential with these capacities (``bridge`` is the Gazebo model). The two anchors are fixed 1.2 m apart,
    the gap the chain has to span; the others start at rest, scattered over the arena.
    """
    species = (
        Species("o_like", mass=22.4, charge=6.0, count=13, bound=2, orbitals=(2, 1, 0),
                radius=0.05, symbol="O"),
        Species("c_like", mass=16.8, charge=7.8, count=5, bound=2, orbitals=(2, 0, 1),
                radius=0.05, symbol="C"),
        Species("anchor", mass=200.0, charge=40.0, count=2, bound=1, orbitals=(1, 1, 0),
                radius=0.06, anchor=True, symbol="X"),
    )
    world = WorldConfig(half_width=1.95, sensing=0.5, safezone=0.15, v_max=0.12, dt=0.01,
                        init_velocity_spread=0.0)
    controller = ControllerConfig(proposal_sigma=0.03, hydrogen_type=None, nonbonded_strength=-0.01)
    return SwarmConfig(species, world=world, controller=controller, name="bridge-numerical",
                       spawn_order="index", anchor_positions=((-0.6, 0.0), (0.6, 0.0)))


# ---- 3-D: the same swarms in the cube [-W, W]^3 ---------------------------------------------

def half_width_3d(n_robots: int, area_density: float = 1.8, sensing: float = 0.8) -> float:
    """The cube's half-width W that carries the 2-D presets' density over to a volume.

    What a robot meets is its neighbourhood, so the carried-over quantity is the mean number of
    robots within λ: ρ₂·πλ² in the plane (180 robots on 10 m × 10 m: ρ₂ = 1.8 m⁻², 3.62
    neighbours) equals ρ₃·(4/3)πλ³ in the volume, so ρ₃ = 3ρ₂/(4λ) = 1.6875 m⁻³ with λ = 0.8
    (kept: it is also the bond and penalty range). 180 robots then fill (2W)³ = 180/ρ₃
    = 106.7 m³: W = 2.37 m (rounded to cm).
    """
    rho3 = 3.0 * area_density / (4.0 * sensing)
    return round(0.5 * (n_robots / rho3) ** (1.0 / 3.0), 2)


def in_3d(config: SwarmConfig, name: str | None = None) -> SwarmConfig:
    """A 2-D preset carried over to 3-D: the same species, λ, v_max, dt and controller, in the
    cube of :func:`half_width_3d` (``world.dim`` 3)."""
    w = dataclasses.replace(config.world, dim=3, half_width=half_width_3d(config.n_robots))
    return dataclasses.replace(config, world=w, name=name or f"{config.name}-3d")


def water_3d() -> SwarmConfig:
    """:func:`water` in 3-D: 120 H + 60 O in the cube of W = 2.37 m (:func:`half_width_3d`)."""
    return in_3d(water())


def methane_3d() -> SwarmConfig:
    """:func:`methane` in 3-D: 144 H + 36 C in the cube of W = 2.37 m."""
    return in_3d(methane())


def polyamines_3d() -> SwarmConfig:
    """:func:`polyamines` in 3-D (three species): 120 H + 30 N + 30 C in the cube of
    W = 2.37 m."""
    return in_3d(polyamines())


PRESETS = {"water": water, "methane": methane, "polyamines": polyamines, "oxocarbon": oxocarbon,
           "bridge": bridge, "bridge-real": bridge_real, "bridge-numerical": bridge_numerical,
           "water-3d": water_3d, "methane-3d": methane_3d, "polyamines-3d": polyamines_3d}


def get(name: str) -> SwarmConfig:
    """The preset ``name`` (one of :data:`PRESETS`)."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise KeyError(f"unknown preset {name!r}; presets are {sorted(PRESETS)}") from None
