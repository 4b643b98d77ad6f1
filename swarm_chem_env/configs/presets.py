"""The paper's experiments as presets, with the values the authors actually ran.

Species tables follow the authors' HEAD config files (spec §3), not the paper's illustrative
charges (paper Sec. IV-A gives H 1, O 2, N 3, C 4; the code runs H 5/8, O 15, N 11, C 15/11/10).
World and controller use the code's constants (spec §2.6): W = 5, λ = safezone = 0.8, v_max = 1,
dt = 0.02, 100 MH proposals, σ = 0.2, burn-in 60 of 101. Every preset has 180 robots except
``bridge``.

Type indices are fixed across presets as in the authors' files: 0 hydrogen, 1 oxygen,
2 nitrogen, 3 carbon; absent species are kept with count 0 (they still define the orbital layout).
"""

from __future__ import annotations

from .schema import (
    AUTHORS_RADIUS_TO_METRES,
    ControllerConfig,
    Species,
    SwarmConfig,
    WorldConfig,
)

__all__ = ["PRESETS", "get", "water", "methane", "polyamines", "oxocarbon", "bridge"]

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


def bridge() -> SwarmConfig:
    """Bridge / chain with static anchors, paper Sec. IV-C (Gazebo, spec §5), in the planar sim.

    Three types as in the authors' grf_ros_gazebo.cpp: 0 O-like [O 2, C 1, anchor 0]/2,
    1 C-like [O 2, C 0, anchor 1]/2, 2 anchor [1, 1, 0]/1 (m 200, charge 40, frozen). 13 O-like,
    5 C-like, 2 anchors: the target structure is anchor–C–O–…–O–C–anchor. The arena is the
    Gazebo square of side 3.9 m; λ 0.5, safezone 0.15, v_max 0.12, dt 0.01, σ 0.03. The Gazebo
    code's own distance scalings and anchor rules (spec §5) are not modelled: this runs the
    numerical simulator's potential with these capacities. The two anchors are fixed 1.2 m apart,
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
    return SwarmConfig(species, world=world, controller=controller, name="bridge",
                       spawn_order="index", anchor_positions=((-0.6, 0.0), (0.6, 0.0)))


PRESETS = {f.__name__: f for f in (water, methane, polyamines, oxocarbon, bridge)}


def get(name: str) -> SwarmConfig:
    """The preset ``name`` (one of :data:`PRESETS`)."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise KeyError(f"unknown preset {name!r}; presets are {sorted(PRESETS)}") from None
