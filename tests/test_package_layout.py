"""The package's rooms and arrows (issue 21): no import cycle among twodof's modules,
counting the imports inside functions (the ones that hid three cycles), and imports
inside functions only where start-up time needs them."""

import ast
import io
import re
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest

import twodof

SRC = Path(twodof.__file__).parent


def _modules() -> dict:
    """{dotted module name: path} of every module of the package."""
    out = {}
    for p in SRC.rglob("*.py"):
        parts = list(p.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imports(name: str, path: Path, mods: dict):
    """(imported twodof module, line, inside a function) of every import statement."""
    is_pkg = path.name == "__init__.py"
    tree = ast.parse(path.read_text())
    inside = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            inside.update(id(n) for n in ast.walk(fn) if n is not fn)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)] + ([node.module] if node.module
                                                              else [])
                base = ".".join(base)
            else:
                base = node.module
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base
                       for a in node.names]
        else:
            continue
        for t in targets:
            while t not in mods and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in mods and t != name:
                yield t, node.lineno, id(node) in inside


def _graph():
    mods = _modules()
    return {m: {t: (line, fn) for t, line, fn in _imports(m, p, mods)}
            for m, p in mods.items()}


def _cycles(edges) -> list:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in edges:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_among_the_modules_counting_imports_inside_functions():
    edges = _graph()
    cycles = _cycles(edges)
    detail = [f"{a} -> {b} (line {edges[a][b][0]})" for c in cycles for a in c for b in c
              if b in edges[a]]
    assert not cycles, detail


def test_the_cycle_finder_finds_a_cycle_through_an_import_inside_a_function():
    """The check above can fail: a hidden back edge (as report/ <- sweep/summary.py's
    `from ..report import stamp` was) is found."""
    edges = {k: dict(v) for k, v in _graph().items()}
    edges["twodof.sweep.summary"]["twodof.report"] = (1, True)
    assert ["twodof.report", "twodof.report.robustness", "twodof.sweep.summary"] in \
        _cycles(edges)


#: the optional extras' modules (and the test and bench tools MuJoCo and playwright), whose
#: import inside the function that needs one is its own reason (docs/develop.md)
EXTRAS = {"pinocchio", "pyarrow", "dask", "distributed", "bokeh", "meshcat", "control",
          "mujoco", "tqdm", "playwright", "coal", "example_robot_data"}
#: "path: import line" -> why it carries no reason: none today. The compiled templates and
#: kernels (sim/core.py, runtime/rt_core.py, control/kernels.py, robots/planar2.py,
#: scara4.py, tv2.py, chain.py) have their text hashed into the engines' cache, so even a
#: comment there recompiles every engine: one of their imports would be listed here.
UNEXPLAINED_IMPORTS: dict[str, str] = {}


def _comment_lines(text: str) -> set:
    """Lines holding a comment that says something (not only a noqa or a type: ignore)."""
    out = set()
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type == tokenize.COMMENT:
            words = re.sub(r"noqa(:\s*[A-Z]+\d*(,\s*[A-Z]+\d*)*)?|type:\s*ignore(\[[\w,-]*\])?",
                           "", tok.string.lstrip("#"))
            if re.search(r"\w", words):
                out.add(tok.start[0])
    return out


def _unexplained_imports(text: str) -> list:
    """[(line, import line)] of the imports inside a function that are neither of an
    optional extra nor given a reason: a comment on the statement's lines or the line
    above it."""
    tree = ast.parse(text)
    said = _comment_lines(text)
    lines = text.splitlines()
    out = set()
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""] if not node.level else ["." + (node.module or "")]
            else:
                continue
            if all(m.split(".")[0] in EXTRAS for m in mods):
                continue
            if said & set(range(node.lineno - 1, node.end_lineno + 1)):
                continue
            out.add((node.lineno, lines[node.lineno - 1].strip()))
    return sorted(out)


def test_imports_inside_functions_are_of_an_extra_or_say_why_outside_the_commands():
    """Issue 21: an import goes inside a function only for start-up time or an optional
    extra (docs/develop.md), and one for start-up time says so where it stands: outside
    cli/ (whose handlers import the library, as their docstrings say), every import
    inside a function is of an extra or has its reason in a comment on its line or the
    line above; the listed exceptions still exist (else the entry goes)."""
    found = {}
    for p in sorted(SRC.rglob("*.py")):
        rel = p.relative_to(SRC).as_posix()
        if rel.startswith("cli/"):
            continue
        for line, stmt in _unexplained_imports(p.read_text()):
            found[f"{rel}: {stmt}"] = line
    assert set(found) == set(UNEXPLAINED_IMPORTS), \
        [f"{k} (line {v})" for k, v in found.items() if k not in UNEXPLAINED_IMPORTS]


def test_the_import_check_finds_an_import_inside_a_function_without_its_reason():
    """The check above can fail: a bare import in a function is found, and a comment that
    only silences a linter is no reason; a reason on the line or above, or an extra, pass."""
    text = ("import os\n\n\ndef f():\n    import json\n    import copy  # noqa: F401\n"
            "    # heavy: only here\n    from .x import y\n    import numba  # ~0.2 s\n"
            "    import bokeh.models\n    from pyarrow import parquet\n    return os\n")
    assert _unexplained_imports(text) == [(5, "import json"), (6, "import copy  # noqa: F401")]


def test_only_the_designer_designs():
    """Issue 21: the same design was assembled in four places with three memo caches.
    Outside twodof/designer.py (and the modules that define them) nothing calls
    lqr_2dof or joint_models, but ctrlfile's check that a file's numbers are its
    design (it must compute the design from the file's own data, uncached)."""
    allowed = {"design.py", "linearize.py", "designer.py", "ctrlfile.py"}
    calls = []
    for p in sorted(SRC.rglob("*.py")):
        if p.relative_to(SRC).as_posix() in allowed:
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(
                    f, ast.Attribute) else ""
                if name in ("lqr_2dof", "joint_models"):
                    calls.append(f"{p.relative_to(SRC)}:{node.lineno} {name}")
    assert not calls, calls


#: the functions over 80 lines that stay whole, each with its reason (at most 5)
LONG_FUNCTIONS = {
    "robots/chain.py:chain_dynamics": "a numba kernel: the recursive Newton-Euler and "
                                      "composite-rigid-body passes as one compiled body, "
                                      "inlined into every engine of a chain robot",
    "robots/chain.py:chain_diag_gravity": "a numba kernel: H_jj and G_j of every joint in "
                                          "one O(n) pass (the joint-model search's batch)",
}
#: the modules over 600 lines (of code: docstrings do not count), each with its reason
LONG_MODULES: dict[str, str] = {
    "sim/core.py": "the engine's template: what is inlined into the compiled loop is in the "
                   "one file twodof.specialize copies per robot kind (a piece in another "
                   "file is a second template to hash into the cache)",
}


def _docstring_lines(tree):
    """Lines that are docstrings (the numpydoc sections of issue 22 are not code)."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                             ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)):
                lines.update(range(first.lineno, first.end_lineno + 1))
    return lines


def _sizes():
    modules, functions = {}, {}
    for p in sorted(SRC.rglob("*.py")):
        rel = p.relative_to(SRC).as_posix()
        text = p.read_text()
        tree = ast.parse(text)
        doc = _docstring_lines(tree)
        modules[rel] = text.count("\n") - len(doc)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                span = set(range(node.lineno, node.end_lineno + 1))
                functions[f"{rel}:{node.name}"] = len(span - doc)
    return modules, functions


def test_no_module_over_600_lines_nor_function_over_80_but_the_listed_ones():
    """Issue 21: rooms small enough to hold in one's head; the exceptions are listed
    with a reason, at most 5 in all, and each is still over its limit (else the entry
    goes)."""
    modules, functions = _sizes()
    assert len(LONG_FUNCTIONS) + len(LONG_MODULES) <= 5
    long_m = {m: n for m, n in modules.items() if n > 600}
    long_f = {f: n for f, n in functions.items() if n > 80}
    assert set(long_m) == set(LONG_MODULES), long_m
    assert set(long_f) == set(LONG_FUNCTIONS), long_f


def test_the_developer_guide_names_only_modules_that_exist():
    """docs/develop.md is kept true: every module or folder it names in `code` (a.py,
    a/b.py, a/) is one of src/twodof/ (or the repository's tests/ and docs/)."""
    import re
    root = Path(__file__).resolve().parents[1]      # the checkout (twodof may be installed)
    pkg = root / "src" / "twodof"
    text = (root / "docs" / "develop.md").read_text()
    names = set(re.findall(r"`([A-Za-z_][\w/]*\.py|[A-Za-z_][\w]*/)`", text))
    names |= set(re.findall(r"(?<![\w/.`])([a-z_]+/[a-z_]+\.py|[a-z_]+\.py)(?![\w])", text))
    assert len(names) > 20, names
    missing = [n for n in sorted(names)
               if not any((base / n).exists() for base in (pkg, pkg.parent, root, pkg / "sim",
                                                          pkg / "runtime", pkg / "robots",
                                                          pkg / "control"))]
    assert not missing, missing


SIMULATE_IMPORTS = """
import contextlib, io, sys
from twodof.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    status = main(["simulate", "planar-rigid", "--out", sys.argv[1]])
print(status, *[m for m in ("scipy.signal", "scipy.stats", "matplotlib") if m in sys.modules])
"""


@pytest.mark.slow          # a first run of the planar engine compiles it (~15 s)
def test_twodof_simulate_imports_no_module_its_run_does_not_use(tmp_path):
    """`twodof simulate planar-rigid` (analog controllers, no figure asked for) needs
    neither scipy.signal nor scipy.stats (~0.6 s of imports together) nor matplotlib
    (~0.3 s): each is imported where it is used (a controller to convert, a Sobol set
    for many joints, a figure)."""
    out = subprocess.run([sys.executable, "-c", SIMULATE_IMPORTS, str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=900)
    assert out.stdout.split() == ["0"], out.stdout + out.stderr
