"""The bond partition rule (spec §2.3) on hand-built states, and its invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm_chem_env import load_config
from swarm_chem_env.metrics import census, swarm_metrics
from swarm_chem_env.physics.bonds import empty_bonds, update_bonds

H, O, N, C = 0, 1, 2, 3
WATER = load_config("water")
OXO = load_config("oxocarbon")


def lists(bonds, counts, i, k):
    return list(bonds[i, k, : counts[i, k]])


def run(pos, species, config, prev=None):
    n = len(species)
    pb, pc = prev if prev is not None else empty_bonds(n, config.n_species, config.max_orbital)
    return update_bonds(np.array(pos, float), np.array(species), pb, pc, config)


def test_one_oxygen_two_hydrogens_make_one_water():
    # O at the origin, an H 0.2 m either side: every H takes the O, the O takes both H.
    pos = [(0.0, 0.0), (0.2, 0.0), (-0.2, 0.0)]
    b, c, sat = run(pos, [O, H, H], WATER)
    assert lists(b, c, 0, H) == [1, 2]  # tie at 0.2 m broken by id
    assert lists(b, c, 1, O) == [0] and lists(b, c, 2, O) == [0]
    assert lists(b, c, 1, H) == [] and lists(b, c, 2, H) == []  # O first: H's one slot is used
    assert sat.tolist() == [True, True, True]
    vel = np.zeros((3, 2))
    bound = np.array([2, 1, 1])
    assert swarm_metrics(vel, b, c, sat, bound) == (0.0, 0, 1)
    assert census(np.array([O, H, H]), b, c, sat, WATER.symbols) == {"H2O": 1}
    # and the partition is a fixed point of the rule
    b2, c2, sat2 = run(pos, [O, H, H], WATER, prev=(b, c))
    assert np.array_equal(b2, b) and np.array_equal(c2, c) and sat2.all()


def test_cycle_rule_rejects_triangles():
    # three O in a triangle (O may hold 2 O); b and c are already bonded to each other.
    pos = [(0.0, 0.0), (0.30, 0.0), (0.15, 0.28)]
    pb, pc = empty_bonds(3, 4, OXO.max_orbital)
    pb[1, O, 0], pc[1, O] = 2, 1
    pb[2, O, 0], pc[2, O] = 1, 1
    b, c, _ = run(pos, [O, O, O], OXO, prev=(pb, pc))
    # a takes b (nearest, has room); c is bonded to b, already a candidate -> cycle, rejected
    assert lists(b, c, 0, O) == [1]
    # b and c keep each other (connected) and both also take a (room, no cycle for them)
    assert sorted(lists(b, c, 1, O)) == [0, 2] and sorted(lists(b, c, 2, O)) == [0, 1]


def test_precedence_by_index_and_by_charge():
    # an O with O neighbours at 0.20 and 0.25 m and a C at 0.30 m; O may hold 2 bonds, at most
    # one of them with C. By type index C (3) comes first; by charge O (15) beats C (10).
    pos = [(0.0, 0.0), (0.20, 0.0), (-0.25, 0.0), (0.0, 0.30)]
    sp = [O, O, O, C]
    b, c, sat = run(pos, sp, OXO)
    assert lists(b, c, 0, C) == [3] and lists(b, c, 0, O) == [1] and sat[0]
    b, c, sat = run(pos, sp, OXO.replace(precedence="charge"))
    assert lists(b, c, 0, O) == [1, 2] and lists(b, c, 0, C) == [] and sat[0]


def test_neighbour_with_full_capacity_is_skipped_but_partners_keep_it():
    # O already holds H1 and H2 (its 2 H slots); a third H, nearest to the O, finds no room.
    pos = [(0.0, 0.0), (0.2, 0.0), (-0.2, 0.0), (0.0, 0.1)]
    pb, pc = empty_bonds(4, 4, WATER.max_orbital)
    pb[0, H, :2], pc[0, H] = (1, 2), 2
    pb[1, O, 0], pc[1, O] = 0, 1
    pb[2, O, 0], pc[2, O] = 0, 1
    b, c, sat = run(pos, [O, H, H, H], WATER, prev=(pb, pc))
    # H3 cannot take the O (full) and the other H are bonded (no room at H) -> nothing
    assert c[3].sum() == 0 and not sat[3]
    # H1 and H2 are "already connected": they keep the O although its capacity is full
    assert lists(b, c, 1, O) == [0] and lists(b, c, 2, O) == [0]
    # the O re-picks its two nearest candidates: H3 (0.1 m, it had room in H3's view) and H1
    assert lists(b, c, 0, H) == [3, 1]


def test_oxygen_claims_a_hydrogen_bonded_to_hydrogen():
    # H1–H2 is an H2 molecule; an O 0.2 m from H1 and 0.45 m from H2. H's H-bond has lower
    # precedence than O and does not count in the room test, so the O claims H1 (its nearest),
    # and both H, seeing an O with room, trade their H–H bond for it (precedence by index).
    pos = [(0.0, 0.0), (0.2, 0.0), (0.45, 0.0)]
    pb, pc = empty_bonds(3, 4, WATER.max_orbital)
    pb[1, H, 0], pc[1, H] = 2, 1
    pb[2, H, 0], pc[2, H] = 1, 1
    b, c, sat = run(pos, [O, H, H], WATER, prev=(pb, pc))
    assert lists(b, c, 0, H) == [1] and not sat[0]  # H2 still held H1: no room in the O's view
    assert lists(b, c, 1, O) == [0] and lists(b, c, 1, H) == []
    assert lists(b, c, 2, O) == [0] and lists(b, c, 2, H) == []
    # next step the O sees both H "connected" to it: one water molecule
    b, c, sat = run(pos, [O, H, H], WATER, prev=(b, c))
    assert lists(b, c, 0, H) == [1, 2] and sat.all()


def test_bad_inputs_raise_before_compiled_code():
    pb, pc = empty_bonds(2, 4, 4)
    with pytest.raises(ValueError, match=r"positions must have shape \(n, 2\) or \(n, 3\)"):
        update_bonds(np.zeros((2, 4)), np.array([0, 0]), pb, pc, WATER)
    with pytest.raises(ValueError, match=r"species must be type indices in \[0, 4\)"):
        update_bonds(np.zeros((2, 2)), np.array([0, 7]), pb, pc, WATER)
    pc[0, 0] = 1
    with pytest.raises(ValueError, match="robot ids"):
        update_bonds(np.zeros((2, 2)), np.array([0, 0]), pb, pc, WATER)


@settings(max_examples=60, deadline=None)
@given(data=st.data(), n=st.integers(2, 40), preset=st.sampled_from(
    ["water", "methane", "polyamines", "oxocarbon"]))
def test_capacities_never_exceeded(data, n, preset):
    cfg = load_config(preset)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    present = [k for k, s in enumerate(cfg.species) if s.count > 0]
    sp = rng.choice(present, size=n)
    pos = rng.uniform(-1.0, 1.0, size=(n, 2))
    orb = np.array([s.orbitals for s in cfg.species])
    bound = np.array([s.bound for s in cfg.species])
    # an arbitrary (not necessarily consistent) previous partition within capacities
    pb, pc = empty_bonds(n, cfg.n_species, cfg.max_orbital)
    for i in range(n):
        for k in range(cfg.n_species):
            pool = [j for j in range(n) if j != i and sp[j] == k]
            m = rng.integers(0, min(orb[sp[i], k], len(pool)) + 1) if pool else 0
            if m:
                pb[i, k, :m] = rng.choice(pool, size=m, replace=False)
                pc[i, k] = m
    for _ in range(3):
        b, c, sat = update_bonds(pos, sp, pb, pc, cfg)
        assert np.all(c <= orb[sp]) and np.all(c.sum(1) <= bound[sp])
        assert np.array_equal(sat, c.sum(1) == bound[sp])
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
        for i in range(n):
            partners = [j for k in range(cfg.n_species) for j in b[i, k, : c[i, k]]]
            assert len(set(partners)) == len(partners) and i not in partners
            for k in range(cfg.n_species):
                assert all(sp[j] == k for j in b[i, k, : c[i, k]])
                assert np.all(b[i, k, c[i, k]:] == -1)
            assert all(d[i, j] + 1e-9 <= cfg.world.sensing for j in partners)
        pb, pc = b, c
        pos = pos + rng.normal(0, 0.05, size=pos.shape)
