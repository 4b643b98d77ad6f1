"""Sphinx configuration: furo theme, MyST Markdown pages, autodoc for the API.

Why Sphinx + furo + MyST: the same stack as PettingZoo and Gymnasium, whose users are this
project's users; MyST lets every page stay plain Markdown that GitHub renders too (the README's
links land on readable pages), and autodoc reads the package's reStructuredText docstrings —
the environment cards' tables among them — without rewriting them.
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from generate import write_all  # noqa: E402

import swarm_chem_env  # noqa: E402

write_all(HERE / "_generated")

project = "swarm_chem_env"
author = "swarm_chem_env developers"
copyright = "2026, swarm_chem_env developers"
release = version = swarm_chem_env.__version__

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon",
              "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
myst_enable_extensions = ["colon_fence", "dollarmath", "deflist"]
myst_heading_anchors = 3
# Script outputs (tables, json, csv, figures) live under results/: the pages in results_pages/
# show them; they are not pages themselves. The repository's HTML comments for the doc tests
# (<!-- doctest: ... -->) are ignored by MyST.
exclude_patterns = ["_build", "results/**", "README.md", "generate.py"]
# Pages written by other parts of the project (experiments, architecture, multi-agent RL) are
# picked up by glob entries in the toctrees; _drop_empty_globs removes an entry that matches no
# page yet (Sphinx would warn), so the site builds before and after those pages arrive.

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_typehints = "none"
napoleon_use_param = False  # numpy-style parameters as a list, without ambiguous type xrefs
napoleon_use_rtype = False


def _escape_bars(app, what, name, obj, options, lines):
    """Docstrings write set sizes as |m| (maths, not reST substitutions): escape the bars."""
    import re

    for i, line in enumerate(lines):
        lines[i] = re.sub(r"(?<![\\|`])\|(\w+)\|(?![_`|])", r"\\|\1\\|", line)


def _drop_empty_globs(app, docname, source):
    """Drop toctree glob entries (``marl/*``) that match no page: Sphinx warns about them."""
    import re

    base = (HERE / docname).parent

    def keep(m):
        pat = m.group(1)
        root = HERE if pat.startswith("/") else base
        return m.group(0) if any(root.glob(pat.lstrip("/") + ".md")) else ""

    source[0] = re.sub(r"(?m)^(/?[A-Za-z_][\w./-]*\*[\w./*-]*)[ \t]*\n", keep, source[0])


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
    app.connect("source-read", _drop_empty_globs)

html_theme = "furo"
html_title = f"swarm_chem_env {release}"
html_static_path = []
