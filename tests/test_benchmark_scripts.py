"""The result scripts, at a tiny size: the same code that made the committed results runs in CI."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import run_script

REPO = Path(__file__).resolve().parents[1]

pytest.importorskip("stable_baselines3", reason="the design benchmark trains PPO (the rl extra)")
pytest.importorskip("optuna", reason="the design benchmark runs TPE (the design extra)")


def _last_json(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.heavy
def test_design_benchmark_tiny_writes_its_tables_and_curves(tmp_path):
    proc = run_script("benchmarks/design_benchmark.py",
                      "--tiny", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["targets"] == 2 and last["rows"] >= 8
    for name in ("table.md", "table.csv", "curves.png", "goal_conditioned.md", "results.json"):
        assert (tmp_path / name).stat().st_size > 0
    res = json.loads((tmp_path / "results.json").read_text())
    # the paper's water constraints score 1.0 on water even on the tiny swarm
    assert res["targets"]["H2O"]["methods"]["paper"]["graded"] == 1.0
    assert res["targets"]["H2O"]["methods"]["exhaustive optimum"]["graded"] == 1.0


@pytest.mark.heavy
def test_bench_design_quick_prints_its_figures():
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_design.py"),
                           "--quick", "--workers", "1", "--json"], capture_output=True,
                          text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["exhaustive"]["episodes"] > 0


@pytest.mark.heavy
def test_design_learners_tiny_writes_its_tables_and_curves(tmp_path):
    proc = run_script("benchmarks/design_learners.py",
                      "--tiny", "--rspg-iterations", "30", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["targets"] == 2 and last["runs"] == 7  # + the per-species learners on C2H8N2
    for name in ("table.md", "table.csv", "curves.png", "results.json"):
        assert (tmp_path / name).stat().st_size > 0
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["paper"]["H2O"]["graded"] == 1.0  # the paper's water rules, fresh seeds
    methods = {(r["method"], r["stage"]) for r in res["rows"]}
    assert ("rspg", "full") in methods and ("tpe", "full") in methods
    for r in res["rows"]:  # every proposal is scored on fresh seeds, within [0, 1]
        assert 0.0 <= r["graded"] <= 1.0 and r["graded_ci95"] >= 0.0
        # the learners: twice the episodes of half the length (tiny: 16 x 60 iterations)
        learner = r["method"] in ("rspg", "marl")
        assert r["iterations_per_episode"] == (30 if learner else 60)
        if r["stage"] == "full":
            assert r["episodes"] == (32 if learner else 16)
    # the learner alone, its searches read from the run above (the same protocol)
    again = tmp_path / "again"
    proc = run_script("benchmarks/design_learners.py",
                      "--tiny", "--methods", "rspg", "--marl-targets", "", "--targets",
                      "H2O", "--baseline", str(tmp_path), "--out", str(again))
    assert proc.returncode == 0, proc.stderr[-2000:]
    both = json.loads((again / "results.json").read_text())
    base = [r for r in res["rows"] if r["method"] in ("random", "tpe") and r["target"] == "H2O"]
    assert [r for r in both["rows"] if r["method"] != "rspg"] == base
    assert {k for k in both["curves"] if "|rspg|" not in k} == {
        k for k in res["curves"] if k.startswith("H2O|") and "|rspg|" not in k}
    assert "TPE" in (again / "table.md").read_text()
    bad = run_script("benchmarks/design_learners.py",
                     "--tiny", "--early", "2", "--baseline", str(tmp_path), "--out",
                     str(tmp_path / "bad"))
    assert bad.returncode == 2 and "--baseline: expected the same protocol" in bad.stderr


def test_design_full_size_scores_the_paper_water_rules():
    proc = run_script("benchmarks/design_full_size.py",
                      "--target", "H2O", "--species", "hydrogen=8,oxygen=4",
                      "--iterations", "400", "--seeds", "2", "--workers", "1",
                      "--bound", "[1, 2]", "--orbitals", "[[1, 1], [2, 0]]")
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["seeds"] == [10_000, 10_001] and last["molecules_possible"] == 4
    assert last["molecules"] == pytest.approx(last["exact"] * 12 / 3)
    assert 0.0 <= last["exact"] <= last["graded"] <= 1.0
    bad = run_script("benchmarks/design_full_size.py",
                     "--target", "H2O", "--species", "hydrogen=8,oxygen=4",
                     "--bound", "[1, 2", "--orbitals", "[[1, 1], [2, 0]]")
    assert bad.returncode == 2 and "error:" in bad.stderr and "Traceback" not in bad.stderr


def _script(name: str):
    """A benchmark script as a module (loaded from its file: benchmarks/ is not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"bench_{name}", REPO / "benchmarks" /
                                                  f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_amortised_split_holds_out_every_kind_disjointly():
    mod = _script("design_amortised")
    generate_targets, split = mod.generate_targets, mod.split

    targets = generate_targets()
    every = [t for v in targets.values() for t in v]
    assert len(every) == len(set(every)) == 29
    train, held = split(targets, 10, 0)
    assert len(held) == 10 and not set(train) & set(held)
    assert sorted(train + held) == sorted(every)
    for kind, ts in targets.items():  # every kind is held out and trained on
        assert set(ts) & set(held) and set(ts) & set(train), kind
    assert split(targets, 10, 0) == (train, held)  # seeded
    assert split(targets, 10, 1)[1] != held


@pytest.fixture(scope="module")
def amortised_tiny(tmp_path_factory):
    """One tiny design_amortised.py run, shared by the tests below (its folder, its process);
    inline (``--workers 1``): spawned workers would each load torch and the kernels again."""
    out = tmp_path_factory.mktemp("amortised") / "a"
    proc = run_script("benchmarks/design_amortised.py",
                      "--tiny", "--workers", "1", "--out", str(out))
    return out, proc


@pytest.mark.heavy
def test_design_amortised_tiny_scores_one_shot_fine_tuned_and_tpe(amortised_tiny):
    tmp_path, proc = amortised_tiny
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["held_out"] == 2 and last["train_targets"] == 2
    for name in ("table.md", "table.csv", "results.json", "train/policy.pt",
                 "train/outcomes.npz"):
        assert (tmp_path / name).stat().st_size > 0
    res = json.loads((tmp_path / "results.json").read_text())
    assert not set(res["held_out"]) & set(res["train_targets"])
    methods = {}
    for r in res["rows"]:
        methods.setdefault(r["target"], {})[r["method"]] = r
        assert 0.0 <= r["exact"] <= r["graded"] <= 1.0
    for t in res["held_out"]:  # the four proposals, each charged what it simulated
        m = methods[t]
        assert set(m) == {"one-shot", "one-shot (policy)", "fine-tuned", "TPE"}
        assert m["one-shot"]["iterations_per_target"] == 0
        assert m["one-shot (policy)"]["iterations_per_target"] == 0
        assert m["fine-tuned"]["iterations_per_target"] == 2 * 60
        assert m["TPE"]["iterations_per_target"] == 4 * 60
    assert res["training"]["iterations_used"] == 16 * 60


@pytest.mark.heavy
def test_design_amortised_reads_another_runs_searches_and_refuses_a_mismatch(tmp_path,
                                                                           amortised_tiny):
    def run(out, *extra):
        return run_script("benchmarks/design_amortised.py", "--tiny", "--workers", "1", "--out",
                          out, *extra)

    a, proc = amortised_tiny  # the tiny run of the test above (run once for both)
    assert proc.returncode == 0, proc.stderr[-2000:]
    b = run(tmp_path / "b", "--seed", "2", "--tpe-seed", "1", "--tpe-from", str(a))
    assert b.returncode == 0, b.stderr[-2000:]
    assert not (tmp_path / "b" / "tpe").exists()  # nothing searched, nothing written there
    ra, rb = (json.loads((d / "results.json").read_text()) for d in (a, tmp_path / "b"))
    tpe = [[r for r in res["rows"] if r["method"] == "TPE"] for res in (ra, rb)]
    assert tpe[0] == tpe[1]  # the same searches, scored on the same fresh seeds
    assert rb["training"]["job"]["seed"] == 2
    bad = run(tmp_path / "c", "--tpe-from", str(a), "--tpe-seed", "7")
    assert bad.returncode == 2
    assert "--tpe-from" in bad.stderr and "expected a finished TPE search" in bad.stderr


def test_profile_step_prints_every_stage_and_the_pair_loop_alone():
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "profile_step.py"),
                           "--warmup", "30", "--reps", "3", "--json"], capture_output=True,
                          text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["pair loop alone, ns per term"] > 0.0
    for name in ("water (steady)", "design H2O (36 robots)"):
        r = last[name]
        # a difference of two timings: finite, but its sign is noise at this tiny size under
        # load (speed is shown by the script's figures, never asserted)
        assert r["pair terms"] > 0 and math.isfinite(r["ns per pair term in the sampler"])
        for stage in ("neighbour lists", "bond partition", "sampler", "fused step",
                      "sampler draws"):
            assert r["us"][stage] > 0.0
        for part, x in r["step speed-up if it took no time"].items():
            assert x > 1.0, (part, x)  # the step minus a part that takes time is faster


@pytest.mark.heavy
def test_design_schedules_tiny_scores_static_open_and_closed_loop(tmp_path):
    proc = run_script("benchmarks/design_schedules.py",
                      "--tiny", "--workers", "1", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["target"] == "chain:3" and "static optimum" in last
    res = json.loads((tmp_path / "results.json").read_text())
    methods = {r["method"] for r in res["rows"]}
    assert methods == {"static", "open-loop (best sampled)", "closed-loop (best sampled)",
                       "closed-loop (greedy policy)"}
    for r in res["rows"]:
        assert 0.0 <= r["exact"] <= r["graded"] <= 1.0 and r["cost_iterations"] > 0
        if r["method"] != "static" and r["method"] != "closed-loop (greedy policy)":
            assert " → " in r["setting"]  # one setting per decision
    # the static optimum is one of the scored static classes, the best by fresh-seed exact
    static = [r for r in res["rows"] if r["method"] == "static"]
    assert last["static optimum"]["exact"] == max(r["exact"] for r in static)
    fig = tmp_path / "schedule.png"
    proc = run_script("benchmarks/schedule_figure.py",
                      "--results", str(tmp_path), "--out", str(fig), "--seeds", "2",
                      "--every", "20")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert fig.stat().st_size > 0 and "static optimum" in _last_json(proc.stdout)


def test_design_composition_tiny_scores_the_fixed_and_the_designed_swarms(tmp_path):
    proc = run_script("benchmarks/design_composition.py",
                      "--tiny", "--workers", "1", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = _last_json(proc.stdout)["summary"]["chain:3"]
    res = json.loads((tmp_path / "results.json").read_text())
    fixed = [r for r in res["rows"] if r["method"] == "fixed by hand"]
    designed = [r for r in res["rows"] if r["method"] != "fixed by hand"]
    assert len(fixed) == 1 and len(designed) == 1  # the best of the fixed side's top, one run
    assert fixed[0]["composition"] == "oxygen=2,carbon=1"  # tiny: the robots of one chain
    counts = dict(x.split("=") for x in designed[0]["composition"].split(","))
    assert sum(int(v) for v in counts.values()) == 3 and min(int(v) for v in counts.values()) >= 1
    assert summary["fixed_exact"] == fixed[0]["exact"]
    for r in res["rows"]:
        assert 0.0 <= r["exact"] <= r["graded"] <= 1.0 and r["cost_iterations"] > 0


def test_bridge_design_tiny_writes_the_distance_and_moves_tables(tmp_path):
    proc = run_script("benchmarks/bridge_design.py",
                      "--tiny", "--workers", "1", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads((tmp_path / "results.json").read_text())
    rules = {(r["preset"], r["distance_m"], r["rules"]) for r in res["distance"]}
    assert rules == {(p, d, k) for p, ds in (("bridge", (0.5, 1.0)),
                                            ("bridge-real", (0.5, 0.75)))
                     for d in ds for k in ("paper", "rspg", "tpe")}
    for r in res["distance"]:
        assert r["runs"] == 2 and 0 <= r["connected"] <= 2
        assert r["rate_lo95"] <= r["rate"] <= r["rate_hi95"]
    variants = {(r["preset"], r["variant"]) for r in res["moves"]}
    # 4 per preset and the rules designed per move, and the learned per-move schedule on the
    # real robots (tiny: 2 whole runs)
    assert len(variants) == 11 and all(r["event"] == "connect" for r in res["moves"])
    assert ("bridge-real", "learned schedule") in variants
    for p, moves in (("bridge", 3), ("bridge-real", 2)):
        assert (p, "designed per move") in variants
        pm = res["cost"][p]
        assert len(pm["permove"]) == moves + 1 and len(pm["permove_search"]) == moves
        assert (tmp_path / f"permove_{p}.json").is_file()
    sched = res["cost"]["bridge-real"]
    assert sched["schedule_episodes"] == 2 and len(sched["schedule"]) == 3  # start + 2 moves
    from swarm_chem_env.reproduce.bridge import default_steps

    assert sched["schedule_iterations"] == 2 * default_steps("bridge-real")  # whole runs
    from swarm_chem_env.play.schedule_demand import ScheduleDemand

    # reconnection against the distance anchor 1 is moved to, from the rules designed above
    proc = run_script("benchmarks/bridge_reconnect.py",
                      "--tiny", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "reconnect.csv")))
    assert {(r["distance_m"], r["rules"]) for r in rows} == {
        (d, k) for d in ("0.8", "0.9") for k in ("switch", "paper")}
    for r in rows:
        assert int(r["runs"]) == 2 and 0 <= int(r["reconnected"]) <= 2
    live = ScheduleDemand.load(tmp_path / "schedule_bridge-real.json")  # play replays it
    assert live.target_spec == "bridge-real:moves" and len(live.phases) == 3
    assert sum(ph.iterations for ph in live.phases) == default_steps("bridge-real")
    assert (tmp_path / "distance.md").read_text().count("\n") == 2 + len(res["distance"])
