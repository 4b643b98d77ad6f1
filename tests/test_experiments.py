"""The evaluation module: intervals against hand computations, the seed ranges, job caches
(a hit after the checkout moves, a stale one refused), tables, curves and the worker map."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from swarm_chem_env import experiments as ex
from swarm_chem_env.experiments import seeds as sd
from swarm_chem_env.experiments.intervals import bootstrap_distribution


def test_t_interval_by_hand():
    # mean 2.5, s = sqrt(5/3) = 1.290994, t(0.975, 3) = 3.182446: h = 3.182446 * 1.290994 / 2
    iv = ex.t_interval([1.0, 2.0, 3.0, 4.0], 0.95)
    assert iv.point == 2.5
    assert iv.half_width == pytest.approx(3.182446 * 1.290994 / 2, rel=1e-6)
    assert (iv.low, iv.high) == pytest.approx((2.5 - 2.054260, 2.5 + 2.054260), abs=1e-5)


def test_clopper_pearson_by_hand():
    # k = 0: [0, 1 - (α/2)^(1/n)]; k = n: [(α/2)^(1/n), 1]
    iv = ex.clopper_pearson(0, 10, 0.95)
    assert (iv.point, iv.low) == (0.0, 0.0)
    assert iv.high == pytest.approx(1 - 0.025 ** 0.1, rel=1e-9)  # 0.308497
    iv = ex.clopper_pearson(10, 10, 0.95)
    assert iv.low == pytest.approx(0.025 ** 0.1, rel=1e-9) and iv.high == 1.0
    # k = 1, n = 2: lower solves 1 - (1-p)^2 = 0.025, upper solves p^2 = 0.975
    iv = ex.clopper_pearson(1, 2, 0.95)
    assert iv.low == pytest.approx(1 - math.sqrt(0.975), rel=1e-9)
    assert iv.high == pytest.approx(math.sqrt(0.975), rel=1e-9)


def test_iqm_by_hand():
    assert ex.iqm([8, 1, 7, 2, 6, 3, 5, 4]) == 4.5  # cut 2 each end: mean of 3, 4, 5, 6
    assert ex.iqm([[0, 100], [10, 100]]) == 55.0  # cut 1 each end of 0, 10, 100, 100
    assert ex.iqm([3.0]) == 3.0


def test_stratified_bootstrap_by_hand():
    # rows [0, 1] and [1, 0]: resampling whole rows always gives IQM 0.5; the stratified
    # bootstrap draws each column's rows apart: the four values are independent fair coins,
    # IQM 0 with probability 5/16, 0.5 with 6/16, 1 with 5/16 -> the 95 % interval is [0, 1]
    iv = ex.bootstrap_iqm([[0.0, 1.0], [1.0, 0.0]], reps=2000, seed=3)
    assert (iv.point, iv.low, iv.high) == (0.5, 0.0, 1.0)
    stats = list(bootstrap_distribution([[0.0, 1.0], [1.0, 0.0]], reps=4000, seed=3))
    share = {v: stats.count(v) / len(stats) for v in (0.0, 0.5, 1.0)}
    assert share[0.0] == pytest.approx(5 / 16, abs=0.03)
    assert share[0.5] == pytest.approx(6 / 16, abs=0.03)
    assert share[1.0] == pytest.approx(5 / 16, abs=0.03)
    # the vectorised IQM of the resamples is the IQM of each resample, and another statistic
    # gets the same resamples
    a = np.random.default_rng(1).random((4, 3))
    fast = bootstrap_distribution(a, ex.iqm, reps=50, seed=2)
    slow = bootstrap_distribution(a, lambda x: ex.iqm(np.asarray(x)), reps=50, seed=2)
    assert np.allclose(fast, slow, rtol=0, atol=1e-12)
    # a constant column never moves; only the first one's draws do: IQM 50 or 55
    iv = ex.bootstrap_iqm([[0.0, 100.0], [10.0, 100.0]], reps=400)
    assert (iv.point, iv.low, iv.high) == (55.0, 50.0, 55.0)
    # 1-D: one stratum, a plain bootstrap over runs (mean of two: 0, 5 or 10)
    iv = ex.bootstrap_iqm([0.0, 10.0], reps=400)
    assert (iv.point, iv.low, iv.high) == (5.0, 0.0, 10.0)
    # reproducible for a seed
    a = np.random.default_rng(0).random((5, 7))
    assert ex.bootstrap_iqm(a, seed=1) == ex.bootstrap_iqm(a, seed=1)


@pytest.mark.parametrize("call, match", [
    (lambda: ex.clopper_pearson(3, 2), "0 <= k <= n"),
    (lambda: ex.clopper_pearson(1, 2, 1.5), "strictly between 0 and 1"),
    (lambda: ex.iqm([]), "expected finite scores"),
    (lambda: ex.bootstrap_iqm([[np.nan]]), "expected finite scores"),
    (lambda: ex.t_interval([[1, 2]]), "1-D sample"),
])
def test_interval_errors(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_seed_ranges():
    assert sd.EVAL_SEED0 == 10_000 and sd.FINETUNE_SEED0 == 500_000  # the committed results'
    assert ex.eval_seeds(3) == [10_000, 10_001, 10_002]
    assert ex.MARL_EVAL.seeds(2, offset=5) == [2_000_000_005, 2_000_000_006]
    assert ex.MARL_EVAL.stop <= 2 ** 31
    for a in sd.RESERVED:
        for b in sd.RESERVED:
            assert a is b or a.stop <= b.start or b.stop <= a.start
    # every learner seed below 1999 trains below MARL_EVAL (10^6 (seed + 1) + k, k < 10^6)
    ex.check_disjoint([sd.TRAIN_SEED_BASE * (s + 1) + k for s in (0, 1998) for k in (0, 999_999)])
    with pytest.raises(ex.SeedOverlapError, match="MARL_EVAL"):
        ex.check_disjoint([1, 2_000_000_001])
    with pytest.raises(ValueError, match="at most"):
        sd.DESIGN_EVAL.seeds(10 ** 6)


def _job(checkout, n):
    out = checkout / "docs" / "results" / "x"
    return {"n": n, "dir": ex.portable(out / "run", root=checkout)}, out


def test_cache_hit_after_moving_the_checkout(tmp_path):
    calls = []

    def fn(job):
        calls.append(job)
        return {"value": job["n"] * 2}

    a = tmp_path / "a"
    job, out = _job(a, 3)
    assert job["dir"] == "docs/results/x/run"  # repo-relative, POSIX
    first = ex.cached(out / "job.json", job, fn)
    assert first == {"job": job, "value": 6} and len(calls) == 1
    assert str(tmp_path) not in (out / "job.json").read_text()
    b = tmp_path / "moved" / "b"
    shutil.copytree(a, b)
    job_b, out_b = _job(b, 3)
    assert job_b == job
    assert ex.cached(out_b / "job.json", job_b, fn) == first
    assert len(calls) == 1  # read back, not run again
    assert ex.resolve(job_b["dir"], root=b) == out_b / "run"


def test_cache_refuses_a_stale_job(tmp_path):
    job, out = _job(tmp_path, 3)
    ex.cached(out / "job.json", job, lambda j: {"value": 1})
    before = (out / "job.json").read_text()
    with pytest.raises(ex.StaleCacheError, match=r"differs in \['n'\].*fix: run into another"):
        ex.cached(out / "job.json", {**job, "n": 4}, lambda j: {"value": 2})
    assert (out / "job.json").read_text() == before  # left as it was
    (out / "bad.json").write_text("{")
    with pytest.raises(ex.StaleCacheError, match="unreadable JSON"):
        ex.read_cached(out / "bad.json", job)


def test_portable_paths(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert ex.portable("sub/dir", root=tmp_path) == "sub/dir"
    assert ex.portable(tmp_path / "sub", root=tmp_path / "other") == str(tmp_path / "sub")
    assert ex.portable(ex.REPO / "docs" / "results") == "docs/results"
    assert ex.resolve("docs/results") == ex.REPO / "docs" / "results"


def test_tables(tmp_path):
    rows = [{"target": "H2O", "graded": 0.81234, "n": 12000, "note": "a|b"},
            {"target": "CH4", "graded": 0.5, "n": 3, "note": None}]
    cols = ["target", ex.Column("graded", "graded (mean)", ".2f"), "n", "note"]
    md = ex.markdown_table(rows, cols)
    assert md.splitlines() == ["| target | graded (mean) | n | note |", "|---|---|---|---|",
                               "| H2O | 0.81 | 12,000 | a\\|b |", "| CH4 | 0.50 | 3 | - |"]
    csv_path, md_path = ex.write_table(tmp_path / "t", rows, cols, caption="Cap.",
                                       notes=["one"])
    assert csv_path.read_text().splitlines()[:2] == ["target,graded,n,note",
                                                     "H2O,0.81234,12000,a|b"]
    assert md_path.read_text() == "Cap.\n\n" + md + "\n\n- one\n"
    assert ex.fmt_ci(0.5, 0.01234) == "0.500 ± 0.012"
    assert ex.fmt_range(0.5, 0.25, 1.0, 2) == "0.50 [0.25, 1.00]"
    with pytest.raises(ValueError, match="at least one row"):
        ex.write_csv(tmp_path / "e.csv", [])


def test_curves(tmp_path):
    runs = [[(0, 0.0), (10, 1.0)], [(5, 0.5)]]
    ys = ex.on_grid(runs, [0, 5, 10])
    assert ys.tolist() == [[0.0, 0.0, 1.0], [0.0, 0.5, 0.5]]
    assert ex.on_grid(runs, [5], step=False).tolist() == [[0.5], [0.5]]
    c, lo, hi = ex.summary(ys, "mean", "minmax")
    assert c.tolist() == [0.0, 0.25, 0.75] and lo.tolist() == [0, 0, 0.5]
    c, lo, hi = ex.summary([[1.0], [2.0], [3.0], [4.0]], "iqm", "ci")
    assert c[0] == 2.5 and hi[0] - c[0] == pytest.approx(2.054260, abs=1e-5)
    c, lo, hi = ex.summary([[0.0], [10.0]], "mean", "bootstrap")
    assert (lo[0], hi[0]) == (0.0, 10.0)
    path = ex.curve_figure({"H2O": {"A": runs, "B": runs[:1]}}, tmp_path / "c.png",
                           [0, 5, 10], stat="iqm", band="bootstrap",
                           refs={"baseline": 0.4}, ylim=(0, 1))
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError, match="band in"):
        ex.summary(ys, "mean", "sd")


def test_map_jobs():
    assert ex.map_jobs(abs, [-1, 2, -3]) == [1, 2, 3]
    assert ex.map_jobs(math.factorial, [3, 4, 5], workers=2) == [6, 24, 120]
    with pytest.raises(ValueError, match="integer number of workers"):
        ex.map_jobs(abs, [1], workers=1.5)


def test_physics_does_not_import_experiments():
    import subprocess
    import sys

    code = ("import sys, swarm_chem_env.simulator, swarm_chem_env.physics;"
            "print(any(m.startswith('swarm_chem_env.experiments') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert json.loads(out.strip().lower()) is False
