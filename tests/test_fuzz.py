"""A seeded fuzzer over every file twodof reads (issue 9): each shipped scenario, sweep
file and controller files of every kind, mutated — keys deleted, types swapped, NaN, inf,
huge and negative numbers, arrays of the wrong length, unknown keys, broken TOML,
binary junk — and run through the command line. Every outcome must be exit 0 or
one line with exit 2: no traceback, no internal error, no hang, no crash.

300 mutants by default (~1 min); TWODOF_FUZZ=N for more. The scenario step limit is
lowered to 2e5 for the fuzzer so that a mutated duration/dt costs seconds, not
minutes: the limit itself is tested elsewhere.
"""

import json
import math
import os
import random
import tomllib

import pytest

import twodof
from twodof.cli import main
from twodof.ctrlfile import dumps
from twodof.control.digitize import digital_pd, digital_pid, discretize
from twodof.sim import scenario as scenario_module

N = int(os.environ.get("TWODOF_FUZZ", "300"))


# ------------------------------------------------------------------ a TOML writer for mutants

def _val(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf") \
            if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_val(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(d, prefix=""):
    lines, subs, arrays = [], [], []
    for k, v in d.items():
        key = json.dumps(k)
        if isinstance(v, dict):
            subs.append((f"{prefix}{key}", v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((f"{prefix}{key}", v))
        else:
            lines.append(f"{key} = {_val(v)}")
    out = "\n".join(lines) + "\n"
    for name, v in subs:
        out += f"\n[{name}]\n" + to_toml(v, name + ".")
    for name, items in arrays:
        for it in items:
            out += f"\n[[{name}]]\n" + "\n".join(f"{json.dumps(k)} = {_val(x)}"
                                              for k, x in it.items()) + "\n"
    return out


# ------------------------------------------------------------------ mutations

def _paths(d, path=()):
    """Every (path, value) leaf and table of a parsed TOML document."""
    for k, v in d.items():
        yield path + (k,), v
        if isinstance(v, dict):
            yield from _paths(v, path + (k,))
        elif isinstance(v, list):
            for i, x in enumerate(v):
                if isinstance(x, dict):
                    yield from _paths(x, path + (k, i))


def _get_parent(d, path):
    for p in path[:-1]:
        d = d[p]
    return d


NASTY = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -1.0, 0.0, 0, -7, 2**63,
         "x", "", "../../etc/passwd", "tustin */ #error\n", True, [], [1.0] * 5000, {},
         [math.nan], [[1.0]], {"a": 1}]


def mutate(text: str, rng: random.Random) -> str:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        data = None
    r = rng.random()
    if data is None or r < 0.12:                       # text-level damage
        how = rng.randrange(4)
        if how == 0:
            return text[:rng.randrange(len(text))]
        if how == 1:
            i = rng.randrange(len(text))
            return text[:i] + rng.choice(["[", "]", "=", '"', "\x00", "\n[[", "{"]) + text[i:]
        if how == 2:
            return "".join(chr(rng.randrange(1, 256)) for _ in range(rng.randrange(1, 200)))
        return text + "\n" + "a = " + "[" * 2000 + "]" * 2000 + "\n"
    leaves = list(_paths(data))
    path, value = rng.choice(leaves)
    parent = _get_parent(data, path)
    key = path[-1]
    if r < 0.3:
        del parent[key]
    elif r < 0.45:
        parent[f"unknown_{rng.randrange(100)}"] = rng.choice(NASTY)
    elif r < 0.6 and isinstance(value, list) and value:
        if rng.random() < 0.5:
            parent[key] = value[:-1]
        else:
            parent[key] = value + [value[-1]]
    else:
        parent[key] = rng.choice(NASTY)
    try:
        return to_toml(data)
    except TypeError:
        return text


# ------------------------------------------------------------------ the targets

def _controller_files():
    c = twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4)
    return {"2dof.toml": dumps(c), "2dof-digital.toml": dumps(discretize(c, 1e-3)),
            "pd.toml": dumps(twodof.PD(2000, 200)),
            "pid.toml": dumps(twodof.PID(2000, 1000, 200, N=5)),
            "pd-digital.toml": dumps(digital_pd(4000, 100, 1e-3)),
            "pid-digital.toml": dumps(digital_pid(4000, 800, 60, 3, 1e-3))}


def _scenarios():
    d = scenario_module._pkg_dir()
    return {name + ".toml": d.joinpath(name + ".toml").read_text()
            for name in scenario_module.available()}


#: a small sweep over planar-rigid (4 parameters, 2 samples + 16 corners), and the
#: shipped ones: the fuzzer caps a mutant's variants (MAX_VARIANTS) to keep it seconds
SWEEP = """scenario = "planar-rigid"
controllers = ["2dof", "pd"]
samples = 2
sampling = "lhs"
seed = 3
chunk = 9
[parameters.m1]
uniform = [0.4, 0.5]
[parameters.m2]
relative = [-0.2, 0.2]
[parameters."event1.mL"]
values = [0.0, 0.6]
[parameters."event2.torque"]
normal = [5.0, 1.0]
truncate = [0.0, 10.0]
[requirements]
ss_end = 1e-4
max_abs_e = 0.1
"""


def _sweeps():
    """The small sweep and the shipped ones cut to 4 samples without their 2^d corners."""
    import re
    from importlib import resources
    d = resources.files("twodof").joinpath("sweeps")
    small = {p.name: re.sub(r"(?m)^samples = \d+$", "samples = 4\ncorners = false",
                            p.read_text()) for p in d.iterdir() if p.name.endswith(".toml")}
    return {"small.toml": SWEEP, **small}


def _check(argv, capsys, label):
    code = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert "Traceback" not in err and "internal error" not in err, (label, err[-2000:])
    assert code in (0, 2), (label, code, err[-2000:])
    if code == 2:
        errors = [ln for ln in lines if ln.startswith("twodof: error:")]
        assert len(errors) == 1 and lines[-1] == errors[0], (label, err[-2000:])
    return code


@pytest.mark.slow
def test_mutated_files_end_in_exit_0_or_one_line_exit_2(tmp_path, capsys, monkeypatch):
    from twodof.sweep import spec as sweep_spec
    monkeypatch.setattr(scenario_module, "MAX_STEPS", 2 * 10**5)
    monkeypatch.setattr(sweep_spec, "MAX_VARIANTS", 40)
    monkeypatch.chdir(tmp_path)
    rng = random.Random(int(os.environ.get("TWODOF_FUZZ_SEED", "1999")))
    scenarios, ctrls, sweeps = _scenarios(), _controller_files(), _sweeps()
    outcomes = {0: 0, 2: 0}
    for i in range(N):
        if i % 6 == 3:
            name, text = rng.choice(sorted(sweeps.items()))
            p = tmp_path / f"m{i}-{name}"
            p.write_text(mutate(text, rng), errors="surrogateescape")
            code = _check(["sweep", str(p), "--out", str(tmp_path / f"w{i}")], capsys,
                          f"#{i} {name} sweep")
        elif i % 3 == 0:
            name, text = rng.choice(sorted(scenarios.items()))
            p = tmp_path / f"m{i}-{name}"
            p.write_text(mutate(text, rng), errors="surrogateescape")
            code = _check(["simulate", str(p), "--out", str(tmp_path / "r"),
                           "--controller", "all"], capsys, f"#{i} {name}")
        else:
            name, text = rng.choice(sorted(ctrls.items()))
            p = tmp_path / f"m{i}-{name}"
            p.write_text(mutate(text, rng), errors="surrogateescape")
            code = _check(["accept", str(p)], capsys, f"#{i} {name} accept")
            if code == 0:                           # the mutant is a valid controller
                args = ["export", str(p), "--out", str(tmp_path / f"c{i}")] \
                    if "digital" in name else ["discretize", str(p), "--T", "0.001"]
                _check(args, capsys, f"#{i} {name} use")
        outcomes[code] += 1
    # the fuzzer reaches both outcomes: it is not only breaking the TOML
    assert outcomes[2] > N // 3 and outcomes[0] > 10
