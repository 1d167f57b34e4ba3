"""Cross-references to re-exported and imported names.

twodof's public names are re-exported from its packages (``twodof.lqr_2dof`` is
``twodof.design.lqr_2dof``, ``twodof.runtime.SimulatedRobot`` is
``twodof.runtime.hardware.SimulatedRobot``) and docstrings name the classes their module
imports (``SimResult`` in ``twodof.sim.engine``). The reference documents each object once,
where it is defined; this resolver sends a reference that Sphinx cannot find to the
object's definition, found by importing the name. A name that imports to nothing
documented stays a broken reference, which ``-n -W`` makes an error.
"""

from __future__ import annotations

import importlib

from sphinx.util.nodes import make_refnode


def _lookup(dotted: str):
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:
            continue
        try:
            for p in parts[i:]:
                obj = getattr(obj, p)
        except AttributeError:
            return None
        return obj
    return None


def _canonical(obj) -> str | None:
    if getattr(obj, "__name__", None) and type(obj).__name__ == "module":
        return obj.__name__
    mod, qual = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if mod and qual:
        return f"{mod}.{qual}"
    fget = getattr(obj, "fget", None)           # a property
    if fget is not None:
        return _canonical(fget)
    return None


def _resolve(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"]
    domain = env.get_domain("py")
    candidates = [target]
    module, cls = node.get("py:module"), node.get("py:class")
    if module:
        if cls:
            candidates.insert(0, f"{module}.{cls}.{target}")
        candidates.insert(0, f"{module}.{target}")
    for cand in candidates:
        obj = _lookup(cand)
        if obj is None:
            continue
        name = _canonical(obj)
        if not name or name == cand and name not in domain.objects and \
                name not in domain.modules:
            continue
        if name in domain.objects:
            entry = domain.objects[name]
            return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                contnode, name)
        if name in domain.modules:
            entry = domain.modules[name]
            return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                contnode, name)
    return None


def setup(app):
    app.connect("missing-reference", _resolve)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
