"""Sphinx configuration of twodof's documentation site.

Build: ``sphinx-build -W -b html docs docs/_build/html`` (warnings are errors).
The gallery runs every script of ``examples/`` at build time (sphinx-gallery) and
the CLI reference is generated from ``twodof.cli.build_parser()`` (``_ext/cli_reference.py``),
so neither can drift from the code.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
# the checkout's package first, so the site documents the tree it is built from
sys.path.insert(0, str(HERE.parent / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")

import twodof  # noqa: E402

project = "twodof"
author = "twodof developers"
copyright = "twodof developers; the method: C. J. V. Bisso, UFSC 1999"
release = version = twodof.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "cli_reference",
    "optional_include",
    "plain_docstrings",
    "reexports",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "develop.md", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.json", "auto_examples/*.md5",
                    "**/sg_execution_times.rst"]
templates_path = ["_templates"]

# MathJax 3 (the browser fetches it when a page with math is opened; nothing at build time)
mathjax_path = "https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js"
root_doc = "index"
# no smart quotes: "--save" must stay two hyphens (the CLI reference, option names in prose)
smartquotes = False

# MyST: $...$ and $$...$$ math, ::: fences, definition lists, and (3.50)-style labels
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist", "attrs_inline"]
myst_heading_anchors = 3

# autodoc / autosummary / numpydoc: one page per module of the reference
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"           # numpydoc's Parameters carry the types and units
autodoc_preserve_defaults = False    # True fails on the engine's namedtuples (sim.layout)
numpydoc_show_class_members = False  # members are documented by autodoc, once
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

intersphinx_mapping = {}             # no network at build time

# every cross-reference must resolve (-n with -W: a broken one fails the build), except
# those to private names (a docstring may point at a helper by name) and to the standard
# library and numpy, which this site does not document (no intersphinx: no network)
nitpicky = True
nitpick_ignore_regex = [
    # modules not in the reference: the engine's named tuples (autodoc cannot sign them),
    # and the real-time core, whose docstring is not reST; both are compiled templates,
    # so an edit of their text recompiles every robot's engine
    (r"py:mod", r"twodof\.sim\.layout|twodof\.runtime\.rt_core"),
    (r"py:.*", r"(.*\.)?_[A-Za-z]\w*(\..*)?"),
    (r"py:class", r"(ValueError|TypeError|RuntimeError|KeyError|IndexError|OSError|Warning|"
                  r"UserWarning|Exception|ArithmeticError|object|dict|tuple|list|str|float|"
                  r"int|bool|enum\.Enum|typing\..*|numpy\..*|np\..*|abc\.ABC|"
                  r"argparse\..*|threading\..*|pathlib\..*|collections\..*)"),
]



sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",       # every plot_*.py runs at build time
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "image_scrapers": ("gallery_scraper", "matplotlib"),   # ours first: pyplot's still open
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "min_reported_time": 1,
    "abort_on_example_error": True,
    "write_computation_times": False,
}

html_theme = "pydata_sphinx_theme"
html_title = f"twodof {release}"
html_static_path = ["_static"]
html_css_files = ["twodof.css"]
html_show_sourcelink = False
html_theme_options = {
    "navbar_align": "left",
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version", "theme-version"],
}
html_context = {"default_mode": "light"}
