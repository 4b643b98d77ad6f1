"""Adding a metric is a one-place change: one ``register_metric`` call, and the new column shows
up, with the right values, in every consumer of the metrics table — the simulator's per-iteration
array and final record, ``StepMetrics``, the CLI's CSV and JSON, a sweep's stored runs (inline and
through the process pool), the report's table, CSV and figure, and the env's infos. Plus the
table's own checks (duplicate names, bad dtype/fmt, built-ins cannot be removed)."""

from __future__ import annotations

import csv
import gzip
import json

import numpy as np
import pytest

import swarm_chem_env
from swarm_chem_env import Simulator, load_config
from swarm_chem_env.cli import main as cli_main
from swarm_chem_env.metrics import METRICS, MetricColumn, register_metric, unregister_metric
from swarm_chem_env.reproduce import store
from swarm_chem_env.reproduce.report import (
    format_table,
    report_columns,
    summarize,
    summary_rows,
)
from swarm_chem_env.reproduce.runner import execute_run, run_sweep
from swarm_chem_env.reproduce.stats import mean_ci
from swarm_chem_env.reproduce.store import ReproduceError

SMALL = load_config("water").with_counts(hydrogen=8, oxygen=4).replace(half_width=1.5)
NAME = "saturated_fraction"
BUILT_IN = ("iteration", "velocity_error", "remaining_bonds", "molecules")
BRIDGE = ("connected", "chain_length")  # built in, only for swarms with two anchors


def names() -> tuple[str, ...]:
    """The columns of a water swarm now (the bridge columns do not apply to it)."""
    return tuple(c.name for c in METRICS.for_config(SMALL))


def saturated_fraction(sim) -> float:
    """Module level, so a spawned sweep worker can unpickle it."""
    return float(sim.state.bounded.mean())


@pytest.fixture
def extra_metric():
    col = register_metric(NAME, saturated_fraction, dtype="float", fmt=".3f",
                          label="saturated fraction", doc="fraction of saturated robots")
    try:
        yield col
    finally:
        unregister_metric(NAME)
    assert names() == BUILT_IN and METRICS.names == (*BUILT_IN, *BRIDGE)


def run_with_trace(config, seed, steps):
    """A run plus the metric computed independently after every step."""
    sim = Simulator(config, seed)
    trace, dicts = [], []

    def cb(s, m):
        trace.append(float(s.state.bounded.mean()))
        dicts.append(m.as_dict())

    res = sim.run(steps, callback=cb)
    return res, np.array(trace), dicts


# ---- the simulator ----------------------------------------------------------------------------
def test_registered_metric_in_run_result_and_step_metrics(extra_metric):
    assert names() == (*BUILT_IN, NAME) and METRICS.extra == (extra_metric,)
    assert METRICS.names == (*BUILT_IN, *BRIDGE, NAME)
    assert [c.name for c in METRICS.paper] == list(BUILT_IN[1:])
    res, trace, dicts = run_with_trace(SMALL, 3, 25)
    assert res.columns == names() and res.metrics.shape == (25, 5)
    np.testing.assert_array_equal(res.metrics[:, 4], trace)
    assert 0 < trace[-1] <= 1 and len(set(trace)) > 1  # it moves: a real per-step value
    assert res.final[NAME] == trace[-1] and isinstance(res.final[NAME], float)
    assert list(res.final) == list(names())
    for t, d in enumerate(dicts):
        assert list(d) == list(names()) and d[NAME] == trace[t]
        assert METRICS.row_dict(res.metrics[t], res.columns) == d
    # the built-in columns are the ones a run without the metric gives
    unregister_metric(NAME)
    try:
        plain = Simulator(SMALL, 3).run(25)
    finally:
        METRICS.register(extra_metric)
    np.testing.assert_array_equal(plain.metrics, res.metrics[:, :4])
    assert plain.columns == BUILT_IN


# ---- the CLI -------------------------------------------------------------------------------
def test_registered_metric_in_cli_csv_and_json(extra_metric, tmp_path, capsys):
    cfg = tmp_path / "small.yaml"
    SMALL.to_yaml(cfg)
    out = tmp_path / "m.csv"
    rc = cli_main(["simulate", str(cfg), "--steps", "20", "--seed", "4", "--csv", str(out),
                   "--no-progress"])
    assert rc == 0
    rec = json.loads(capsys.readouterr().out)
    ref, trace, _ = run_with_trace(load_config(cfg), 4, 20)
    assert list(rec) == ["preset", "steps", "seed", "molecules", "remaining_bonds",
                         "velocity_error", NAME, "census"]
    assert rec[NAME] == trace[-1] and rec["steps"] == 20
    assert {k: rec[k] for k in BUILT_IN[1:]} == {k: ref.final[k] for k in BUILT_IN[1:]}
    assert rec["census"] == ref.census
    lines = out.read_text().splitlines()
    assert lines[0] == ",".join(names())
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table, ref.metrics)  # %.17g round-trips exactly
    assert lines[1].split(",")[0] == "0" and lines[1].split(",")[2].isdigit()  # ints as ints


# ---- a sweep, its store and its report ---------------------------------------------------------
def _stored_column(d, name):
    cols, m = store.read_metrics_table(d / store.METRICS_FILE)
    return m[:, cols.index(name)]


def test_registered_metric_in_sweep_store_and_report(extra_metric, tmp_path):
    out = tmp_path / "sweep"
    res = run_sweep([("small", SMALL)], runs=2, steps=30, seed=5, out=out, workers=0,
                    progress=False, log=lambda msg: None)
    assert len(res.executed) == 2 and not res.failed
    finals = []
    for r in range(2):
        d = store.run_dir(out, "small", r)
        with gzip.open(d / store.METRICS_FILE, "rt") as fh:
            assert fh.readline().strip() == ",".join(names())
        ref, trace, _ = run_with_trace(SMALL, 5 + r, 30)
        np.testing.assert_array_equal(store.read_metrics(d / store.METRICS_FILE), ref.metrics)
        np.testing.assert_array_equal(_stored_column(d, NAME), trace)
        rec = store.read_final(d)
        assert rec["final"] == ref.final and rec["final"][NAME] == trace[-1]
        finals.append(trace[-1])
    exp = store.load_experiment(out, "small")
    assert exp.columns == names()
    np.testing.assert_array_equal(exp.metric(NAME)[:, -1], finals)
    with pytest.raises(KeyError, match="no stored metric 'nope'"):
        exp.metric("nope")
    assert [c.name for c in report_columns([exp])] == [*BUILT_IN[1:], NAME]

    rep = summarize(out, figures=True, log=lambda msg: None)
    header = rep.table.splitlines()[0].split()
    assert header[-2:] == ["saturated", "fraction"]  # label from the declaration, no paper col
    mean, hw = mean_ci(np.array(finals))
    assert f"{mean:.3f} ± {hw:.3f}" in rep.table.splitlines()[2]  # fmt from the declaration
    assert "saturated fraction: fraction of saturated robots" in rep.table
    with open(out / "summary.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert float(row[f"{NAME}_mean"]) == mean and float(row[f"{NAME}_ci"]) == hw
    assert f"paper_{NAME}_mean" not in row and row["paper_molecules_mean"] == ""
    assert "saturated fraction" in (out / "summary.md").read_text()
    assert (out / "fig_metrics.png").stat().st_size > 10_000

    # the same runs, recomputed by a spawned worker: it registers the parent's metric too
    out1 = tmp_path / "pool"
    run_sweep([("small", SMALL)], runs=1, steps=30, seed=5, out=out1, workers=1,
              progress=False, log=lambda msg: None)
    for name in (store.METRICS_FILE, store.FINAL_FILE):
        assert (store.run_dir(out1, "small", 0) / name).read_bytes() == \
               (store.run_dir(out, "small", 0) / name).read_bytes()


def test_unpicklable_metric_is_refused_for_the_pool_and_runs_inline(tmp_path):
    register_metric("lam", lambda sim: 1.0)
    try:
        with pytest.raises(ReproduceError, match=r"metric 'lam'.*not picklable.*workers=0"):
            run_sweep([("small", SMALL)], runs=1, steps=5, out=tmp_path / "a", workers=1,
                      progress=False, log=lambda msg: None)
        run_sweep([("small", SMALL)], runs=1, steps=5, out=tmp_path / "b", workers=0,
                  progress=False, log=lambda msg: None)
        assert store.read_final(store.run_dir(tmp_path / "b", "small", 0))["final"]["lam"] == 1.0
    finally:
        unregister_metric("lam")


def test_stored_columns_must_agree_and_resume_checks_them(tmp_path):
    out = tmp_path / "mixed"
    execute_run("small", SMALL, 1, 10, store.run_dir(out, "small", 0))  # the four columns

    def must_not_run(*args, **kwargs):
        raise AssertionError("a run started although the request conflicts")

    register_metric(NAME, saturated_fraction)
    try:
        execute_run("small", SMALL, 2, 10, store.run_dir(out, "small", 1))  # five columns
        with pytest.raises(ReproduceError, match=r"register_metric"):
            run_sweep([("small", SMALL)], runs=1, steps=10, seed=1, out=out, workers=0,
                      run_fn=must_not_run, progress=False, log=lambda msg: None)
    finally:
        unregister_metric(NAME)
    with pytest.raises(ReproduceError, match=r"different metric columns"):
        store.load_experiment(out, "small")
    four = store.load_experiment(out, "small", runs=[0])
    assert four.columns == BUILT_IN
    # a column stored by a process that had registered it, summarised where it is not
    five = store.load_experiment(out, "small", runs=[1])
    (col,) = report_columns([five])[3:]
    assert col.name == NAME and col.label == "saturated fraction" and col.fmt == ".3f"
    assert "saturated fraction" in format_table(summary_rows([five]))
    # a header that is not a metrics header
    bad = store.run_dir(tmp_path / "bad", "small", 0)
    bad.mkdir(parents=True)
    with gzip.open(bad / store.METRICS_FILE, "wt") as fh:
        fh.write("step,x\n0,1\n")
    with pytest.raises(ReproduceError, match=r"does not start with 'iteration'"):
        store.read_metrics(bad / store.METRICS_FILE)
    with pytest.raises(ValueError, match=r"expected shape \(steps, 4\)"):
        store.write_metrics(bad / "m.csv.gz", np.zeros((2, 3)))


# ---- the env -------------------------------------------------------------------------------
def test_registered_metric_in_env_infos(extra_metric):
    env = swarm_chem_env.parallel_env(SMALL, k_neighbours=4, max_cycles=10)
    _, infos = env.reset(seed=2)
    info = infos[env.agents[0]]
    assert list(info) == list(names())
    assert info[NAME] == env.sim.state.bounded.mean() and isinstance(info[NAME], np.float64)
    actions = {a: np.zeros(2, np.float32) for a in env.agents}
    _, _, _, _, infos = env.step(actions)
    info = infos[env.agents[0]]
    assert info[NAME] == env.sim.state.bounded.mean()
    assert isinstance(info[NAME], np.float64) and isinstance(info["molecules"], np.int64)
    env.close()


# ---- the table's own checks -------------------------------------------------------------------
def test_register_checks_and_builtins_stay():
    with pytest.raises(ValueError, match="'molecules' is already registered"):
        register_metric("molecules", saturated_fraction)
    with pytest.raises(ValueError, match="dtype expected 'int' or 'float', found 'bool'"):
        register_metric("flag", saturated_fraction, dtype="bool")
    with pytest.raises(ValueError, match="fmt 'q' is not a format spec"):
        register_metric("frac", saturated_fraction, fmt="q")
    with pytest.raises(ValueError, match="fmt 's' is not a format spec for a float"):
        register_metric("frac", saturated_fraction, fmt="s")
    with pytest.raises(ValueError, match="expected an identifier"):
        register_metric("not a name", saturated_fraction)
    with pytest.raises(ValueError, match="compute expected a callable"):
        METRICS.register(MetricColumn("x", "float", ".3f", "x", "", compute=3))
    for name in BUILT_IN:
        with pytest.raises(ValueError, match=f"{name!r} is built in"):
            unregister_metric(name)
    with pytest.raises(KeyError, match="no metric 'nope'"):
        unregister_metric("nope")
    register_metric(NAME, saturated_fraction)
    try:
        with pytest.raises(ValueError, match="already registered"):
            register_metric(NAME, saturated_fraction)
    finally:
        unregister_metric(NAME)
    assert names() == BUILT_IN


def test_one_metrics_csv_writer_round_trips_and_writes_integers_as_integers():
    import numpy as np

    from swarm_chem_env.metrics import metrics_csv

    rows = np.array([[0, 0.1, 3, 2], [1, 1 / 3, 0, 4], [2, float("nan"), 1, 5]])
    text = metrics_csv(rows, ("iteration", "velocity_error", "remaining_bonds", "molecules"))
    lines = text.splitlines()
    assert lines[0] == "iteration,velocity_error,remaining_bonds,molecules"
    assert lines[1] == "0,0.1,3,2" and lines[3].startswith("2,nan,1,5")
    back = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    assert np.array_equal(back, rows, equal_nan=True)  # every float64 reads back exactly
    with pytest.raises(ValueError, match=r"expected shape \(steps, 3\)"):
        metrics_csv(rows, ("iteration", "a", "b"))


def test_shared_columns_get_one_fresh_cache_per_iteration():
    """Columns registered ``shared=True`` see the same dict within an iteration (so one computes
    a quantity the other reuses) and a new one at the next iteration."""
    seen: list[tuple[str, int, int]] = []

    def first(sim, cache):
        assert "n" not in cache  # fresh each iteration
        cache["n"] = int(sim.state.step)
        seen.append(("first", id(cache), cache["n"]))
        return cache["n"]

    def second(sim, cache):
        seen.append(("second", id(cache), cache["n"]))
        return cache["n"] + 0.5

    register_metric("shared_a", first, dtype="int", fmt="d", shared=True)
    register_metric("shared_b", second, dtype="float", fmt=".1f", shared=True)
    try:
        res = Simulator(SMALL, 3).run(4)
        cols = list(res.columns)
        a, b = res.metrics[:, cols.index("shared_a")], res.metrics[:, cols.index("shared_b")]
        np.testing.assert_array_equal(a, [1, 2, 3, 4])  # the state's step after each iteration
        np.testing.assert_array_equal(b, a + 0.5)
        assert [s[0] for s in seen] == ["first", "second"] * 4
        assert all(seen[2 * k][1] == seen[2 * k + 1][1] for k in range(4))
    finally:
        unregister_metric("shared_a")
        unregister_metric("shared_b")
    assert names() == BUILT_IN


def test_bridge_columns_share_the_anchor_path_without_touching_the_simulator():
    sim = Simulator(load_config("bridge"), 0)
    sim.run(20)
    assert not hasattr(sim, "metric_pass") and not hasattr(sim, "_anchor_path_memo")


def test_a_simulators_own_columns_need_no_registration(tmp_path):
    col = MetricColumn(NAME, "float", ".3f", "saturated fraction", "", compute=saturated_fraction)
    own = Simulator(SMALL, seed=3, metrics=[col])
    assert NAME not in METRICS and own.metric_columns[-1] is col
    res = own.run(20)
    assert res.columns == BUILT_IN + (NAME,) and res.final[NAME] == saturated_fraction(own)
    # a sweep hands its simulators the registered columns: a worker re-registers nothing
    run = execute_run("w", SMALL, 3, 20, tmp_path / "w" / "run_000", metrics=[col])
    assert run["final"][NAME] == res.final[NAME] and NAME not in METRICS
    assert Simulator(SMALL, seed=3, metrics=()).metric_columns == METRICS.for_config(SMALL)
    with pytest.raises(TypeError, match="expected MetricColumn values with a compute"):
        Simulator(SMALL, metrics=[METRICS["molecules"]])
    with pytest.raises(ValueError, match="'molecules' is taken"):
        Simulator(SMALL, metrics=[MetricColumn("molecules", "int", "d", "m", "",
                                               compute=saturated_fraction)])
