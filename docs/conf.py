"""Sphinx configuration of fourtrack's documentation (``bash scripts/docs``)."""

import os
from pathlib import Path

import fourtrack

ROOT = Path(__file__).resolve().parents[1]

project = "fourtrack"
author = "the fourtrack developers"
copyright = "2026, the fourtrack developers"
release = version = fourtrack.__version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "gallery/README.rst", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.json"]
myst_heading_anchors = 3

html_theme = "pydata_sphinx_theme"
html_title = "fourtrack"
html_static_path = ["_static"]
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}

autodoc_member_order = "bysource"
autodoc_typehints = "none"            # numpydoc shows the types in the parameter lists
numpydoc_show_class_members = False
numpydoc_validation_checks = set()
# the docstrings are numpydoc in spirit (units in words); their cross-references are not all
# resolvable, so unresolved ones are plain text rather than warnings
nitpicky = False
suppress_warnings = ["myst.header", "myst.xref_missing"]

# FOURTRACK_DOCS_GALLERY=0 builds the pages without running the gallery's scripts
run_gallery = os.environ.get("FOURTRACK_DOCS_GALLERY", "1") != "0"
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "docs" / "gallery"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "plot_gallery": "True" if run_gallery else "False",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
}
