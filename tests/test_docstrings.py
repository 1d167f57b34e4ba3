"""Every public definition of twodof has a numpydoc docstring that documents what its
signature takes (issue 22): a summary line, every parameter in ``Parameters`` (a class
may document its constructor's arguments, e.g. a dataclass's fields, under ``Attributes``
instead), no documented parameter that the signature does not have, and no section
numpydoc does not know (it would reach the site as raw text).

Public: a module none of whose dotted parts starts with ``_``; in it, a function or
class whose name does not start with ``_`` and that is defined there (not imported);
in such a class, the methods and properties its body defines. Parameters named with a
leading ``_`` are private and not required. A method
that overrides one of a base class and has no docstring of its own inherits its base's
(``inspect.getdoc``, as autodoc shows it), which is then checked against the override's
signature.

(``self`` and ``cls`` are a method's first parameter, skipped as such: a dataclass
field named ``cls`` is a parameter like any other.)

The checks are numpydoc's own parser (``numpydoc.docscrape``), the codes those of
``numpydoc.validate``: GL08 no docstring, SS01 no summary, PR01 a parameter not
documented, PR02 a documented parameter that does not exist, GL06 an unknown section.

What is not yet converted is listed in PENDING below, each entry with its reason; the
test fails on a definition outside it that does not pass (a regression, or a new
definition without its docstring) and on an entry of PENDING that now passes (the list
only shrinks).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import warnings

import pytest

numpydoc_docscrape = pytest.importorskip("numpydoc.docscrape")

import twodof  # noqa: E402

#: The one module not converted, with its reason: every other public definition of
#: twodof (issue 22's public API and the engine's and tools' internals alike) passes.
PENDING_INTERNAL = {
    "twodof.sim.layout": "the engine's named tuples (autodoc cannot sign them; not in the "
                         "reference); a compiled template's text: an edit recompiles every engine",
}

PENDING = PENDING_INTERNAL


def _public_modules():
    names = ["twodof"]
    for m in pkgutil.walk_packages(twodof.__path__, "twodof."):
        if not any(p.startswith("_") for p in m.name.split(".")[1:]):
            names.append(m.name)
    return sorted(names)


def _definitions(modname):
    mod = importlib.import_module(modname)
    for attr, obj in vars(mod).items():
        if attr.startswith("_") or getattr(obj, "__module__", None) != modname:
            continue
        if not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        yield f"{modname}.{attr}", obj, None
        if inspect.isclass(obj):
            for a, o in vars(obj).items():
                if a.startswith("_"):
                    continue
                if isinstance(o, property):
                    yield f"{modname}.{attr}.{a}", o.fget, obj
                elif isinstance(o, classmethod):
                    yield f"{modname}.{attr}.{a}", o.__func__, obj
                elif isinstance(o, staticmethod):
                    yield f"{modname}.{attr}.{a}", o.__func__, None
                elif inspect.isfunction(o):
                    yield f"{modname}.{attr}.{a}", o, obj


def _inherited_doc(func, owner, name):
    for base in owner.__mro__[1:]:
        other = base.__dict__.get(name)
        if other is not None:
            other = getattr(other, "fget", getattr(other, "__func__", other))
            if getattr(other, "__doc__", None):
                return inspect.getdoc(other)
    return None


def _signature_parameters(obj, method: bool = False) -> list[str]:
    """The parameters to document: not a method's first (self, cls), not private ones."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    out = []
    for i, p in enumerate(sig.parameters.values()):
        if (method and i == 0) or p.name.startswith("_"):
            continue
        prefix = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "")
        out.append(prefix + p.name)
    return out


def _documented(section) -> list[str]:
    names = []
    for item in section:
        for n in item.name.split(","):
            n = n.strip()
            if n:
                names.append(n)
    return names


def problems(obj, owner=None, name=None) -> list[str]:
    """The numpydoc.validate codes this definition fails, with what they concern."""
    doc = obj.__doc__
    if not doc and owner is not None:
        doc = _inherited_doc(obj, owner, name)
    doc = inspect.cleandoc(doc) if doc else ""
    if not doc.strip():
        return ["GL08 no docstring"]
    out = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            parsed = numpydoc_docscrape.NumpyDocString(doc)
        except Exception as e:          # numpydoc cannot parse it at all
            return [f"GL06 unparsable: {e}"]
    out += [f"GL06 {w.message}" for w in caught if "section" in str(w.message).lower()]
    if not "".join(parsed["Summary"]).strip():
        out.append("SS01 no summary")
    documented = _documented(parsed["Parameters"]) + _documented(parsed["Other Parameters"])
    if inspect.isclass(obj):
        documented_any = documented + _documented(parsed["Attributes"])
    else:
        documented_any = documented
    sig = _signature_parameters(obj, method=owner is not None)
    bare = {s.lstrip("*") for s in sig}
    missing = [p for p in sig if p not in documented_any and p.lstrip("*") not in
               {d.lstrip("*") for d in documented_any}]
    if missing:
        out.append(f"PR01 not documented: {', '.join(missing)}")
    if sig or documented:
        extra = [d for d in documented if d.lstrip("*") not in bare and not d.startswith("_")]
        if extra:
            out.append(f"PR02 documented but not in the signature: {', '.join(extra)}")
    return out


def _all():
    for modname in _public_modules():
        for qualname, obj, owner in _definitions(modname):
            yield modname, qualname, obj, owner


def _failures():
    out = {}
    for modname, qualname, obj, owner in _all():
        name = qualname.rsplit(".", 1)[-1]
        p = problems(obj, owner, name)
        if p:
            out[qualname] = (modname, p)
    return out


@pytest.fixture(scope="module")
def failures():
    return _failures()


def test_every_public_definition_outside_the_pending_list_has_a_numpydoc_docstring(failures):
    bad = [f"{q}: {'; '.join(p)}" for q, (m, p) in failures.items() if m not in PENDING]
    assert not bad, "docstrings that do not document their signature:\n" + "\n".join(bad)


def test_the_pending_list_names_only_modules_that_still_fail(failures):
    failing_modules = {m for m, _ in failures.values()}
    stale = sorted(set(PENDING) - failing_modules)
    assert not stale, f"these modules pass now; remove them from PENDING: {stale}"


def test_the_check_finds_an_undocumented_and_an_invented_parameter():
    """The checker itself: a parameter dropped from a docstring and one documented that
    the function does not take are both found (the test can fail)."""
    def f(rho, sigma, *, w0=None):
        """Summary.

        Parameters
        ----------
        rho : float
            Weight.
        tau : float
            Not a parameter of f.
        w0 : float, optional
            rad/s.
        """
    found = problems(f)
    assert any(p.startswith("PR01") and "sigma" in p for p in found), found
    assert any(p.startswith("PR02") and "tau" in p for p in found), found

    class C:
        """A dataclass-like class whose fields are under Attributes.

        Attributes
        ----------
        h, q : ndarray
            Polynomials.
        """

        def __init__(self, h, q, k):
            pass
    assert problems(C) == ["PR01 not documented: k"]


def test_the_public_api_of_the_issue_is_covered_not_pending():
    """The names of twodof's top level, the library functions behind the commands, the
    kind and robot base classes and the registered kinds are not in the pending list."""
    required = {"twodof.design", "twodof.analysis", "twodof.pid", "twodof.tf",
                "twodof.errors", "twodof.linearize", "twodof.control.digitize",
                "twodof.control.kinds.base", "twodof.control.kinds.pd",
                "twodof.control.kinds.pid", "twodof.control.kinds.polynomial",
                "twodof.control.kinds.cascade", "twodof.robots", "twodof.robots.base",
                "twodof.robots.registry", "twodof.robots.planar2", "twodof.robots.scara4",
                "twodof.robots.tv2", "twodof.robots.chain", "twodof.robots.flexible",
                "twodof.robots.urdf", "twodof.ctrlfile", "twodof.export.c",
                "twodof.runtime.log", "twodof.sweep.spec", "twodof.sweep.run",
                "twodof.identify.pipeline", "twodof.identify.excitation",
                # the library behind the commands
                "twodof.cli", "twodof.designer", "twodof.robot_design", "twodof.sim.scenario",
                "twodof.sim.scenario_spec", "twodof.sim.scenario_file", "twodof.sim.results",
                "twodof.runtime.run", "twodof.runtime.loop", "twodof.runtime.session",
                "twodof.control.cascade", "twodof.control.kinds.tdof", "twodof.report",
                "twodof.report.sections", "twodof.tune.model", "twodof.tune.page",
                "twodof.tune.server", "twodof.warm"}
    assert not required & set(PENDING_INTERNAL)
