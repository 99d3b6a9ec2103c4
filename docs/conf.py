"""Sphinx configuration of the decm_fast documentation.

Pages are MyST Markdown (myst-parser), docstrings numpy style (napoleon), the API pages
autodoc. Nothing here needs the network: no intersphinx, the default theme, so the build
(``sphinx-build -W --keep-going -b html docs OUT``, run by ``tests/test_docs.py``) works
offline.
"""

import os
import sys

# The docs document the checkout they live in, installed or not.
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, ROOT)

from decm_fast import __version__ as release  # noqa: E402 - after the path is set

project = "decm_fast"
author = "the decm_fast developers"
copyright = "decm_fast developers, BSD-3-Clause"
version = release

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]

myst_heading_anchors = 3

napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# an Attributes section as fields of its class, not as attributes that autodoc adds again
napoleon_use_ivar = True
autodoc_member_order = "bysource"
# numpy docstrings carry the types; rendering the hints as well resolves short names such as
# ``Scene`` against both a package-level and a module-level target.
autodoc_typehints = "none"
autodoc_default_options = {"members": True}

html_theme = "alabaster"
html_title = "decm_fast"
html_static_path = []
