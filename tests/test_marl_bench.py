"""The MARL throughput benchmark at its CI size: the script that made
docs/results/marl/throughput writes its two tables and its machine record, every figure a
positive finite number."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

pytest.importorskip("torchrl", reason="the benchmark steps the TorchRL env (the torchrl extra)")
pytest.importorskip("vmas", reason="the benchmark compares VMAS (the marl extra)")

NUMERIC = {"throughput": ("agent_steps_per_s", "us_per_agent_step", "agent_steps_per_s_wall",
                          "us_per_agent_step_wall", "ms_per_step", "vs_physics"),
           "controller_cost": ("ms_per_swarm_step", "ms_per_swarm_step_wall", "us_per_robot")}


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_bench_marl_env_tiny_writes_positive_finite_tables(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_marl_env.py"),
                           "--tiny", "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = json.loads(proc.stdout.strip().splitlines()[-1])
    rows = _rows(tmp_path / "throughput.csv")
    assert last["rows"] == len(rows)
    assert {r["row"] for r in rows} >= {"(a)", "(b)", "(c)", "(d)"}
    crows = _rows(tmp_path / "controller_cost.csv")
    assert last["controller_rows"] == len(crows) == 4  # Gibbs, deepsets, mlp, physics at 36
    for stem, table in (("throughput", rows), ("controller_cost", crows)):
        md = (tmp_path / f"{stem}.md").read_text()
        assert md.count("\n|") == len(table) + 2  # the header, the rule and the rows
        for r in table:
            for key in NUMERIC[stem]:
                x = float(r[key])
                assert math.isfinite(x) and x > 0, (stem, r, key)
    a = next(r for r in rows if r["row"] == "(a)")
    assert float(a["vs_physics"]) == 1.0
    info = json.loads((tmp_path / "machine.json").read_text())
    for key in ("cpu_model", "torch", "numba", "vmas", "date_utc", "load_average_1_5_15_start"):
        assert info[key], key
    assert info["numba_threads"] == 1 and info["torch_threads"] == 1
