"""The design layer's shared pieces: the Objective registry, the one ranking rule with its tally
and proposal record, and the designers' ask/tell interface."""

from __future__ import annotations

import pytest

from swarm_chem_env.design.designers import ExhaustiveDesigner, RandomDesigner
from swarm_chem_env.design.search import Evaluation, make_designer
from swarm_chem_env.design.swarm import design_swarm, run_episodes
from swarm_chem_env.design.tally import (
    Proposal,
    TallyEntry,
    best_classes,
    ranked_keys,
    ranking_key,
    record,
)
from swarm_chem_env.design.targets import (
    BRIDGE_SYMBOLS,
    OBJECTIVES,
    BridgeTarget,
    FormulaTarget,
    MixtureTarget,
    Objective,
    ShapeTarget,
    Target,
    objective_class,
    parse_target,
)

SYMS = ("H", "O")


def test_the_registry_maps_every_kind_to_its_class():
    assert OBJECTIVES == {"formula": FormulaTarget, "shape": ShapeTarget,
                          "mixture": MixtureTarget, "bridge": BridgeTarget}
    for kind, cls in OBJECTIVES.items():
        assert issubclass(cls, Objective) and cls.objective_kind == kind
    assert [cls.scored_on for cls in OBJECTIVES.values()] == ["state", "state", "state", "run"]


@pytest.mark.parametrize("spec, cls", [
    ("bridge:1.5", BridgeTarget), (" bridge-real:moves", BridgeTarget), ("H2O", Target),
    ("ring:6", Target), ("H2O:0.5,H2O2:0.5", Target), ({"H2O": 1.0}, MixtureTarget),
])
def test_objective_class_reads_a_spec_without_building_it(spec, cls):
    assert objective_class(spec) is cls


def test_a_bridge_is_an_objective_scored_on_a_run_not_a_molecule_target():
    b = parse_target("bridge:1.5", BRIDGE_SYMBOLS)
    assert isinstance(b, Objective) and not isinstance(b, Target)
    assert objective_class(b) is BridgeTarget and b.scored_on == "run"
    assert not hasattr(b, "matches") and b.fixed_composition is None


def test_fixed_composition_is_what_the_default_swarm_copies():
    assert parse_target("H2O", ("H", "O", "N", "C")).fixed_composition == (2, 1, 0, 0)
    assert parse_target("ring:6", SYMS).fixed_composition is None
    assert parse_target("chain:3[H2O]", SYMS).fixed_composition == (2, 1)
    assert parse_target("H2O:0.5,H2O2:0.5", SYMS).fixed_composition is None
    assert [s.count for s in design_swarm("H2O").species] == [24, 12]


def test_one_ranking_rule_graded_exact_episodes_class_id():
    keys = {"a": ranking_key(0.5, 0.1, 2, 7), "b": ranking_key(0.5, 0.1, 3, 9),
            "c": ranking_key(0.5, 0.2, 1, 8), "d": ranking_key(0.6, 0.0, 1, 9),
            "e": ranking_key(0.5, 0.1, 2, 3)}
    assert sorted(keys, key=keys.get) == ["d", "c", "b", "e", "a"]
    # by="exact": the two means swapped
    assert ranking_key(0.1, 0.9, 1, 0, by="exact") < ranking_key(0.9, 0.1, 1, 0, by="exact")


def _info(cid, g, x, target="H2O"):
    return {"target": target, "class_id": cid, "bound": [1, 2], "orbitals": [[0, 1], [2, 0]],
            "graded": g, "exact": x}


def test_the_tally_ranks_by_the_rule_and_proposes_a_record():
    t: dict = {}
    for cid, g, x in [(5, 0.5, 0.0), (5, 0.7, 0.0), (3, 0.6, 0.0), (9, 0.6, 0.0), (9, 0.6, 0.0)]:
        record(t, _info(cid, g, x))
    e = t[("H2O", 9)]
    assert isinstance(e, TallyEntry) and (e.episodes, e.graded) == (2, 0.6)
    n, sg, sx, b, o = e  # the list form of the earlier tallies
    assert (n, sg, sx, b) == (2, 1.2, 0.0, [1, 2]) and e[0] == 2 and len(e) == 5
    # all three mean 0.6: 5 and 9 (two episodes each) before 3 (one), then the smaller id
    assert ranked_keys(t, "H2O") == [("H2O", 5), ("H2O", 9), ("H2O", 3)]
    best = best_classes(t)["H2O"]
    assert list(best) == ["bound", "orbitals", "class_id", "graded", "exact", "episodes"]
    assert best["class_id"] == 5 and best["episodes"] == 2


def test_a_search_evaluation_gives_the_same_proposal_record():
    cfg = design_swarm("H2O", "hydrogen=8,oxygen=4", max_bond=2)
    rs = run_episodes(cfg, "H2O", [((1, 2), ((0, 1), (2, 0)), s) for s in (0, 1)],
                      iterations=30)
    ev = Evaluation(sum(r.graded for r in rs) / 2, sum(r.exact for r in rs) / 2, tuple(rs))
    p = ev.proposal()
    assert isinstance(p, Proposal) and p.episodes == 2 and p.class_id == ev.class_id
    assert ev.sort_key == ranking_key(ev.graded, ev.exact, 2, ev.class_id)
    assert p.as_dict()["bound"] == [1, 2]


def test_designers_ask_until_none_and_random_is_fixed_in_advance():
    ex = ExhaustiveDesigner(2, 1, [8, 4])
    got = []
    while (todo := ex.ask(3)) is not None:
        got += [cid for cid, _ in todo]
        ex.tell([])
    assert got == sorted(got) and len(got) == len(set(got)) > 3
    r1, r2 = RandomDesigner(2, 2, [8, 4], 5, None, 1), RandomDesigner(2, 2, [8, 4], 5, None, 1)
    assert r1.ask(10) == r2.ask(10) and r1.ask(10) is None
    cfg = design_swarm("H2O", "hydrogen=8,oxygen=4", max_bond=2)
    d, k = make_designer("random", cfg, 5, None, 1, batch=4, workers=1)
    assert isinstance(d, RandomDesigner) and k == 64
