"""Sphinx configuration of the zmpmpc API reference (``bash .ci/docs DIR`` builds it).

The source folder is ``docs/`` (so the guides, ``docs/*.md``, are pages of the reference through
myst-parser, their images and links in place) and this folder holds the configuration and the API
pages; the reference's root page is ``api/index``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))
os.environ.setdefault("MUJOCO_GL", "egl")

import zmpmpc  # noqa: E402

project = "zmpmpc"
author = "zmpmpc developers"
release = version = zmpmpc.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_parser",
]
root_doc = "api/index"
templates_path = ["api/_templates"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
# the guides (docs/*.md) and the API pages; everything else under docs/ is data (JSON, CSV, tables)
include_patterns = ["*.md", "api/**"]
exclude_patterns = ["api/_build/**", "api/_templates/**", "**/push_table.md"]

autosummary_generate = True
autosummary_imported_members = False
# every name is documented once, in the module that defines it (a package's re-exports link there)
autodoc_default_options = {"members": True, "show-inheritance": True, "member-order": "bysource",
                           "ignore-module-all": True, "undoc-members": True}
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_preserve_defaults = True
autodoc_mock_imports: list[str] = []
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
napoleon_attr_annotations = True

myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
# the guides link to source files and benchmark outputs of the repository (not pages of the reference)
suppress_warnings = ["myst.xref_missing", "myst.header",
                    # a short name in a type or field (x, m, N) that several classes have: left unlinked
                    "ref.python"]
nitpicky = False

# the docstrings' literal blocks are mostly plain-text equations (Eqs. 12-14, the QPs): shown as written,
# not coloured as Python; fenced code in the guides keeps its language
highlight_language = "text"

html_theme = "alabaster"
html_title = f"zmpmpc {release}"


def _bars_as_text(app, what, name, obj, options, lines):
    """The docstrings write absolute values and norms as ``|x|`` (plain-text math); reST reads
    ``|x|`` as a substitution. Escape each bar outside literal blocks and inline literals (after
    napoleon has turned the Google sections into reST), so that ``|x|`` is shown as written."""
    literal_indent = None
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_indent is not None:
            if not stripped or indent > literal_indent:
                continue
            literal_indent = None
        if "|" in line:
            parts = line.split("``")
            lines[i] = "``".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))
        if stripped.endswith("::") and not stripped.startswith(".. "):
            literal_indent = indent


def setup(app):
    app.connect("autodoc-process-docstring", _bars_as_text, priority=600)
