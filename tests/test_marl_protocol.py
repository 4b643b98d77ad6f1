"""The MARL scripts at a smoke size: the protocol (training, evaluation, tables, figures) and the
leaf training scripts' command lines."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import run_script

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.heavy
def test_protocol_tiny_writes_every_table(tmp_path):
    pytest.importorskip("torchrl")
    out = tmp_path / "marl"
    args = ["--plan", "tiny", "--out", out]
    run = run_script("benchmarks/marl_protocol.py", *args)
    assert run.returncode == 0, run.stderr[-2000:]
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
    again = run_script("benchmarks/marl_protocol.py", *args)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (out / "iqm.md").read_text() == before


@pytest.mark.parametrize("script", ["train/marl_ppo.py", "train/marl_imitate.py"])
def test_training_scripts_have_typed_options(script):
    pytest.importorskip("tyro")
    r = run_script(script, "--help")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "--task" in r.stdout and "--encoder" in r.stdout and "--seed" in r.stdout


def test_evaluate_command_rejects_an_unknown_policy(tmp_path):
    r = run_script("swarm_chem_env.marl.evaluate", "--policy", tmp_path / "nope.pt", "--seeds",
                   "1", "--steps", "2", module=True)
    assert r.returncode != 0 and "expected 'gibbs', 'random', 'still' or a checkpoint" in r.stderr
