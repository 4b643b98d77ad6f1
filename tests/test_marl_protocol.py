"""The MARL scripts at a smoke size: the protocol (training, evaluation, tables, figures) and the
leaf training scripts' command lines."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.heavy
def test_protocol_tiny_writes_every_table(tmp_path):
    pytest.importorskip("torchrl")
    out = tmp_path / "marl"
    cmd = [sys.executable, "benchmarks/marl_protocol.py", "--plan", "tiny", "--out", str(out)]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    for f in ("iqm.md", "iqm.csv", "curves.png", "transfer.md", "transfer.csv"):
        assert (out / f).is_file(), f
    rows = (out / "iqm.csv").read_text().splitlines()
    names = [r.split(",")[0] for r in rows[1:]]
    assert names == ["gibbs", "random", "still", "bc-deepsets", "ippo-deepsets",
                     "mappo-deepsets"]
    curve = json.loads((out / "runs" / "ippo-deepsets-s0" / "curve.json").read_text())
    assert curve["frames"] > 0 and curve["bc_frames"] > 0 and curve["eval_frames"] > 0
    assert curve["curve"][0]["frames"] == 0  # the warm start's own score comes first
    # resumable: a second run trains nothing and rewrites the same table
    before = (out / "iqm.md").read_text()
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    assert (out / "iqm.md").read_text() == before


@pytest.mark.parametrize("script", ["train/marl_ppo.py", "train/marl_imitate.py"])
def test_training_scripts_have_typed_options(script):
    pytest.importorskip("tyro")
    r = subprocess.run([sys.executable, script, "--help"], cwd=ROOT, capture_output=True,
                       text=True, check=True)
    assert "--task" in r.stdout and "--encoder" in r.stdout and "--seed" in r.stdout


def test_evaluate_command_rejects_an_unknown_policy(tmp_path):
    r = subprocess.run([sys.executable, "-m", "swarm_chem_env.marl.evaluate", "--policy",
                        str(tmp_path / "nope.pt"), "--seeds", "1", "--steps", "2"], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode != 0 and "expected 'gibbs', 'random', 'still' or a checkpoint" in r.stderr
