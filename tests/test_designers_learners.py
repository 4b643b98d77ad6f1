"""The learners as designers: the risk-seeking learner and the per-species learners implement
:class:`~swarm_chem_env.design.designers.Designer` (``ask(k)`` / ``tell(evaluations)``), their
training loop shares the draw and the update with it, and ``search(method="rspg")`` /
``search(method="per-species")`` drive them on the search's own evaluation."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="torch (the rl extra) is not installed")

from swarm_chem_env.design.canonical import action_id, canonical  # noqa: E402
from swarm_chem_env.design.designers import SampleLedger  # noqa: E402
from swarm_chem_env.design.episodes import EpisodeResult  # noqa: E402
from swarm_chem_env.design.learners import per_species, rspg  # noqa: E402
from swarm_chem_env.design.search import (  # noqa: E402
    Evaluation,
    SearchError,
    make_designer,
    search,
)
from swarm_chem_env.design.swarm import design_swarm  # noqa: E402
from swarm_chem_env.design.tally import ranking_key  # noqa: E402
from swarm_chem_env.physics.constraints import Constraints  # noqa: E402

TINY = "hydrogen=8,oxygen=4"


def _learner(**kw):
    args = rspg.Args(**{"target": "H2O", "species": TINY, "iterations": 40, "batch": 8, **kw})
    return rspg.Learner(args, rspg.env_kwargs(args))


def _independent(**kw):
    args = rspg.Args(**{"target": "H2O", "species": TINY, "iterations": 40, "batch": 6, **kw})
    return per_species.IndependentLearners(args, rspg.env_kwargs(args))


def _evaluation(cid: int, c: Constraints, graded: float, exact: float = 0.0,
                seeds: int = 1) -> Evaluation:
    """A made-up evaluation of class ``cid`` (its scores chosen by the test)."""
    bound = tuple(int(b) for b in c.bound)
    orbitals = tuple(tuple(int(x) for x in row) for row in c.orbitals)
    results = tuple(EpisodeResult(bound, orbitals, cid, s, 40, exact, graded, {}, 0.0)
                    for s in range(seeds))
    return Evaluation(graded, exact, results)


def _weights(learner) -> list:
    sd = learner.state_dict()
    tensors = [v for d in sd.values() for v in d.values()] if isinstance(
        next(iter(sd.values())), dict) else list(sd.values())
    return [t.clone() for t in tensors]


def _check_candidates(cands, learner, k: int) -> None:
    S, mb = learner.config.n_species, learner.config.max_bond
    counts = [s.count for s in learner.config.species]
    ids = [cid for cid, _ in cands]
    assert 1 <= len(cands) <= k and len(set(ids)) == len(ids)
    for cid, c in cands:
        assert isinstance(cid, int) and isinstance(c, Constraints)
        assert np.shape(c.bound) == (S,) and np.shape(c.orbitals) == (S, S)
        again = canonical(c, counts)  # already canonical
        assert np.array_equal(again.bound, c.bound) and np.array_equal(again.orbitals,
                                                                        c.orbitals)
        assert action_id(c, mb) == cid


@pytest.mark.parametrize("make", [_learner, _independent], ids=["rspg", "per-species"])
def test_learners_satisfy_the_designer_protocol(make):
    learner = make()
    assert learner.note is None
    cands = learner.ask(8)
    _check_candidates(cands, learner, 8)
    before = _weights(learner)
    evs = [_evaluation(cid, c, graded=i / len(cands), seeds=2)
           for i, (cid, c) in enumerate(cands)]
    learner.tell(evs)
    after = _weights(learner)
    assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))
    # the search's evaluations are tallied episode by episode: two seeds per class
    assert learner.episodes == 2 * len(cands) and learner.iterations == 2 * 40 * len(cands)
    best = max(evs, key=lambda e: e.graded)
    prop = learner.proposals()["H2O"]
    assert prop["class_id"] == best.class_id and prop["episodes"] == 2
    # asked again: only classes not evaluated yet
    more = learner.ask(8)
    assert not {cid for cid, _ in more} & {e.class_id for e in evs}
    with pytest.raises(RuntimeError, match="call ask"):
        make().tell([])


def test_the_ledger_stops_at_the_budget_and_frees_repeats():
    ledger = SampleLedger("x", n_classes=2, total=None)
    c = Constraints((1, 1), ((1, 1), (1, 1)))
    offered = ledger.offer([(5, c), (5, c), (7, c), (9, c)])
    assert [cid for cid, _ in offered] == [5, 7]  # distinct, trimmed to the budget
    fresh, samples = ledger.told([_evaluation(5, c, 0.2), _evaluation(7, c, 0.4)])
    assert len(fresh) == 2 and [i for i, _ in samples] == [0, 1, 2]  # class 9: no value
    assert ledger.done() and ledger.note is None
    full = SampleLedger("x", n_classes=10, total=1)
    full.offer([(3, c)])
    full.told([_evaluation(3, c, 0.1)])
    assert full.done() and full.note == "x: every class (1) evaluated before the budget ran out"


def test_generation_is_ask_evaluate_tell_on_its_own_env():
    """generation(0) and ask(8) + tell(the same episodes' scores) draw the same samples and
    take the same update (constant entropy bonus: the two count episodes differently)."""
    kw = dict(ent_coef=0.05, ent_final=0.05, seed=3)
    trained, designer = _learner(**kw), _learner(**kw)
    seen = []
    decide = trained.env.decide

    def spy(actions):
        res = decide(actions)
        seen.append([r[4] for r in res])
        return res

    trained.env.decide = spy
    trained.generation(0)
    infos = seen[0]
    cands = designer.ask(8)
    first_seen = list(dict.fromkeys(int(i["class_id"]) for i in infos))
    assert [cid for cid, _ in cands] == first_seen  # the same draws, in the same order
    by_class = {int(i["class_id"]): i for i in infos}  # one swarm: one score per class
    assert all(by_class[int(i["class_id"])]["graded"] == i["graded"] for i in infos)
    designer.tell([_evaluation(cid, c, by_class[cid]["graded"], by_class[cid]["exact"])
                   for cid, c in cands])
    for a, b in zip(_weights(trained), _weights(designer), strict=True):
        assert torch.equal(a, b)
    assert torch.equal(trained.gen.get_state(), designer.gen.get_state())


def test_ask_refuses_what_only_the_training_loop_does():
    with pytest.raises(ValueError, match="ask: expected one decision, one target"):
        _learner(decisions=2, iterations=20).ask(4)
    with pytest.raises(ValueError, match="ask: expected one target"):
        _independent(targets="H2O;ring:4", target=None).ask(4)


def test_search_drives_the_risk_seeking_learner(tmp_path):
    res = search("H2O", TINY, method="rspg", budget=8, seeds=1, iterations=30, max_bond=2,
                 batch=4, progress=False, out=tmp_path)
    assert res.method == "rspg" and 1 <= res.classes_evaluated <= 8
    assert res.budget_used == res.classes_evaluated <= res.budget == 8
    keys = [ranking_key(e.graded, e.exact, len(e.results), e.class_id) for e in res.ranking()]
    assert keys == sorted(keys)  # the one rule of tally
    assert res.best_class_id == res.ranking()[0].class_id
    doc = json.loads((tmp_path / "result.json").read_text())
    assert doc["method"] == "rspg" and doc["batch"] == 4
    # the designer alone, evaluated by hand: its tally ranks as the search does
    cfg = design_swarm("H2O", TINY, max_bond=2)
    d, k = make_designer("rspg", cfg, 4, None, 0, 4, 1, target="H2O", iterations=30)
    assert isinstance(d, rspg.Learner) and k == 4
    told = []
    while (todo := d.ask(k)) is not None:
        evs = [_evaluation(cid, c, graded=(cid % 7) / 7) for cid, c in todo]
        told += evs
        d.tell(evs)
    assert len(told) == 4
    best = min(told, key=lambda e: e.sort_key)
    assert d.proposals()["H2O"]["class_id"] == best.class_id


def test_search_rspg_bad_input_is_one_clear_error(monkeypatch):
    with pytest.raises(SearchError, match="batch: expected at least 2 for method rspg"):
        search("H2O", TINY, method="rspg", budget=8, batch=1, progress=False)
    with pytest.raises(SearchError, match="budget: method rspg needs a budget"):
        search("H2O", TINY, method="rspg", progress=False)
    monkeypatch.setitem(sys.modules, "torch", None)  # as if torch were not installed
    with pytest.raises(SearchError, match=r"method rspg: expected torch .* fix: pip install"):
        search("H2O", TINY, method="rspg", budget=8, progress=False)


def test_search_drives_the_per_species_learners(tmp_path):
    res = search("H2O", TINY, method="per-species", budget=8, seeds=1, iterations=30,
                 max_bond=2, batch=4, progress=False, out=tmp_path)
    assert res.method == "per-species" and 1 <= res.classes_evaluated <= res.budget == 8
    keys = [ranking_key(e.graded, e.exact, len(e.results), e.class_id) for e in res.ranking()]
    assert keys == sorted(keys) and res.best_class_id == res.ranking()[0].class_id
    assert json.loads((tmp_path / "result.json").read_text())["batch"] == 4
    again = search("H2O", TINY, method="per-species", budget=8, seeds=1, iterations=30,
                   max_bond=2, batch=4, progress=False)
    assert [e.class_id for e in again.evaluations] == [e.class_id for e in res.evaluations]
    cfg = design_swarm("H2O", TINY, max_bond=2)
    d, k = make_designer("per-species", cfg, 4, None, 0, 4, 1, target="H2O", iterations=30)
    assert isinstance(d, per_species.IndependentLearners) and k == 4
    with pytest.raises(SearchError, match="batch: expected at least 2 for method per-species"):
        search("H2O", TINY, method="per-species", budget=8, batch=1, progress=False)
