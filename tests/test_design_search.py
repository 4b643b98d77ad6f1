"""Search baselines over the canonical bond-constraint classes (``swarm_chem_env.design.search``).

Tiny swarms (8 H + 4 O), one or two seeds and a few hundred iterations keep the file fast; the
exhaustive searches use ``max_bond`` 2 (80 classes), which still contains the
paper's water constraints (H bound 1, H→O 1; O bound 2, O→H 2, O→O 0).
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from swarm_chem_env._io import OutputPathError
from swarm_chem_env.design.canonical import class_id, count_classes
from swarm_chem_env.design.search import (
    EpisodeCache,
    SearchError,
    evaluate,
    search,
)
from swarm_chem_env.design.swarm import design_swarm, swarm_key

ROOT = Path(__file__).resolve().parents[1]
needs_optuna = pytest.mark.skipif(importlib.util.find_spec("optuna") is None,
                                  reason="method tpe needs optuna (pip install optuna)")
TINY = "hydrogen=8,oxygen=4"
COUNTS = [8, 4]
# the paper's water: H bound 1, H->H 0 or 1, H->O 1; O bound 2, O->H 2, O->O 0
PAPER = [((1, 2), ((0, 1), (2, 0))), ((1, 2), ((1, 1), (2, 0)))]


def _paper_ids(max_bond: int) -> set[int]:
    return {class_id(b, o, max_bond, COUNTS) for b, o in PAPER}


@pytest.fixture(scope="module")
def exhaustive(tmp_path_factory):
    """One exhaustive search (80 classes x 1 seed x 200 iterations), then the same again."""
    out = tmp_path_factory.mktemp("exhaustive")
    kw = dict(method="exhaustive", seeds=1, iterations=200, max_bond=2, out=out, progress=False)
    first = search("H2O", TINY, **kw)
    second = search("H2O", TINY, **kw)
    return out, first, second


def test_exhaustive_finds_the_paper_water_constraints(exhaustive):
    _out, res, _ = exhaustive
    assert res.classes_evaluated == count_classes(2, 2, COUNTS) == 80
    assert res.episodes == 80 and res.cache_hits == 0
    assert res.simulated_iterations == 80 * 200
    assert res.best_score == 1.0 and res.best_exact == 1.0
    best = [e for e in res.ranking() if e.sort_key[:2] == (-res.best_score, -res.best_exact)]
    ids = {e.class_id for e in best}
    assert _paper_ids(2) <= ids, [(e.bound, e.orbitals) for e in best]
    # ties break by the smallest class id: H->H 0 (the simpler of the two paper classes)
    assert res.best_class_id == min(ids)
    assert (res.best_bound, res.best_orbitals) == PAPER[0]
    # the ranking is sorted by (graded desc, exact desc, class id asc)
    keys = [e.sort_key for e in res.ranking()]
    assert keys == sorted(keys)


def test_cache_makes_a_repeated_search_free(exhaustive):
    out, first, second = exhaustive
    assert second.episodes == 0 and second.simulated_iterations == 0
    assert second.cache_hits == 80
    assert (second.best_class_id, second.best_score, second.best_exact) == \
        (first.best_class_id, first.best_score, first.best_exact)
    assert second.history == first.history
    lines = (out / "cache.jsonl").read_text().splitlines()
    assert len(lines) == 80
    doc = json.loads((out / "result.json").read_text())
    assert doc["best"]["class_id"] == first.best_class_id and doc["episodes"] == 0
    assert len(doc["ranking"]) == 80
    with open(out / "history.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 80 and rows[-1]["episode"] == "80"
    assert float(rows[-1]["best_score"]) == first.best_score
    best_so_far = [float(r["best_score"]) for r in rows]
    assert best_so_far == sorted(best_so_far)


def test_cache_line_that_is_not_utf8_is_named_skipped_and_the_rest_loads(tmp_path):
    cfg = design_swarm("H2O", TINY, max_bond=2)
    path = tmp_path / "cache.jsonl"
    with EpisodeCache(path) as cache:
        evaluate(cfg, "H2O", *PAPER[0], seeds=2, iterations=50, cache=cache)
    first, second = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(first + b'{"target": "\xff\xfe"}\n' + second)
    with pytest.warns(RuntimeWarning, match=r"cache\.jsonl, line 2: not UTF-8.*line skipped"):
        cache = EpisodeCache(path)
    assert len(cache) == 2 and cache.skipped_lines == 1


def test_cache_survives_a_truncated_last_line(tmp_path):
    cfg = design_swarm("H2O", TINY, max_bond=2)
    path = tmp_path / "cache.jsonl"
    with EpisodeCache(path) as cache:
        ev = evaluate(cfg, "H2O", *PAPER[0], seeds=2, iterations=50, cache=cache)
    assert cache.misses == 2 and cache.hits == 0
    text = path.read_text()
    path.write_text(text + text.splitlines()[0][:37])  # an interrupted append
    with EpisodeCache(path) as cache:
        assert len(cache) == 2 and cache.skipped_lines == 1
        again = evaluate(cfg, "H2O", *PAPER[0], seeds=[0, 1, 2], iterations=50, cache=cache)
        assert cache.hits == 2 and cache.misses == 1
    assert again.results[:2] == ev.results
    with EpisodeCache(path) as cache:  # the new record did not merge into the cut line
        assert len(cache) == 3 and cache.skipped_lines == 1
    # a different key misses: iterations, early stop and the swarm are part of it
    k = EpisodeCache.key("H2O", swarm_key(cfg), ev.class_id, 0, 50, None)
    assert k in cache and EpisodeCache.key("H2O", swarm_key(cfg), ev.class_id, 0, 50, 20) \
        not in cache


def test_evaluate_means_over_seeds():
    cfg = design_swarm("H2O", TINY, max_bond=2)
    graded, exact, results = evaluate(cfg, "H2O", [1, 2], [[0, 1], [4, 0]], seeds=2,
                                      iterations=30)  # canonicalised: O->H 4 acts as 2
    assert [r.seed for r in results] == [0, 1]
    assert graded == pytest.approx(sum(r.graded for r in results) / 2)
    assert exact == pytest.approx(sum(r.exact for r in results) / 2)
    assert results[0].orbitals == ((0, 1), (2, 0))


@pytest.mark.parametrize("method", ["random", pytest.param("tpe", marks=needs_optuna)])
def test_budget_and_determinism(method):
    kw = dict(method=method, budget=13, seeds=2, iterations=40, progress=False)
    a = search("H2O", TINY, seed=5, **kw)
    b = search("H2O", TINY, seed=5, **kw)
    assert a.episodes == 12 and a.classes_evaluated == 6  # 13 // 2 classes, 2 seeds each
    assert a.budget_used <= 13 and a.cache_hits == 0
    assert len({e.class_id for e in a.evaluations}) == 6
    assert [e.class_id for e in a.evaluations] == [e.class_id for e in b.evaluations]
    assert [e.graded for e in a.evaluations] == [e.graded for e in b.evaluations]
    assert a.history == b.history and [h[0] for h in a.history] == [2, 4, 6, 8, 10, 12]
    c = search("H2O", TINY, seed=6, **kw)
    assert [e.class_id for e in c.evaluations] != [e.class_id for e in a.evaluations]


@needs_optuna
def test_tpe_finds_water_and_reuses_classes(tmp_path):
    res = search("H2O", TINY, method="tpe", budget=60, seeds=1, iterations=200, seed=0,
                 out=tmp_path, progress=False)
    assert res.episodes <= 60 and res.classes_evaluated == len(res.evaluations)
    assert len({e.class_id for e in res.evaluations}) == res.classes_evaluated
    assert res.best_score == 1.0
    # the same search again: every class from the cache, the same path
    again = search("H2O", TINY, method="tpe", budget=60, seeds=1, iterations=200, seed=0,
                   out=tmp_path, progress=False)
    assert again.episodes == 0 and again.cache_hits == res.episodes
    assert [e.class_id for e in again.evaluations] == [e.class_id for e in res.evaluations]


def test_workers_do_not_change_exhaustive_or_random():
    kw = dict(seeds=1, iterations=40, max_bond=2, progress=False)
    one = search("H2O", TINY, method="exhaustive", workers=1, **kw)
    two = search("H2O", TINY, method="exhaustive", workers=2, **kw)
    assert one.classes_evaluated == 80
    assert [(e.class_id, e.graded) for e in one.evaluations] == \
        [(e.class_id, e.graded) for e in two.evaluations]
    assert one.history == two.history and one.best_class_id == two.best_class_id
    r1 = search("H2O", TINY, method="random", budget=10, seed=1, workers=1, **kw)
    r2 = search("H2O", TINY, method="random", budget=10, seed=1, workers=2, **kw)
    assert [(e.class_id, e.graded) for e in r1.evaluations] == \
        [(e.class_id, e.graded) for e in r2.evaluations]


@pytest.mark.heavy
def test_ray_backend_gives_the_same_search(ray_executor):
    kw = dict(seeds=1, iterations=40, max_bond=2, progress=False, method="random", budget=10,
              seed=1)
    one = search("H2O", TINY, workers=1, **kw)
    ray = search("H2O", TINY, workers=2, backend="ray", **kw)
    assert [(e.class_id, e.graded) for e in one.evaluations] == \
        [(e.class_id, e.graded) for e in ray.evaluations]


def test_early_stop_keeps_the_ranking():
    cfg = design_swarm("H2O", TINY)
    classes = [*PAPER, ((1, 2), ((0, 1), (2, 1))), ((1, 1), ((0, 1), (1, 0))),
               ((1, 3), ((0, 1), (3, 0))), ((2, 2), ((1, 1), (2, 1))),
               ((1, 2), ((1, 1), (1, 1))), ((2, 1), ((1, 1), (1, 0)))]
    full = [evaluate(cfg, "H2O", b, o, seeds=2, iterations=800) for b, o in classes]
    early = [evaluate(cfg, "H2O", b, o, seeds=2, iterations=800, early_stop=100)
             for b, o in classes]

    def ranking(evs):
        return [e.class_id for e in sorted(evs, key=lambda e: e.sort_key)]

    assert ranking(early) == ranking(full)
    assert [e.graded for e in early] == [e.graded for e in full]
    spent = sum(r.iterations for e in early for r in e.results)
    assert spent < sum(r.iterations for e in full for r in e.results)
    assert all(r.iterations < 800 for e in early[:2] for r in e.results)  # water saturates


def test_api_rejects_bad_input(tmp_path):
    with pytest.raises(SearchError, match="method"):
        search("H2O", TINY, method="grid", budget=4)
    with pytest.raises(SearchError, match="budget"):
        search("H2O", TINY, method="random", budget=0)
    with pytest.raises(SearchError, match="needs a budget"):
        search("H2O", TINY, method="tpe")
    with pytest.raises(SearchError, match="2,679,857 classes.*random or tpe"):
        search("H2O", "hydrogen=8,nitrogen=4,oxygen=4", method="exhaustive")
    with pytest.raises(SearchError, match="more than the budget"):
        search("H2O", TINY, method="exhaustive", budget=10, max_bond=2)
    with pytest.raises(SearchError, match="species"):
        search("H2O", "helium=3", method="random", budget=4)
    (tmp_path / "f").write_text("")
    with pytest.raises(OutputPathError, match="--out"):
        search("H2O", TINY, method="random", budget=4, out=tmp_path / "f" / "sub")


# ---- the command line -----------------------------------------------------------------------
def _cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = dict(os.environ, CI="1")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, "-m", "swarm_chem_env.cli", "design", "search",
                           *map(str, args)], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_cli_prints_one_json_object_last(tmp_path):
    p = _cli("--target", "H2O", "--species", TINY, "--method", "random", "--budget", "6",
             "--seeds", "2", "--iterations", "40", "--workers", "1", "--early-stop", "20",
             "--out", tmp_path / "run", "--seed", "2")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout.splitlines()[-1])
    for key in ("target", "species", "method", "best", "score", "exact", "episodes",
                "iterations", "cache_hits", "wall_time_s"):
        assert key in doc, key
    assert set(doc["best"]) == {"bound", "orbitals", "class_id"}
    assert doc["species"] == {"hydrogen": 8, "oxygen": 4} and doc["method"] == "random"
    assert doc["episodes"] == 6 and doc["cache_hits"] == 0 and 0 < doc["iterations"] <= 240
    assert (tmp_path / "run" / "result.json").is_file()
    assert (tmp_path / "run" / "history.csv").is_file()


@pytest.mark.parametrize("case", ["method", "budget0", "too_many", "out", "no_budget"])
def test_cli_bad_input_is_one_line(case, tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    base = ["--target", "H2O", "--species", TINY, "--iterations", "20000", "--out",
            tmp_path / "run"]
    args = {
        "method": [*base, "--method", "annealing", "--budget", "10"],
        "budget0": [*base, "--method", "random", "--budget", "0"],
        "too_many": ["--target", "H2O", "--species", "hydrogen=8,nitrogen=4,oxygen=4",
                     "--method", "exhaustive", "--out", tmp_path / "run"],
        "out": ["--target", "H2O", "--species", TINY, "--method", "random", "--budget", "999",
                "--iterations", "20000", "--out", a_file / "sub"],
        "no_budget": [*base, "--method", "tpe"],
    }[case]
    p = _cli(*args)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == ""
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    assert "Traceback" not in p.stderr
    word = {"method": "annealing", "budget0": "--budget", "too_many": "random or tpe",
            "out": str(a_file), "no_budget": "budget"}[case]
    assert word in lines[0], lines[0]
    assert not (tmp_path / "run" / "cache.jsonl").exists()
