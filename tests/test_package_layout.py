"""The package's rooms and arrows (issue 21): no import cycle among twodof's modules,
counting the imports inside functions (the ones that hid three cycles), and imports
inside functions only where start-up time needs them."""

import ast
from pathlib import Path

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
