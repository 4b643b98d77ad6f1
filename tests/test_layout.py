"""The code's layout rules (docs/architecture.md), read from the source with ``ast``: no function
over 80 lines, no compiled function over eight parameters, no private name imported across
modules (nor another module's private attribute used), nothing in the package importing
``train/`` or ``benchmarks/``, no script editing ``sys.path``, and no import circle inside the
package (function-local imports included)."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import networkx as nx
import pytest

REPO = Path(__file__).resolve().parents[1]
CODE = ("swarm_chem_env", "benchmarks", "train", "agents", "examples")


def _files(*tops: str) -> list[Path]:
    return [p for top in tops for p in sorted((REPO / top).rglob("*.py"))]


def _module(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path):
    """(line, imported module, names) of every import in ``path``, relative ones resolved."""
    mod = _module(path)
    base = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                up = base[:len(base) - (node.level - 1)]
                target = ".".join(up + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield node.lineno, target, tuple(a.name for a in node.names)


def _is_compiled(fn: ast.FunctionDef) -> bool:
    return any("njit" in ast.unparse(d) or "numba.jit" in ast.unparse(d)
               for d in fn.decorator_list)


def _functions(*tops: str):
    for path in _files(*tops):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path.relative_to(REPO), node


def test_no_function_is_over_80_lines():
    long = [f"{p}:{fn.lineno} {fn.name} ({fn.end_lineno - fn.lineno + 1} lines)"
            for p, fn in _functions(*CODE) if fn.end_lineno - fn.lineno + 1 > 80]
    assert not long, long


def test_no_compiled_function_takes_over_eight_parameters():
    wide = []
    for p, fn in _functions("swarm_chem_env"):
        a = fn.args
        k = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
        if _is_compiled(fn) and k > 8:
            wide.append(f"{p}:{fn.lineno} {fn.name} ({k} parameters)")
    assert not wide, wide


def test_no_private_name_is_imported_across_modules():
    found = [f"{p.relative_to(REPO)}:{line} {mod}.{n}" for p in _files(*CODE)
             for line, mod, names in _imports(p) for n in names
             if n.startswith("_") and not n.startswith("__")]
    assert not found, found


def _package_names(tree) -> set[str]:
    """Names a module binds by importing from the package (modules, classes, functions)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.asname or a.name.split(".")[0] for a in node.names
                      if a.name.startswith("swarm_chem_env")}
        elif isinstance(node, ast.ImportFrom) and (node.level or
                                                    (node.module or "").startswith("swarm_")):
            names |= {a.asname or a.name for a in node.names}
    return names


def test_no_private_attribute_of_another_module_is_used():
    """``other._x`` where ``other`` came from another module of the package (a module, a class)."""
    found = []
    for p in _files(*CODE):
        tree = ast.parse(p.read_text())
        names = _package_names(tree)
        found += [f"{p.relative_to(REPO)}:{n.lineno} {n.value.id}.{n.attr}"
                  for n in ast.walk(tree) if isinstance(n, ast.Attribute)
                  and n.attr.startswith("_") and not n.attr.startswith("__")
                  and isinstance(n.value, ast.Name) and n.value.id in names]
    assert not found, found


def test_the_package_imports_no_script_and_no_script_edits_sys_path():
    into = [f"{p.relative_to(REPO)}:{line} {mod}" for p in _files("swarm_chem_env")
            for line, mod, _ in _imports(p) if mod.split(".")[0] in ("train", "benchmarks")]
    assert not into, into
    edits = [str(p.relative_to(REPO)) for p in _files("benchmarks", "train")
             if "sys.path" in p.read_text()]
    assert not edits, edits


def _import_graph() -> nx.DiGraph:
    """Module → module imports inside the package (a name that is a submodule counts as that
    submodule); a package's own ``__init__`` re-exports are left out."""
    g = nx.DiGraph()
    for p in _files("swarm_chem_env"):
        src = _module(p)
        for _, mod, names in _imports(p):
            if not mod.startswith("swarm_chem_env"):
                continue
            for target in [f"{mod}.{n}" for n in names] or [mod]:
                as_path = REPO / target.replace(".", "/")
                if not (as_path.with_suffix(".py").is_file() or as_path.is_dir()):
                    target = mod
                if not (target.startswith(src + ".") or src.startswith(target + ".")):
                    g.add_edge(src, target)
    return g


def test_no_import_circle_in_the_package():
    g = _import_graph()
    assert g.number_of_edges() > 100  # the graph was read at all
    cycles = list(nx.simple_cycles(g))
    assert not cycles, sorted(cycles, key=len)[:5]


@pytest.mark.parametrize("rule", [test_no_function_is_over_80_lines])
def test_the_rules_can_fail(rule, tmp_path, monkeypatch):
    """A 90-line function in a scratch tree is caught (the checks are not vacuous)."""
    (tmp_path / "swarm_chem_env").mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(90))
    (tmp_path / "swarm_chem_env" / "m.py").write_text(f"def f():\n{body}\n")
    for top in CODE[1:]:
        (tmp_path / top).mkdir()
    monkeypatch.setattr(sys.modules[__name__], "REPO", tmp_path)
    with pytest.raises(AssertionError, match="f \\(91 lines\\)"):
        rule()
