"""The Coulomb–Buckingham potential and the controller's energy H_i(u) against references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from swarm_chem_env import Simulator, SwarmState, load_config
from swarm_chem_env.physics.bonds import empty_bonds
from swarm_chem_env.physics.potential import buckingham_coefficients, coulomb_buckingham
from swarm_chem_env.physics.sampler import proposal_energies


def test_expanded_coefficients_match_spec():
    # spec §2.4: Φ(r; Q) = −0.130478 + 0.163097 r + 0.00209715 r⁻⁶ + 1.989437 Q/r
    a, b, c, k = buckingham_coefficients()
    assert (a, b, c, k) == pytest.approx((-0.130478, 0.163097, 0.00209715, 1.989437), rel=1e-5)
    for r, q in [(0.1, 0.0), (0.25, -125.0), (0.5, 16.0), (1.3, 7.0)]:
        expected = -0.130478 + 0.163097 * r + 0.00209715 * r**-6 + 1.989437 * q / r
        assert coulomb_buckingham(r, q) == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize("strength, d_star, phi_star", [
    (7, 0.352, -47), (25, 0.273, -217), (125, 0.198, -1499), (225, 0.176, -3034),
    (375, 0.159, -5600)])
def test_equilibrium_distances_table(strength, d_star, phi_star):
    # spec §2.4 table: minimum of Φ(0.7 r; −I) over raw distance r
    res = minimize_scalar(lambda r: coulomb_buckingham(0.7 * r, -strength), bounds=(0.05, 0.8),
                          method="bounded", options={"xatol": 1e-7})
    assert res.x == pytest.approx(d_star, abs=1.5e-3)
    assert res.fun == pytest.approx(phi_star, rel=0.01)


def test_potential_is_repulsive_for_positive_charge_product():
    r = np.linspace(0.05, 2.0, 200)
    assert np.all(np.diff(coulomb_buckingham(r, 16.0)) < 0)  # monotone: walls push away
    with pytest.raises(ValueError, match="r > 0"):
        coulomb_buckingham([0.0, 1.0], 1.0)


# ---- the sampler's energy against an independent plain implementation of spec §2.4 -------

def reference_energy(cfg, q_i, u, t_i, neighbours, bounded_i):
    """H_i(u) written from the spec in absolute coordinates, robot by robot, point by point."""
    w, c = cfg.world, cfg.controller
    phi = coulomb_buckingham
    p = q_i + u * w.dt
    W = w.half_width
    # wall points: for each wall line the circle of radius 0.8·safezone crosses, the two
    # crossing points and points every 0.1 m strictly between them
    R = c.wall_radius_factor * w.safezone
    pts = []
    for axis, level in ((1, -W), (0, -W), (0, W), (1, W)):
        # the robot senses its offset to each wall in float32, like its observation row
        q_axis = level - float(np.float32(level - q_i[axis]))
        p = q_i + u * w.dt
        p[axis] = q_axis + u[axis] * w.dt
        h = abs(p[axis] - level)
        if h < R:
            s = math.sqrt(R * R - h * h)
            along = 1 - axis
            lo, hi = p[along] - s, p[along] + s
            for a in [hi, lo] + list(np.arange(lo + c.wall_step, hi - 1e-12, c.wall_step)):
                o = np.empty(2)
                o[axis], o[along] = level, a
                pts.append((o, p.copy()))
    U_wall = sum(phi((np.linalg.norm(pp - o) + 1e-9) * c.wall_scale, c.wall_charge)
                 for o, pp in pts)
    p = q_i + u * w.dt
    ci = cfg.species[t_i].charge
    total = 0.0
    vrel = np.zeros(2)
    M = cfg.species[t_i].mass
    for q_j, v_j, t_j, bonded, bounded_j in neighbours:
        pj = q_j + v_j * w.dt
        d = c.pair_scale * (np.linalg.norm(p - pj) + 1e-9)
        I = c.nonbonded_strength
        if t_i == c.hydrogen_type or t_j == c.hydrogen_type:
            I = c.hydrogen_strength
        if bonded:
            I = ci * cfg.species[t_j].charge * (c.bonded_factor if bounded_j == bounded_i else 1)
        if I > 0 and d > w.sensing:
            return U_wall + c.out_of_range_penalty
        total += phi(d, -I)
        if I > 0 and w.safezone < d < w.sensing:
            vrel += v_j - u
            M += cfg.species[t_j].mass
    m = max(abs(vrel))
    if m > 1:
        vrel = vrel / m
    return U_wall + total + 0.5 * M * (vrel @ vrel + 1e-9) + 0.5 * M * (w.v_max - u @ u)


@pytest.mark.parametrize("precision, rtol, atol", [("float64", 1e-9, 1e-6),
                                                   ("float32", 1e-5, 5e-3)])
@pytest.mark.parametrize("preset, safezone", [("water", 0.8), ("polyamines", 0.8),
                                              ("water", 0.3)])
def test_energy_kernel_matches_reference(preset, safezone, precision, rtol, atol):
    # float64 pair terms agree with the float64 reference to rounding; the float32 default
    # (pair terms in single precision, summed in double) to float32 rounding of terms that
    # reach O(1e3) and cancel (absolute error ~1e-3)
    cfg = load_config(preset, safezone=safezone, precision=precision)
    rng = np.random.default_rng(5)
    present = [k for k, s in enumerate(cfg.species) if s.count > 0]
    for trial in range(8):
        n = 12
        sp = rng.choice(present, size=n).astype(np.int32)
        centre = np.array([4.6, -4.7]) if trial % 2 else np.zeros(2)  # near a corner, or not
        pos = centre + rng.uniform(-0.35, 0.35, size=(n, 2))
        vel = rng.uniform(-1, 1, size=(n, 2))
        bonds, counts = empty_bonds(n, cfg.n_species, cfg.max_orbital)
        prev_bounded = rng.random(n) < 0.5
        sim = Simulator(cfg)
        sim.set_state(SwarmState(pos, vel, sp, bonds, counts, prev_bounded, np.zeros(n, bool)))
        s = sim.sense()
        obs = sim.observations()
        # chain state 0 is the sensed (float32) own velocity, then random candidates
        u = np.vstack([vel[0].astype(np.float32), rng.uniform(-1, 1, size=(30, 2))])
        got = proposal_energies(obs[0], u, cfg)
        # the reference sees what robot 0 senses, in float32 like its observation row
        q0 = pos[0]
        nbrs = []
        for j in s.nbr_index[s.nbr_start[0]:s.nbr_start[1]]:
            bonded = j in bonds_of(s, 0)
            rel = (pos[j] - pos[0]).astype(np.float32).astype(float)
            dv = (vel[j] - vel[0]).astype(np.float32).astype(float)
            v0 = vel[0].astype(np.float32).astype(float)
            nbrs.append((q0 + rel, v0 + dv, sp[j], bonded, prev_bounded[j]))
        ref = [reference_energy(cfg, q0, uk, sp[0], nbrs, bool(s.bounded[0])) for uk in u]
        np.testing.assert_allclose(got, ref, rtol=rtol, atol=atol)


def bonds_of(s, i):
    return {int(j) for k in range(s.bonds.shape[1]) for j in s.bonds[i, k, :s.bond_counts[i, k]]}
