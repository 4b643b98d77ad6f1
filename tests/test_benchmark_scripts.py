"""The result scripts, at a tiny size: the same code that made the committed results runs in CI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

pytest.importorskip("stable_baselines3", reason="the design benchmark trains PPO (the rl extra)")
pytest.importorskip("optuna", reason="the design benchmark runs TPE (the design extra)")


def _last_json(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.heavy
def test_design_benchmark_tiny_writes_its_tables_and_curves(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "design_benchmark.py"),
                           "--tiny", "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=900, cwd=REPO)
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
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_design.py"), "--quick",
                           "--workers", "1", "--json"], capture_output=True, text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["exhaustive"]["episodes"] > 0


@pytest.mark.heavy
def test_design_learners_tiny_writes_its_tables_and_curves(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "design_learners.py"),
                           "--tiny", "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=900, cwd=REPO)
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


def test_design_full_size_scores_the_paper_water_rules():
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "design_full_size.py"),
                           "--target", "H2O", "--species", "hydrogen=8,oxygen=4",
                           "--iterations", "400", "--seeds", "2", "--workers", "1",
                           "--bound", "[1, 2]", "--orbitals", "[[1, 1], [2, 0]]"],
                          capture_output=True, text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = _last_json(proc.stdout)
    assert last["seeds"] == [10_000, 10_001] and last["molecules_possible"] == 4
    assert last["molecules"] == pytest.approx(last["exact"] * 12 / 3)
    assert 0.0 <= last["exact"] <= last["graded"] <= 1.0
    bad = subprocess.run([sys.executable, str(REPO / "benchmarks" / "design_full_size.py"),
                          "--target", "H2O", "--species", "hydrogen=8,oxygen=4",
                          "--bound", "[1, 2", "--orbitals", "[[1, 1], [2, 0]]"],
                         capture_output=True, text=True, timeout=600, cwd=REPO)
    assert bad.returncode == 2 and "error:" in bad.stderr and "Traceback" not in bad.stderr
