"""Bad input and bad output paths fail with one clear line, exit status 2, and before any work.

Every case runs the command line's ``main`` in the test process (:func:`conftest.run_script`,
what ``python -m swarm_chem_env.cli`` runs, without an interpreter start per case; the first
test runs the real console script and ``python -m`` in subprocesses) and checks: exit status
2, nothing on stdout (a finished ``simulate`` prints its metrics as JSON there, so an empty
stdout proves nothing was simulated), exactly one line on stderr, naming the path. The
output-path cases ask for the paper's 20000 iterations (or 100 x 20000 for ``reproduce``),
which would take minutes, so a pass also shows that the check came first.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import run_script

from swarm_chem_env import StateFileError, load_config, load_state, save_state
from swarm_chem_env._checks import check_int, int_arg
from swarm_chem_env._io import OutputPathError, check_writable_dir, check_writable_file
from swarm_chem_env.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["CI"] = "1"  # no progress bar
    return env


def cli(*args: str, cwd: Path = ROOT):
    return run_script("swarm_chem_env.cli", *args, module=True, cwd=cwd)


def assert_one_line_error(p, path, *words: str) -> str:
    """Exit 2, no stdout, stderr exactly one ``error: ...`` line naming ``path``."""
    lines = p.stderr.splitlines()
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert p.stdout == "", f"something ran: {p.stdout!r}"
    assert len(lines) == 1, p.stderr
    line = lines[0]
    assert line.startswith("error: ") and str(path) in line, line
    assert "Traceback" not in p.stderr
    for w in words:
        assert w in line, (w, line)
    return line


@pytest.mark.parametrize("cmd", [[str(BIN / "swarm-chem")],
                                 [sys.executable, "-m", "swarm_chem_env.cli"]],
                         ids=["console-script", "python-m"])
def test_the_real_command_line_fails_in_one_line(cmd, tmp_path):
    """The installed entry point and ``python -m`` themselves: a file where the output folder
    should be is one line, exit 2, before anything runs."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    p = subprocess.run([*cmd, "simulate", "water", "--csv", str(blocker / "m.csv")], cwd=ROOT,
                       env=_env(), capture_output=True, text=True, timeout=120)
    assert_one_line_error(p, blocker)


# ---- simulate --load-state: anything that is not a state file ------------------------------
@pytest.fixture(scope="module")
def good_state(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("state") / "good.npz"
    sim = Simulator(load_config("water"), 1)
    sim.run(3)
    sim.save(path)
    return path


def _text(p: Path) -> None:
    p.write_text("positions,velocities\n1,2\n")


def _empty(p: Path) -> None:
    p.write_bytes(b"")


def _plain_zip(p: Path) -> None:
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("readme.txt", "not a state")


def _foreign_npz(p: Path) -> None:
    with open(p, "wb") as fh:
        np.savez(fh, a=np.arange(3))


def _npy(p: Path) -> None:
    with open(p, "wb") as fh:
        np.save(fh, np.arange(3))


def _directory(p: Path) -> None:
    p.mkdir()


def _missing(p: Path) -> None:
    pass


def _truncated(p: Path, good: Path) -> None:
    data = good.read_bytes()
    p.write_bytes(data[: len(data) // 2])


def _field_missing(p: Path, good: Path) -> None:
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files if k != "anchor"}
    with open(p, "wb") as fh:
        np.savez(fh, **arrays)


def _wrong_shape(p: Path, good: Path) -> None:
    with np.load(good) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["species"] = arrays["species"][:5]
    with open(p, "wb") as fh:
        np.savez(fh, **arrays)


BAD_STATES = {
    "text": (_text, "not a .npz file"),
    "empty": (_empty, "is empty"),
    "plain_zip": (_plain_zip, "holds no swarm state"),
    "foreign_npz": (_foreign_npz, "holds no swarm state"),
    "npy": (_npy, "not a .npz file"),
    "directory": (_directory, "is a directory"),
    "missing": (_missing, "does not exist"),
    "truncated": (_truncated, "not a .npz file"),
    "field_missing": (_field_missing, "missing the fields anchor"),
    "wrong_shape": (_wrong_shape, "field species has shape (5,)"),
}


@pytest.mark.parametrize("case", sorted(BAD_STATES))
def test_bad_state_file_is_one_line(case, tmp_path, good_state):
    make, words = BAD_STATES[case]
    path = tmp_path / "broken.npz"
    if make in (_truncated, _field_missing, _wrong_shape):
        make(path, good_state)
    else:
        make(path)
    p = cli("simulate", "water", "--steps", "20000", "--load-state", path)
    assert_one_line_error(p, path, words)
    # the library raises the one exception type (a ValueError) for all of them
    with pytest.raises(StateFileError, match=words.replace("(", r"\(").replace(")", r"\)")):
        load_state(path)


def test_good_state_file_resumes(good_state):
    p = cli("simulate", "water", "--steps", "5", "--load-state", good_state)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["steps"] == 5
    assert p.stderr.strip() == "resuming at iteration 3, 2 to go"


# ---- simulate: output paths checked before simulating ------------------------------------
@pytest.fixture
def a_file(tmp_path) -> Path:
    f = tmp_path / "a_file"
    f.write_text("I am a file\n")
    return f


@pytest.mark.parametrize("option", ["--csv", "--save-state"])
def test_output_under_a_file_fails_before_simulating(option, a_file):
    target = a_file / "sub" / "out.dat"  # a parent that is a file: cannot be created
    p = cli("simulate", "water", "--steps", "20000", option, target)
    assert_one_line_error(p, target, option, f"{a_file} is a file, not a directory")


@pytest.mark.parametrize("option", ["--csv", "--save-state"])
def test_output_that_is_a_directory_fails_before_simulating(option, tmp_path):
    target = tmp_path / "a_dir"
    target.mkdir()
    p = cli("simulate", "water", "--steps", "20000", option, target)
    assert_one_line_error(p, target, option, "is a directory, expected a file")
    assert list(target.iterdir()) == []  # no probe or temporary file left behind


def test_output_parents_are_created_and_state_written_atomically(tmp_path):
    csv_path, state_path = tmp_path / "a" / "b" / "m.csv", tmp_path / "c" / "s.npz"
    p = cli("simulate", "water", "--steps", "4", "--csv", csv_path, "--save-state", state_path)
    assert p.returncode == 0, p.stderr
    assert csv_path.read_text().splitlines()[0] == (
        "iteration,velocity_error,remaining_bonds,molecules")
    st, cfg = load_state(state_path)
    assert st.step == 4 and cfg["name"] == "water"
    assert sorted(x.name for x in tmp_path.rglob("*") if x.is_file()) == ["m.csv", "s.npz"]


# ---- reproduce / summarize ------------------------------------------------------------------
def test_reproduce_out_under_a_file_fails_before_running(a_file):
    target = a_file / "sweep"
    p = cli("reproduce", "water", "--out", target)  # 100 runs x 20000 iterations if it ran
    assert_one_line_error(p, target, "--out", f"{a_file} is a file, not a directory")


def test_reproduce_out_that_is_a_file_fails_before_running(a_file):
    p = cli("reproduce", "water", "--out", a_file)
    assert_one_line_error(p, a_file, "--out", "is a file, expected a directory")
    assert a_file.read_text() == "I am a file\n"


def test_reproduce_figure_path_that_is_a_directory_fails_before_running(tmp_path):
    out = tmp_path / "sweep"
    (out / "fig_metrics.png").mkdir(parents=True)
    p = cli("reproduce", "water", "--out", out)
    assert_one_line_error(p, out / "fig_metrics.png", "is a directory, expected a file")
    assert sorted(x.name for x in out.iterdir()) == ["fig_metrics.png"]  # no run, no manifest


def _bad_run(out: Path) -> None:
    run = out / "water" / "run_000"
    run.mkdir(parents=True)
    (run / "final.json").write_text('{"seed": 1}\n')
    (run / "metrics.csv.gz").write_bytes(b"not gzip")


SUMMARIZE_CASES = {
    "missing": (lambda d: None, "found nothing there"),
    "a_file": (lambda d: d.write_text("x"), "found a file"),
    "empty_dir": (lambda d: d.mkdir(), "found none"),
    "unrelated_dir": (lambda d: (d / "photos" / "holiday").mkdir(parents=True), "found none"),
    "damaged_run": (_bad_run, "cannot be read"),
}


@pytest.mark.parametrize("case", sorted(SUMMARIZE_CASES))
def test_summarize_non_run_directory_is_one_line(case, tmp_path):
    make, words = SUMMARIZE_CASES[case]
    d = tmp_path / "dir"
    make(d)
    p = cli("summarize", d)
    assert_one_line_error(p, d, words)


# ---- the helpers ---------------------------------------------------------------------------
def test_check_int():
    assert check_int("n", 3) == 3 and type(check_int("n", np.int64(3))) is int
    assert check_int("n", 0, min=0) == 0 and check_int("n", 5, min=0, max=5) == 5
    with pytest.raises(ValueError) as err:
        check_int("runs", 0, min=1)
    assert str(err.value) == "runs: expected an integer >= 1, found 0"
    for bad in (True, np.bool_(True), 1.0, "3", None, np.float64(2)):
        with pytest.raises(ValueError, match=r"^n: expected an integer >= 0, found "):
            check_int("n", bad, min=0)
    with pytest.raises(ValueError, match=r"^k: expected an integer in \[1, 4\], found 9$"):
        check_int("k", 9, min=1, max=4)
    with pytest.raises(ValueError, match=r"^k: expected an integer <= 4, found 9$"):
        check_int("k", 9, max=4)
    with pytest.raises(ValueError, match=r"^k: expected an integer, found 'x'$"):
        check_int("k", "x")
    parse = int_arg(min=1)
    assert parse("12") == 12
    for text in ("0", "1.5", "many"):
        with pytest.raises(Exception, match=rf"expected an integer >= 1, found '{text}'"):
            parse(text)


def test_check_writable_helpers(tmp_path, a_file):
    f = check_writable_file(tmp_path / "x" / "y" / "f.csv", "--csv")
    assert f.parent.is_dir() and not f.exists()
    assert check_writable_dir(tmp_path / "d" / "e", "--out").is_dir()
    with pytest.raises(OutputPathError, match=r"^--out .*: is a file, expected a directory"):
        check_writable_dir(a_file, "--out")
    with pytest.raises(OutputPathError, match="is a file, not a directory"):
        check_writable_file(a_file / "f.csv", "--csv")
    assert issubclass(OutputPathError, ValueError) and issubclass(StateFileError, ValueError)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a_file", "d", "e", "x", "y"]


def test_save_state_is_atomic_and_deterministic(tmp_path, good_state):
    st, cfg = load_state(good_state)
    config = load_config("water")
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    save_state(st, a, config, extra={"radii": np.ones(4)})
    save_state(st, b, config, extra={"radii": np.ones(4)})
    assert a.read_bytes() == b.read_bytes()  # fixed zip dates
    assert not list(tmp_path.glob("*.tmp"))
    st2, cfg2 = load_state(a)
    assert st2.equals(st) and cfg2 == cfg
    with np.load(a) as z:
        np.testing.assert_array_equal(z["radii"], np.ones(4))
    with pytest.raises(ValueError, match="state's own"):
        save_state(st, a, extra={"positions": np.zeros(1)})
    with pytest.raises(IsADirectoryError):
        save_state(st, tmp_path)  # the CLI checks this first; the library leaves no .tmp
    assert not tmp_path.with_name(tmp_path.name + ".tmp").exists()
