"""Tests for ``swarm-chem reproduce`` / ``summarize``: statistics, storage, resume, backends.

The sweep tests run the real simulator through the real command line (``python -m
swarm_chem_env.cli``), on tiny sweeps (water, 3 runs x 200 steps), and compare run files byte for
byte: an interrupted-then-resumed sweep, a two-worker sweep and a Ray sweep must all store exactly
what one uninterrupted single-worker sweep stores.
"""

from __future__ import annotations

import csv
import gzip
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import run_script
from scipy import stats as sps

from swarm_chem_env.configs import load_config
from swarm_chem_env.reproduce import store
from swarm_chem_env.reproduce.report import PAPER_VALUES
from swarm_chem_env.reproduce.runner import execute_run, resolve_experiments, run_sweep
from swarm_chem_env.reproduce.stats import mean_ci
from swarm_chem_env.reproduce.store import ReproduceError, RunsFailedError
from swarm_chem_env.simulator import run_swarm

ROOT = Path(__file__).resolve().parents[1]
CLI = "swarm_chem_env.cli"
RUN_FILES = (store.METRICS_FILE, store.FINAL_FILE, store.STATE_FILE)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ---- helpers --------------------------------------------------------------------------------
def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["CI"] = "1"  # no progress bar
    return env


def _cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", CLI, *args]


def cli(*args: str, check: bool = True):
    """The command line's ``main`` in this process (:func:`conftest.run_script`); the
    interrupted sweep below runs the real one in a subprocess (it is killed)."""
    p = run_script(CLI, *args, module=True)
    if check and p.returncode != 0:
        raise AssertionError(f"{args} exited {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p


def sweep(out: Path, *extra: str, runs: int = 3, steps: int = 200, workers: int = 1):
    return cli("reproduce", "water", "--runs", str(runs), "--steps", str(steps),
               "--workers", str(workers), "--out", str(out), "--no-figures", *extra)


def assert_same_runs(a: Path, b: Path, runs=range(3), experiment: str = "water") -> None:
    for r in runs:
        ra, rb = store.run_dir(a, experiment, r), store.run_dir(b, experiment, r)
        for name in RUN_FILES:
            assert (ra / name).read_bytes() == (rb / name).read_bytes(), f"{rb / name} differs"


def no_tmp_left(out: Path) -> list[Path]:
    return [p for p in out.rglob("*") if ".tmp" in p.name]


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """One uninterrupted single-worker sweep: water, runs 0-2 (seeds 1-3), 200 steps."""
    out = tmp_path_factory.mktemp("reference") / "sweep"
    sweep(out)
    return out


# ---- statistics ---------------------------------------------------------------------------
def test_mean_ci_matches_scipy_interval():
    x = np.array([0.12, 0.17, 0.13, 0.15, 0.19, 0.11, 0.16])
    mean, hw = mean_ci(x)
    lo, hi = sps.t.interval(0.99, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
    assert mean == pytest.approx(x.mean(), rel=1e-15)
    assert mean - hw == pytest.approx(lo, rel=1e-12)
    assert mean + hw == pytest.approx(hi, rel=1e-12)
    # golden number: [1..5] has s = sqrt(2.5), t_{0.995, 4} = 4.604094...
    m5, h5 = mean_ci([1, 2, 3, 4, 5])
    assert (m5, h5) == pytest.approx((3.0, 4.604094 * np.sqrt(2.5) / np.sqrt(5)), rel=1e-6)
    assert mean_ci([1, 2, 3, 4, 5], confidence=0.95)[1] == pytest.approx(1.963243, rel=1e-6)
    assert isinstance(mean, float) and isinstance(hw, float)


def test_mean_ci_axis_and_edge_cases():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 40))  # (runs, iterations)
    mean, hw = mean_ci(a, axis=0)
    assert mean.shape == hw.shape == (40,)
    for j in (0, 17, 39):
        assert (mean[j], hw[j]) == pytest.approx(mean_ci(a[:, j]), rel=1e-12)
    m1, h1 = mean_ci(a, axis=1)
    assert m1.shape == (6,) and h1[2] == pytest.approx(mean_ci(a[2])[1], rel=1e-12)
    m, h = mean_ci([4.2])  # n = 1: no interval
    assert m == 4.2 and np.isnan(h)
    m, h = mean_ci(np.ones((1, 5)), axis=0)
    assert np.all(np.isnan(h)) and np.all(m == 1)
    assert mean_ci([2.0, 2.0, 2.0]) == (2.0, 0.0)
    with pytest.raises(ValueError, match="between 0 and 1"):
        mean_ci([1.0, 2.0], confidence=99)
    with pytest.raises(ValueError, match="at least one"):
        mean_ci(np.zeros((0, 3)))


def test_paper_values_are_the_papers_text():
    # Sec. IV-A: velocity error, remaining bonds, molecules (mean, 99 % half-width)
    assert PAPER_VALUES["water"] == {"velocity_error": (0.18, 0.02),
                                     "remaining_bonds": (0.07, 0.05),
                                     "molecules": (59.96, 0.09)}
    assert PAPER_VALUES["oxocarbon"]["molecules"] == (16.75, 1.15)
    assert PAPER_VALUES["polyamines"]["remaining_bonds"] == (2.20, 0.80)
    assert PAPER_VALUES["methane"]["remaining_bonds"] == (0.27, 0.36)


# ---- storage ------------------------------------------------------------------------------
def test_metrics_file_is_deterministic_and_exact(tmp_path):
    m = np.column_stack([np.arange(5.0), [0.7, 0.1 + 0.2, 1 / 3, np.pi, 0.25],
                         [22, 31, 7, 4, 0], [67, 51, 57, 58, 60]])
    store.write_metrics(tmp_path / "a.csv.gz", m)
    time.sleep(1.1)  # a gzip header with a timestamp would differ now
    store.write_metrics(tmp_path / "b.csv.gz", m)
    raw = (tmp_path / "a.csv.gz").read_bytes()
    assert raw == (tmp_path / "b.csv.gz").read_bytes()
    assert raw[4:8] == b"\0\0\0\0"  # gzip mtime field
    text = gzip.decompress(raw).decode()
    assert text.splitlines()[:2] == ["iteration,velocity_error,remaining_bonds,molecules",
                                     "0,0.7,22,67"]
    np.testing.assert_array_equal(store.read_metrics(tmp_path / "a.csv.gz"), m)


def test_execute_run_writes_a_complete_run(tmp_path):
    d = store.run_dir(tmp_path, "water", 4)
    s = execute_run("water", "water", 5, 30, d)
    assert sorted(p.name for p in d.iterdir()) == sorted([*RUN_FILES, store.TIMING_FILE])
    rec = store.read_final(d)
    assert rec["seed"] == 5 and rec["steps"] == 30 and rec["run"] == 4
    assert rec["config"] == store.config_to_dict(load_config("water"))
    assert "wall_time" not in json.dumps(rec)  # timing lives in timing.json only
    ref = run_swarm(load_config("water"), 5, 30)
    np.testing.assert_array_equal(store.read_metrics(d / store.METRICS_FILE), ref.metrics)
    assert rec["final"] == ref.final and rec["census"] == ref.census
    st = store.read_state(d)
    np.testing.assert_array_equal(st["positions"], ref.state.positions)
    np.testing.assert_array_equal(st["bonds"], ref.state.bonds)
    assert s["final"] == rec["final"] and s["wall_time"] > 0
    # a second writer of the same run (an orphaned worker) keeps the stored run, leaves no tmp
    before = (d / store.FINAL_FILE).read_bytes()
    execute_run("water", "water", 5, 30, d)
    assert (d / store.FINAL_FILE).read_bytes() == before and not no_tmp_left(tmp_path)


def test_stale_tmp_dirs_are_removed_live_ones_kept(tmp_path):
    exp = tmp_path / "water"
    stale = exp / f".run_002.tmp-{dead_pid()}"
    live = exp / f".run_003.tmp-{os.getpid()}"
    for p in (stale, live):
        p.mkdir(parents=True)
        (p / "metrics.csv.gz").write_bytes(b"partial")
    assert store.clean_stale_tmp(tmp_path) == [stale]
    assert not stale.exists() and live.exists()
    assert store.list_runs(tmp_path, "water") == []  # a tmp dir is never a run


def test_experiments_accept_yaml_paths_and_reject_duplicates(tmp_path):
    path = tmp_path / "mywater.yaml"
    load_config("water").to_yaml(path)
    (e,) = resolve_experiments([str(path)])
    assert e.name == "mywater" and e.config == store.config_to_dict(load_config("water"))
    load_config("water").to_yaml(tmp_path / "water.yaml")
    with pytest.raises(ReproduceError, match="unique"):
        resolve_experiments(["water", str(tmp_path / "water.yaml")])


def test_mismatching_stored_run_is_refused_before_running(tmp_path):
    execute_run("water", "water", 1, 20, store.run_dir(tmp_path, "water", 0))

    def must_not_run(*args, **kwargs):
        raise AssertionError("a run started although the request conflicts")

    with pytest.raises(ReproduceError, match=r"--overwrite") as err:
        run_sweep(["water"], runs=2, steps=25, seed=1, out=tmp_path, workers=1,
                  run_fn=must_not_run)
    assert "steps 20 (requested 25)" in str(err.value)
    with pytest.raises(ReproduceError, match=r"seed 1 \(requested 7\)"):
        run_sweep(["water"], runs=1, steps=20, seed=7, out=tmp_path, run_fn=must_not_run)
    # the matching run is skipped without calling the simulator
    res = run_sweep(["water"], runs=1, steps=20, seed=1, out=tmp_path, run_fn=must_not_run)
    assert len(res.skipped) == 1 and res.executed == []


def test_failed_runs_are_reported_and_leave_nothing_half_written(tmp_path):
    # divmod is picklable for the spawned worker and raises TypeError when called as run_fn
    with pytest.raises(RunsFailedError, match="2 of 2 runs failed"):
        run_sweep(["water"], runs=2, steps=10, out=tmp_path, workers=1, run_fn=divmod,
                  log=lambda msg: None)
    assert store.list_runs(tmp_path, "water") == [] and no_tmp_left(tmp_path) == []
    assert store.read_manifest(tmp_path)["status"] == "failed"


def test_ray_backend_without_ray_gives_install_hint(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ReproduceError, match=r"pip install 'swarm_chem_env\[ray\]'"):
        run_sweep(["water"], runs=1, steps=10, out=tmp_path, backend="ray")


# ---- sweeps through the command line ------------------------------------------------------------
def test_interrupted_sweep_resumes_to_identical_files(reference, tmp_path):
    out = tmp_path / "sweep"
    args = ["reproduce", "water", "--runs", "3", "--steps", "200", "--workers", "1",
            "--out", str(out), "--no-figures"]
    proc = subprocess.Popen(_cmd(*args), cwd=ROOT, env=_env(), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 180
        while not store.run_dir(out, "water", 0).is_dir():
            assert proc.poll() is None, "the sweep ended before its first run was stored"
            assert time.monotonic() < deadline, "no run stored within 180 s"
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)  # parent and workers, like a crash
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done_at_kill = [r for r, _ in store.list_runs(out, "water")]
    assert 0 in done_at_kill and len(done_at_kill) < 3, done_at_kill
    stale = out / "water" / f".run_002.tmp-{dead_pid()}"  # what a crash mid-write leaves
    stale.mkdir(exist_ok=True)

    p = sweep(out)
    assert "skipping" in p.stderr
    assert [r for r, _ in store.list_runs(out, "water")] == [0, 1, 2]
    assert_same_runs(reference, out)
    assert no_tmp_left(out) == []
    manifest = store.read_manifest(out)
    assert manifest["status"] == "complete" and len(manifest["invocations"]) == 2
    assert manifest["invocations"][-1]["runs_skipped"] == len(done_at_kill)


def test_two_workers_give_identical_runs(reference, tmp_path):
    sweep(tmp_path / "w2", workers=2)
    assert_same_runs(reference, tmp_path / "w2")


@pytest.mark.heavy
def test_ray_backend_gives_identical_runs(reference, tmp_path, ray_executor):
    out = tmp_path / "ray"
    sweep(out, "--backend", "ray", runs=2, workers=2)
    assert_same_runs(reference, out, runs=range(2))
    assert store.read_manifest(out)["backend"] == "ray"


def test_seed_rule_run_r_is_run_swarm_with_seed_s_plus_r(reference):
    for r in (0, 2):
        ref = run_swarm(load_config("water"), 1 + r, 200)
        d = store.run_dir(reference, "water", r)
        np.testing.assert_array_equal(store.read_metrics(d / store.METRICS_FILE), ref.metrics)
        assert store.read_final(d)["seed"] == 1 + r


def test_simulate_cli_reruns_one_run_of_the_sweep(reference):
    # run r of a sweep with --seed S is `swarm-chem simulate EXP --seed S+r --steps T`
    out = json.loads(cli("simulate", "water", "--seed", "2", "--steps", "200").stdout)
    rec = store.read_final(store.run_dir(reference, "water", 1))
    assert out["seed"] == rec["seed"] == 2 and out["steps"] == rec["steps"] == 200
    for k in ("velocity_error", "remaining_bonds", "molecules"):
        assert out[k] == rec["final"][k], k
    assert out["census"] == rec["census"]


def test_video_resimulates_a_run(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    from swarm_chem_env.reproduce.report import write_run_video

    path = write_run_video("water", 1, 40, tmp_path / "v.gif", frames=4, size=(200, 200))
    frames = iio.imread(path, index=None)
    assert frames.shape == (5, 200, 200, 3)  # initial state + every 10th step
    assert frames[0].std() > 0 and not np.array_equal(frames[0], frames[-1])


def test_conflicting_request_is_refused_and_overwrite_reruns(reference, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(reference, out)
    p = cli("reproduce", "water", "--runs", "3", "--steps", "150", "--workers", "1",
            "--out", str(out), "--no-figures", check=False)
    assert p.returncode == 2
    assert "--overwrite" in p.stderr and "new --out" in p.stderr
    assert_same_runs(reference, out)  # nothing was touched
    sweep(out, "--overwrite", steps=150, runs=2, workers=2)
    assert [store.read_final(d)["steps"] for _, d in store.list_runs(out, "water")] == [150, 150]


def test_summarize_rebuilds_table_from_stored_runs(reference, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(reference, out)
    for name in ("summary.csv", "summary.md"):
        (out / name).unlink(missing_ok=True)
    timing = (store.run_dir(out, "water", 1) / store.TIMING_FILE).read_bytes()
    p = cli("summarize", str(out), "--no-figures")
    assert "water" in p.stdout and "59.96 ± 0.09" in p.stdout
    assert (store.run_dir(out, "water", 1) / store.TIMING_FILE).read_bytes() == timing
    with open(out / "summary.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    last = np.array([store.read_metrics(d / store.METRICS_FILE)[-1]
                     for _, d in store.list_runs(out, "water")])
    assert row["experiment"] == "water" and int(row["n_runs"]) == 3 and int(row["steps"]) == 200
    for k, name in enumerate(("velocity_error", "remaining_bonds", "molecules"), start=1):
        mean, hw = mean_ci(last[:, k])
        assert float(row[f"{name}_mean"]) == mean and float(row[f"{name}_ci"]) == hw
        assert float(row[f"paper_{name}_mean"]) == PAPER_VALUES["water"][name][0]
    md = (out / "summary.md").read_text()
    assert "| water | 3 | 200 |" in md and "0.07 ± 0.05" in md
    bad = cli("summarize", str(tmp_path / "nothing"), check=False)
    assert bad.returncode == 2 and "error:" in bad.stderr


@pytest.mark.heavy
def test_end_to_end_sweep_writes_table_and_figures(tmp_path):
    out = tmp_path / "e2e"
    p = cli("reproduce", "water", "oxocarbon", "--runs", "3", "--steps", "300",
            "--workers", "2", "--out", str(out))
    assert "oxocarbon" in p.stdout and "16.75 ± 1.15" in p.stdout
    for name in ("summary.csv", "summary.md", "fig_metrics.png", "fig_snapshots.png",
                 "manifest.json"):
        assert (out / name).is_file(), name
    for name in ("fig_metrics.png", "fig_snapshots.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 20_000, name
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["experiment"] for r in rows] == ["water", "oxocarbon"]
    assert all(int(r["n_runs"]) == 3 and int(r["steps"]) == 300 for r in rows)
    m = store.read_manifest(out)
    assert m["experiment_order"] == ["water", "oxocarbon"]
    assert m["experiments"]["oxocarbon"]["seeds"] == [1, 2, 3]
    assert m["experiments"]["water"]["config"] == store.config_to_dict(load_config("water"))
    assert m["workers"] == 2 and m["backend"] == "local" and m["status"] == "complete"
    assert m["wall_time_s"] > 0 and m["version"]
    assert no_tmp_left(out) == []
