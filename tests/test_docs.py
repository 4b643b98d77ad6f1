"""Every code block of the README and the docs pages runs, and prints what the text says.

The rules, for whoever writes a page (also in CONTRIBUTING.md):

- a ```` ```python ```` block is executed; the blocks of one file share one namespace, in order;
- a ```` ```bash ```` block is run by bash (``set -euo pipefail``), ``swarm-chem`` and ``python``
  being this environment's; one made only of ``python SCRIPT …``, ``python -m MODULE …`` and
  ``swarm-chem …`` commands (each optionally ``| tail -1``) runs them in the test process
  instead, the same code without an interpreter start per command (:func:`plain_commands`);
- a ```` ```text ```` block right after one of those (only blank lines between) is the output
  that block must print, compared as doctest does (``...`` matches anything, whitespace
  normalised);
- an HTML comment right before a block adjusts it: ``<!-- doctest: skip REASON -->`` does not run
  it (the reason is required: installs, windows, hour-long measurements);
  ``<!-- doctest: replace OLD => NEW -->`` runs it with OLD replaced (a smaller size), in which
  case a following output block is not compared unless it is marked
  ``<!-- doctest: compare -->``.

Blocks run in a temporary directory holding links to the checkout's ``train``, ``benchmarks``,
``examples`` and ``docs/`` folders and copies of ``docs/``'s files, so what they write lands
there, not in the checkout. Script
outputs under ``docs/results/`` and generated pages are not documentation prose and are not
collected.
"""

from __future__ import annotations

import doctest
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
from contextlib import redirect_stdout
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.S | re.M)
DIRECTIVE = re.compile(r"<!--\s*doctest:\s*(.*?)\s*-->", re.S)
RUN_LANGS = {"python", "bash"}
CHECK = doctest.OutputChecker()
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def doc_files() -> list[Path]:
    files = [REPO / "README.md", REPO / "CONTRIBUTING.md", REPO / "CHANGELOG.md"]
    for path in sorted(DOCS.rglob("*.md")):
        rel = path.relative_to(DOCS).parts
        if rel[0] in ("results", "_build", "_generated"):
            continue
        files.append(path)
    return [f for f in files if f.exists()]


@dataclass
class Block:
    lang: str
    code: str
    line: int
    directives: list[str] = field(default_factory=list)
    expected: str | None = None
    compare: bool = True


def parse_blocks(text: str) -> list[Block]:
    """The fenced blocks of a Markdown text, with their directives and expected outputs."""
    blocks: list[Block] = []
    prev_end = 0
    for m in FENCE.finditer(text):
        lang = m.group(1).strip().split()[0] if m.group(1).strip() else ""
        between = text[prev_end:m.start()]
        directives = []
        tail = between.rstrip()
        while tail.endswith("-->"):
            start = tail.rfind("<!--")
            d = DIRECTIVE.fullmatch(tail[start:])
            if d is None:
                break
            directives.insert(0, d.group(1))
            tail = tail[:start].rstrip()
        line = text.count("\n", 0, m.start()) + 1
        adjacent = not DIRECTIVE.sub("", between).strip()
        if (lang == "text" and adjacent and blocks and blocks[-1].lang in RUN_LANGS
                and blocks[-1].expected is None):
            blocks[-1].expected = m.group(2)
            blocks[-1].compare = ("compare" in directives
                                  or not any(d.startswith("replace")
                                             for d in blocks[-1].directives))
        else:
            blocks.append(Block(lang, m.group(2), line, directives))
        prev_end = m.end()
    return blocks


def prepared(block: Block) -> str | None:
    """The code to run (replacements applied), or None for a skipped block."""
    code = block.code
    for d in block.directives:
        if d.startswith("skip"):
            assert d[4:].strip(), f"line {block.line}: 'doctest: skip' needs a reason"
            return None
        if d.startswith("replace"):
            old, sep, new = d[len("replace"):].partition("=>")
            assert sep, f"line {block.line}: 'doctest: replace OLD => NEW'"
            old, new = old.strip(), new.strip()
            assert old in code, f"line {block.line}: {old!r} is not in the block"
            code = code.replace(old, new)
    return code


def _workdir(tmp_path: Path) -> Path:
    for name in ("train", "benchmarks", "examples"):
        (tmp_path / name).symlink_to(REPO / name)
    (tmp_path / "docs").mkdir()
    for child in DOCS.iterdir():  # files copied (a block that writes one cannot touch the
        if child.is_dir():        # checkout's), folders linked
            (tmp_path / "docs" / child.name).symlink_to(child)
        else:
            shutil.copy2(child, tmp_path / "docs" / child.name)
    return tmp_path


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.update(NUMBA_NUM_THREADS="1", SDL_VIDEODRIVER="dummy", MPLBACKEND="Agg",
               PYTHONPATH=f"{REPO}{os.pathsep}{env.get('PYTHONPATH', '')}")
    return env


def _check(block: Block, got: str, where: str) -> None:
    if block.expected is None or not block.compare:
        return
    wants = [block.expected]
    if block.expected.startswith("...\n"):  # a leading "..." line may match no line at all
        wants.append(block.expected[4:])
    if not any(CHECK.check_output(want, got, FLAGS) for want in wants):
        pytest.fail(f"{where}: the block printed\n{got}\nbut the page says\n{block.expected}")


_SHELL = re.compile(r"[;&<>$`(){}*?!~]|\|(?! tail -1$)")


def plain_commands(code: str) -> list[tuple[list[str], bool]] | None:
    """A bash block made only of ``python SCRIPT ...``, ``python -m MODULE ...`` and
    ``swarm-chem ...`` commands (each optionally ``| tail -1``) as ``[(argv, tail)]``; None for
    anything else (bash runs it)."""
    out = []
    for line in code.replace("\\\n", " ").splitlines():
        line = line.split(" #")[0].strip()
        if not line or line.startswith("#"):
            continue
        tail = line.endswith("| tail -1")
        cmd = line[:-len("| tail -1")].strip() if tail else line
        if _SHELL.search(cmd) or not re.match(r"(python|swarm-chem) ", cmd):
            return None
        out.append((shlex.split(cmd), tail))
    return out or None


def run_commands(commands, work: Path, where: str) -> str:
    """``plain_commands`` run in this process (:func:`conftest.run_script`: the same code as
    the interpreter would run, without starting one per command), from ``work``; their stdout,
    each ``| tail -1`` command's last line only."""
    from conftest import run_script

    got = []
    for argv, tail in commands:
        if argv[0] == "swarm-chem":
            run = run_script("swarm_chem_env.cli", *argv[1:], module=True, cwd=work)
        elif argv[1] == "-m":
            run = run_script(argv[2], *argv[3:], module=True, cwd=work)
        else:
            run = run_script(argv[1], *argv[2:], cwd=work)
        if run.returncode != 0:
            pytest.fail(f"{where}: {' '.join(argv)}: exit {run.returncode}\n{run.stdout}\n"
                        f"{run.stderr}")
        lines = run.stdout.splitlines()
        got.append((lines[-1] + "\n" if lines else "") if tail else run.stdout)
    return "".join(got)


def run_file(path: Path, tmp_path: Path) -> tuple[int, int]:
    """Run every block of ``path``; (blocks run, blocks skipped)."""
    blocks = [b for b in parse_blocks(path.read_text()) if b.lang in RUN_LANGS]
    work = _workdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    ran = skipped = 0
    old_cwd = os.getcwd()
    sys.path.insert(0, str(REPO))
    try:
        os.chdir(work)
        for block in blocks:
            code = prepared(block)
            where = f"{path.relative_to(REPO)}:{block.line}"
            if code is None:
                skipped += 1
                continue
            if block.lang == "python":
                buf = io.StringIO()
                with redirect_stdout(buf):
                    exec(compile(code, where, "exec"), namespace)  # noqa: S102
                got = buf.getvalue()
            elif (commands := plain_commands(code)) is not None:
                got = run_commands(commands, work, where)
            else:
                proc = subprocess.run(["bash", "-c", "set -euo pipefail\n" + code], cwd=work,
                                      env=_env(), capture_output=True, text=True, timeout=120)
                if proc.returncode != 0:
                    pytest.fail(f"{where}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}")
                got = proc.stdout
            _check(block, got, where)
            ran += 1
    finally:
        os.chdir(old_cwd)
        sys.path.remove(str(REPO))
    return ran, skipped


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: str(p.relative_to(REPO)))
def test_code_blocks_run(path, tmp_path):
    run_file(path, tmp_path)


# --- the rules the pages keep -------------------------------------------------------------------

def test_readme_is_short():
    assert len((REPO / "README.md").read_text().splitlines()) <= 200


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: str(p.relative_to(REPO)))
def test_no_issue_numbers_hashes_or_this_machine(path):
    text = path.read_text()
    for pattern, what in ((r"\bissues? #?\d+", "an issue number"),
                          (r"(?<![\w/.-])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}(?![\w/.-])",
                           "a commit hash"),
                          (r"this machine|this project's machine", '"this machine"')):
        m = re.search(pattern, text, re.I)
        assert m is None, f"{path.relative_to(REPO)} mentions {what}: {m.group(0)!r}"


def test_harness_reads_directives_and_outputs():
    text = ("<!-- doctest: replace 100 => 3 -->\n```python\nprint(100)\n```\n\n"
            "<!-- doctest: compare -->\n```text\n3\n```\n\n```python\nprint(1)\n```\n"
            "```text\n1\n```\nprose\n```text\nnot an output\n```\n")
    blocks = parse_blocks(text)
    assert [b.lang for b in blocks] == ["python", "python", "text"]
    assert blocks[0].expected == "3\n" and blocks[0].compare
    assert prepared(blocks[0]) == "print(3)\n"
    assert blocks[1].expected == "1\n" and blocks[2].expected is None


def test_cli_help_says_what_the_cli_offers(capsys):
    from swarm_chem_env import PRESETS
    from swarm_chem_env.cli import build_parser

    parser = build_parser()
    top = parser.format_help()
    for command in ("simulate", "reproduce", "summarize", "design", "play"):
        assert command in top.split("positional arguments")[0]  # in the description too
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name in ("simulate", "play"):
        text = " ".join(sub.choices[name].format_help().split())
        assert all(p in text for p in PRESETS), f"swarm-chem {name} --help misses a preset"
    texts = [top] + [p.format_help() for p in sub.choices.values()]
    assert not any(":mod:" in t or ":func:" in t or ":class:" in t for t in texts)


def test_version_in_one_place():
    import tomllib

    import swarm_chem_env

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert not re.search(r"^version:", (REPO / "CITATION.cff").read_text(), re.M)
    first = re.search(r"^## (\S+)", (REPO / "CHANGELOG.md").read_text(), re.M)
    assert first and first.group(1) == swarm_chem_env.__version__
    assert "MIT License" in (REPO / "LICENSE").read_text()


# The environment cards show each env module's docstring; its examples run here (the bridge
# env's at 200 iterations instead of 20000, as a docs block's "replace" would).
ENV_MODULES = {
    "swarm_chem_env.envs.parallel": {},
    "swarm_chem_env.design.env": {},
    "swarm_chem_env.design.bridge_env": {'target="bridge:1.5")': 'target="bridge:1.5", '
                                                                 'iterations=200)'},
    "swarm_chem_env.design.parallel": {},
}


@pytest.mark.parametrize("name", sorted(ENV_MODULES))
def test_env_card_docstring_examples(name):
    import importlib

    text = importlib.import_module(name).__doc__
    for old, new in ENV_MODULES[name].items():
        assert old in text, f"{name}: {old!r} no longer in the docstring"
        text = text.replace(old, new)
    test = doctest.DocTestParser().get_doctest(text, {}, name, name, 0)
    assert test.examples, f"{name}: the card's docstring has no example"
    runner, report = doctest.DocTestRunner(optionflags=FLAGS), []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


def test_readme_links_exist():
    """The README is read on the forge, not built: every relative link must name a file."""
    text = (REPO / "README.md").read_text()
    for target in re.findall(r"\]\(([^)\s#]+)(?:#[^)]*)?\)", text):
        if "://" not in target:
            assert (REPO / target).exists(), f"README links to a missing {target}"
