"""The documentation site (issue 22): it builds with warnings as errors, every gallery
example runs in the build, and the code it shows runs.

- ``test_the_site_builds_with_warnings_as_errors`` (slow) runs ``sphinx-build -W -n -b
  html`` on a copy of ``docs/`` and ``examples/`` in a temporary folder, as a clean clone
  would: a broken cross-reference, a malformed docstring or a failing example fails it.
- ``test_docstring_examples_run`` runs the Examples sections of the public modules as
  doctests (those converted to numpydoc; see tests/test_docstrings.py's PENDING).
- ``test_a_guide_code_block_runs`` (slow) runs each ``python`` block of the site's
  Markdown pages in a fresh interpreter, in an empty folder.
"""

from __future__ import annotations

import doctest
import importlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _env():
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


@pytest.mark.slow
def test_the_site_builds_with_warnings_as_errors(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("sphinx_gallery")
    pytest.importorskip("pydata_sphinx_theme")
    src = tmp_path / "clone"
    shutil.copytree(DOCS, src / "docs", ignore=shutil.ignore_patterns(
        "_build", "generated", "auto_examples", "sg_execution_times.rst"))
    shutil.copytree(ROOT / "examples", src / "examples")
    for f in ("SECURITY.md", "README.md"):
        shutil.copy(ROOT / f, src / f)
    (src / "src").symlink_to(ROOT / "src")
    out = tmp_path / "html"
    p = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-n", "--keep-going", "-j1",
                        "-b", "html", str(src / "docs"), str(out)],
                       capture_output=True, text=True, env=_env(), cwd=tmp_path)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-6000:]
    # every gallery example ran and left its figures
    examples = sorted((ROOT / "examples").glob("plot_*.py"))
    assert examples
    for ex in examples:
        page = out / "auto_examples" / (ex.stem + ".html")
        assert page.is_file(), page
        assert list((out / "_images").glob(f"sphx_glr_{ex.stem}_*.png")), ex.stem
    _a_newcomer_finds_the_four_answers_within_two_clicks(out)
    _three_pages_look_right_in_a_browser(out, tmp_path)
    # the CLI reference is generated from the parser: every command is on the page
    from twodof.cli import build_parser
    cli = (out / "cli.html").read_text()
    for action in build_parser()._subparsers._group_actions[0].choices:
        assert f'id="cli-{action}"' in cli, action


def _public_modules():
    import pkgutil

    import twodof
    names = ["twodof"]
    for m in pkgutil.walk_packages(twodof.__path__, "twodof."):
        if not any(p.startswith("_") for p in m.name.split(".")[1:]):
            names.append(m.name)
    return sorted(names)


def _modules_with_examples():
    """Modules whose docstrings were written as numpydoc (not in test_docstrings.PENDING)
    and have examples: those of the pending ones are prose, not yet doctests."""
    sys.path.insert(0, str(Path(__file__).parent))
    from test_docstrings import PENDING
    out = []
    for name in _public_modules():
        if name in PENDING:
            continue
        path = importlib.util.find_spec(name).origin
        if path and ">>>" in Path(path).read_text(encoding="utf-8"):
            out.append(name)
    return out


@pytest.mark.parametrize("modname", _modules_with_examples())
def test_docstring_examples_run(modname):
    mod = importlib.import_module(modname)
    tests = [t for t in doctest.DocTestFinder().find(mod, modname) if t.examples]
    assert tests
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{res.failed} of {res.attempted} examples failed in {modname}"


def test_a_docstring_example_that_is_wrong_fails():
    """The doctest runner above can fail: an example with a wrong expected output."""
    def f():
        """
        >>> 1 + 1
        3
        """
    t = doctest.DocTestFinder().find(f, "f")[0]
    runner = doctest.DocTestRunner()
    runner.run(t, out=lambda s: None)
    assert runner.summarize(verbose=False).failed == 1


_BLOCK = re.compile(r"```python\n(.*?)```", re.S)


def _guide_blocks():
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts or "auto_examples" in page.parts:
            continue
        text = page.read_text(encoding="utf-8")
        for m in _BLOCK.finditer(text):
            line = text.count("\n", 0, m.start(1)) + 1
            yield pytest.param(m.group(1), id=f"{page.relative_to(DOCS)}:{line}")


@pytest.mark.slow
@pytest.mark.parametrize("code", list(_guide_blocks()))
def test_a_guide_code_block_runs(code, tmp_path):
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=_env(), cwd=tmp_path, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]


#: issue 22: what a newcomer must find from the front page within two clicks, each as
#: (what, a test of a page's text, and the heading a link's anchor must land on, if any)
FOUR_ANSWERS = [
    ("a controller for one's own transfer function",
     lambda t: "lqr_2dof(" in t and "num" in t and "den" in t, None),
    ("one's own URDF", lambda t: "from_urdf" in t and "<robot" in t.replace("&lt;", "<"),
     None),
    ("the scenario file format", lambda t: "[reference]" in t and "[robot]" in t,
     "Scenario files"),
    ("what twodof run promises about deadlines and logs",
     lambda t: "deadline" in t and "log" in t and "twodof run" in t, None),
]


def _links(html_path):
    import re
    text = html_path.read_text(encoding="utf-8")
    return [h for h in re.findall(r'href="([^"#]*\.html)(?:#([^"]*))?"', text)]


def _a_newcomer_finds_the_four_answers_within_two_clicks(out):
    """From index.html, following the site's own links (no search box), each answer is
    on a page at most two clicks away (and the scenario format at its anchor)."""
    import html as _html
    import re
    front = out / "index.html"
    pages = {front: 0}
    frontier = [front]
    anchors = {}
    for depth in (1, 2):
        nxt = []
        for page in frontier:
            for href, anchor in _links(page):
                target = (page.parent / href).resolve()
                if target.is_file() and out.resolve() in target.parents:
                    anchors.setdefault(target, set()).add(anchor)
                    if target not in pages:
                        pages[target] = depth
                        nxt.append(target)
        frontier = nxt
    texts = {p: _html.unescape(re.sub(r"<[^>]+>", " ", p.read_text(encoding="utf-8")))
             for p in pages}
    def lands_on(page, heading):
        raw = page.read_text(encoding="utf-8")
        return any(a and re.search(rf'id="{re.escape(a)}"[^<]*>\s*(<[^>]+>\s*)*'
                                   rf'{re.escape(heading)}', raw)
                   for a in anchors.get(page, ()))
    for what, found, heading in FOUR_ANSWERS:
        hits = [p for p, t in texts.items() if found(t)
                and (heading is None or lands_on(p, heading))]
        assert hits, f"{what}: on no page within two clicks of the front page"


#: Debian's libjs-mathjax (MathJax 2): the site loads MathJax 3 from its CDN, which a
#: machine without network cannot reach; the check renders the same TeX with this copy
MATHJAX = Path("/usr/share/javascript/mathjax/MathJax.js")
#: Sphinx marks the page mathjax_ignore and each formula "math" (MathJax 3's
#: processHtmlClass); MathJax 2 is told the same with its processClass
V2_CONFIG = ('type="text/x-mathjax-config">MathJax.Hub.Config({tex2jax: {processClass: '
             '"math|tex2jax_process"}});</script><script ')
SHOWN = {"front": "index.html", "reference": "reference/generated/twodof.design.html",
         "gallery": "auto_examples/plot_03_planar_pd_pid_2dof.html", "method": "method.html"}


def _three_pages_look_right_in_a_browser(out, tmp_path):
    """Issue 22: the front page, a reference page and a gallery page (and the method's
    page, the one with the most math) in headless Chromium: every formula typeset (no
    TeX left in the text), every figure loaded, no reST markup shown; the screenshots
    stay in the test's folder (``shot-*.png``) for a person to look at."""
    chromium = os.environ.get("TWODOF_CHROMIUM") or shutil.which("chromium")
    playwright = pytest.importorskip("playwright.sync_api")
    if not chromium or not MATHJAX.is_file():
        pytest.skip("the page check needs Debian's chromium and libjs-mathjax")
    local = f"{MATHJAX.as_uri()}?config=TeX-AMS-MML_HTMLorMML"
    with playwright.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium,
                                     args=["--headless", "--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        requests = []
        page.on("request", lambda r: requests.append(r.url))
        for name, rel in SHOWN.items():
            html = (out / rel).read_text(encoding="utf-8")
            cdn = re.search(r'src="(https://cdn\.jsdelivr\.net/npm/mathjax@3[^"]*)"', html)
            shown = out / rel.replace(".html", ".local.html")
            if cdn:                     # v3's config (processHtmlClass) in v2's words
                html = html.replace(cdn.group(0), V2_CONFIG + f'src="{local}"', 1)
            shown.write_text(html, encoding="utf-8")
            page.goto(shown.as_uri())
            page.wait_for_load_state("load")
            if cdn:                     # MathJax 2 says when it has typeset the page
                page.wait_for_function("() => window.MathJax && MathJax.Hub && "
                                       "MathJax.Hub.queue.pending === 0 && "
                                       "MathJax.Hub.queue.running === 0", timeout=120_000)
            text = page.inner_text("article")
            for raw in ("\\frac", "\\(", "\\[", ":func:`", ":class:`", ".. math::",
                        "``"):
                assert raw not in text, (name, raw)
            broken = page.evaluate("() => [...document.images].filter(i => !i.complete || "
                                   "i.naturalWidth === 0).map(i => i.src)")
            assert not broken, (name, broken)
            page.screenshot(path=str(tmp_path / f"shot-{name}.png"))
        browser.close()
    assert not [u for u in requests if u.startswith(("http:", "https:"))], requests
