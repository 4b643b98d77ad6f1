"""Smoke tests of the PPO learner and its evaluation (:mod:`swarm_chem_env.design.learners`,
in-process ``main``) and of their leaf scripts ``train/ppo_bond_design.py`` and
``train/evaluate.py``."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch", reason="torch (the rl extra) is not installed")
pytest.importorskip("stable_baselines3", reason="stable-baselines3 (the rl extra) is not installed")

REPO = Path(__file__).resolve().parents[1]  # the train/ scripts are run from here

from swarm_chem_env.design.learners import evaluate  # noqa: E402
from swarm_chem_env.design.learners import ppo as ppo_bond_design  # noqa: E402

SMALL = ["--species", "hydrogen=8,oxygen=4", "--iterations", "200"]


def _last_json(text: str) -> dict:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return json.loads(lines[-1])


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """One 256-step PPO run on H2O with two SubprocVecEnv workers: (out, summary, stdout)."""
    out = tmp_path_factory.mktemp("ppo")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        summary = ppo_bond_design.main(["--target", "H2O", *SMALL, "--total-timesteps", "256",
                                        "--n-envs", "2", "--seed", "0", "--out", str(out)])
    return out, summary, buf.getvalue()


def test_train_writes_outputs_and_last_line_json(trained):
    out, summary, text = trained
    last = _last_json(text)
    assert last == summary
    assert (out / "model.zip").is_file()
    assert list((out / "checkpoints").glob("*.zip"))
    assert list((out / "tb").glob("events.out.tfevents.*"))
    rows = list(csv.DictReader((out / "progress.csv").open()))
    assert rows and int(rows[-1]["timesteps"]) == 256
    assert list(rows[0]) == ["timesteps", "episodes", "iterations", "mean_graded", "mean_exact",
                             "best_graded", "best_exact", "wall_time_s"]
    assert [int(r["timesteps"]) for r in rows] == sorted(int(r["timesteps"]) for r in rows)
    assert last["targets"] == ["H2O"] and last["species"] == {"hydrogen": 8, "oxygen": 4}
    assert last["total_timesteps"] == 256 and last["episodes"] == 256  # decisions = 1
    assert last["iterations"] == 256 * 200
    best = last["best"]
    assert set(best) >= {"bound", "orbitals", "class_id", "graded", "exact"}
    assert 0.0 <= best["exact"] <= best["graded"] <= 1.0
    assert float(rows[-1]["best_graded"]) == pytest.approx(best["graded"])
    fp = last["final_policy"]
    assert set(fp) >= {"bound", "orbitals", "class_id", "mean_graded", "mean_exact"}
    assert len(fp["bound"]) == 2 and len(fp["orbitals"]) == 2
    assert 0.0 <= fp["mean_graded"] <= 1.0 and last["wall_time_s"] > 0
    assert json.loads((out / "summary.json").read_text()) == last


def test_evaluate_on_a_target_it_was_not_trained_on(trained, capsys):
    out = trained[0]
    res = evaluate.main(["--model", str(out / "model.zip"), "--target", "H2O2",
                         "--episodes", "3", "--seed", "5", "--deterministic"])
    text = capsys.readouterr().out
    last = _last_json(text)
    assert last == res
    assert last["target"] == "H2O2" and last["episodes"] == 3
    assert last["trained_on"] == ["H2O"]
    assert 0.0 <= last["mean_exact"] <= last["mean_graded"] <= 1.0
    c = last["constraints"]
    assert set(c) >= {"bound", "orbitals", "class_id"} and c["count"] == 3  # deterministic
    assert "episode" in text.splitlines()[0]


def test_evaluate_rejects_a_swarm_with_other_species(trained, capsys):
    out = trained[0]
    with pytest.raises(SystemExit) as exc:
        evaluate.main(["--model", str(out / "model.zip"), "--target", "CH4",
                       "--species", "hydrogen=8,carbon=2", "--episodes", "1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "trained on a swarm of ['hydrogen', 'oxygen']" in err


def test_train_is_deterministic_with_one_env(tmp_path, capsys):
    runs = []
    for name in ("a", "b"):
        s = ppo_bond_design.main(["--target", "H2O", *SMALL, "--total-timesteps", "64",
                                  "--n-envs", "1", "--seed", "3", "--eval-episodes", "2",
                                  "--out", str(tmp_path / name)])
        s.pop("wall_time_s")
        s.pop("out")
        runs.append(s)
    capsys.readouterr()
    assert runs[0] == runs[1]


def test_bad_training_options_are_one_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        ppo_bond_design.main(["--targets", "H2O,H2O2", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "a list of targets needs one swarm" in capsys.readouterr().err


def test_scripts_run_as_files_from_the_repo_root():
    for script in ("train/ppo_bond_design.py", "train/evaluate.py"):
        r = subprocess.run([sys.executable, script, "--help"], cwd=REPO, capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert "--target" in r.stdout
