"""Committed results hold no machine path: every path in them is relative to the checkout, so a
rerun from a clone in any folder reads the committed jobs back (see swarm_chem_env.experiments.
cache)."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "docs" / "results"
#: files whose bytes hold text (or pickled strings): an absolute path would show in them
SCANNED = {".json", ".jsonl", ".md", ".csv", ".txt", ".yaml", ".yml", ".pt", ".npz", ".pkl"}
#: a POSIX path from the file system's root, a home folder, or a Windows drive
ABSOLUTE = re.compile(rb"(?<![\w.~/-])/(?:home|work|tmp|root|Users|mnt|var|opt|srv|private"
                      rb"|scratch|data)/[\w.-]+|(?<![\w])[A-Za-z]:\\\\[\w.-]+")


def _committed() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-z", "docs/results"], cwd=REPO, check=True,
                             capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: every file there
        return [p for p in RESULTS.rglob("*") if p.is_file()]
    return [REPO / f.decode() for f in out.split(b"\0") if f]


def test_pattern_finds_machine_paths():
    for s in (b'{"dir": "/work/main/docs/results/x"}', b"/home/me/runs", b"C:\\\\Users\\\\me",
              b"out /tmp/x.json"):
        assert ABSOLUTE.search(s), s
    for s in (b'{"dir": "docs/results/x"}', b"10/20/30", b"H2O/CH4", b"https://x.org/home/a",
              b"a/work/b"):
        assert not ABSOLUTE.search(s), s


def test_no_committed_result_holds_an_absolute_path():
    files = [p for p in _committed() if p.suffix in SCANNED]
    if not files:
        pytest.skip("no committed results here")
    root = str(REPO).encode()
    bad = {}
    for p in files:
        b = p.read_bytes()
        hits = ABSOLUTE.findall(b) + ([root] if root in b else [])
        if hits:
            bad[str(p.relative_to(REPO))] = sorted({h.decode(errors="replace") for h in hits})[:3]
    assert not bad, (f"expected repo-relative paths in committed results, found absolute ones "
                     f"in {len(bad)} files: {dict(list(bad.items())[:5])}; fix: store paths "
                     "with swarm_chem_env.experiments.portable")


def test_committed_jobs_name_their_own_folders():
    """Every job file's folders are repo-relative and inside docs/results: the same job in any
    checkout."""
    jobs = 0
    for p in _committed():
        if p.suffix != ".json":
            continue
        try:
            job = json.loads(p.read_text()).get("job")
        except (ValueError, AttributeError):
            continue
        if not isinstance(job, dict):
            continue
        for k in ("dir", "policy", "outcomes"):
            if k in job:
                jobs += 1
                assert job[k].startswith("docs/results/"), (p, k, job[k])
    if jobs == 0:
        pytest.skip("no committed job files here")
