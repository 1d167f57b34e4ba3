"""Uncertainty sets: a sweep file (TOML), its parameter distributions and its samples.

A sweep names a scenario, the controllers to compare, and the uncertain parameters of
the simulated ("real") plant, each with a distribution::

    scenario = "planar-rigid"          # a shipped name, or a path relative to this file
    controllers = ["2dof", "pd", "pid"]
    samples = 1024                     # plus the 2^d corners of the box
    sampling = "sobol"                 # "sobol", "lhs", "random" or "grid"
    seed = 2026
    chunk = 256                        # variants per task (bounds the memory)

    [parameters.m1]                    # a robot parameter of the plant
    uniform = [0.4, 0.5]               # absolute range (kg)
    [parameters.m2]
    relative = [-0.2, 0.2]             # +-20 % of the scenario's value, uniform
    [parameters.J1]
    normal = [5.0, 0.3]                # mean, standard deviation ...
    truncate = [4.0, 6.0]              # ... truncated (needed where a value must be >= 0)
    [parameters."event1.mL"]           # a value of the scenario's first [[events]] table
    values = [0.0, 0.6, 2.0]           # discrete, equally likely
    [parameters."event2.torque"]       # a disturbance, the same on every joint (N m)
    uniform = [0.0, 10.0]

    [requirements]                     # what "within requirements" means in the summary
    max_abs_e = 0.05                   # rad (or m), every joint, over the run
    ss_end = 1e-4                      # rad, every joint, final window
    peak_u = 200.0                     # N m, every joint

The samples are unit-cube points of scipy.stats.qmc (Sobol or Latin hypercube, seeded;
or a full grid of ``points`` per parameter) mapped through each distribution's quantile
function, after the corners of the box (every combination of each parameter's smallest
and largest value). The same file and seed give the same variants, in the same order.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import tomllib
import warnings
from dataclasses import dataclass, replace
from decimal import Decimal
from importlib import resources
from pathlib import Path

import numpy as np
from scipy.stats import qmc, truncnorm

from .. import __version__
from .._io import read_limited
from .._tables import TableReader
from .._text import LIMITS_TEXT, within_limits
from ..errors import TwoDOFError
from ..sim.scenario import ScenarioError, build_plant, load_scenario, shipped_text

__all__ = ["SweepError", "Parameter", "SweepSpec", "load_sweep", "variant_scenario", "meets",
           "variant_of", "REQUIREMENTS", "SAMPLINGS"]

MAX_BYTES = 1_000_000
SAMPLINGS = ("sobol", "lhs", "random", "grid")
#: requirement -> (metric column prefix, what it bounds)
REQUIREMENTS = {"max_abs_e": "largest |e| over the run", "ss_end": "|e| in the final window",
                "peak_u": "peak |u|"}
#: more variants than this in one sweep are refused (the manifest and summary are in memory)
MAX_VARIANTS = 10_000_000
#: more chunks than this are refused: the manifest records each chunk's hash and is
#: rewritten once per chunk
MAX_CHUNKS = 10_000
#: variants whose plants are checked at once (bounded memory for any sweep size)
CHECK_BLOCK = 4096


class SweepError(TwoDOFError, ValueError):
    """A sweep file is malformed or asks for something that cannot be run."""


@dataclass(frozen=True)
class Parameter:
    """One uncertain parameter: its name (a robot parameter, or ``event<i>.<key>``) and
    its distribution: "uniform" (lo, hi), "normal" (mean, std, truncated to lo..hi) or
    "values" (a discrete set).

    Parameters
    ----------
    name : str
        The parameter.
    dist : {"uniform", "normal", "values"}
        The distribution.
    lo, hi : float
        The range (a normal's truncation).
    mean, std : float
        A normal's.
    values : tuple of float
        A discrete set's values.
    points : int
        Grid points for ``sampling = "grid"``.
    """

    name: str
    dist: str
    lo: float
    hi: float
    mean: float = math.nan
    std: float = math.nan
    values: tuple = ()
    points: int = 0             #: grid sampling: points on this axis

    def quantile(self, u: np.ndarray) -> np.ndarray:
        """The values at unit-interval points u (the distribution's quantile function).

        Parameters
        ----------
        u : ndarray
            Points in [0, 1].

        Returns
        -------
        ndarray
        """
        if self.dist == "uniform":
            # u = 1 is the upper corner itself (lo + (hi − lo) may miss it by an ulp)
            return np.where(u >= 1.0, self.hi, self.lo + u * (self.hi - self.lo))
        if self.dist == "values":
            v = np.asarray(self.values, float)
            return v[np.minimum((u * v.size).astype(int), v.size - 1)]
        a, b = (self.lo - self.mean) / self.std, (self.hi - self.mean) / self.std
        return truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std)

    def grid(self) -> np.ndarray:
        """The values of a full grid: `points` from lo to hi, or the discrete set."""
        if self.dist == "values":
            return np.asarray(self.values, float)
        return self.quantile(np.linspace(0.0, 1.0, self.points))


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file.

    Parameters
    ----------
    origin : str
        The file it came from.
    scenario : str
        The scenario (a shipped name or a resolved path).
    controllers : tuple of str
        The scenario's controller entries to compare.
    parameters : tuple of Parameter
        The uncertain parameters.
    samples : int
        Sampled variants (besides the corners).
    sampling : {"sobol", "lhs", "random", "grid"}
        How they are drawn.
    seed : int
        The generator's seed.
    chunk : int
        Variants per chunk.
    corners : bool
        Whether the 2^d corners of the box come first.
    requirements : dict
        Metric -> bound (:data:`REQUIREMENTS`).
    text, scenario_text : str
        The sweep file's and the scenario file's text (hashed into the sweep's digest).
    joints : tuple of str
        The plant's joint names.
    """

    origin: str
    scenario: str                  #: a shipped name or an absolute path
    controllers: tuple
    parameters: tuple              #: Parameter, in file order
    samples: int
    sampling: str
    seed: int
    chunk: int
    corners: bool
    requirements: dict             #: name -> bound (rad, m, N m)
    text: str                      #: the file as read (kept in the manifest)
    scenario_text: str = ""        #: the scenario file as read (part of the digest)
    joints: tuple = ()             #: the plant's joint names (the metric columns')

    @property
    def names(self) -> tuple:
        """The parameters' names, in the file's order."""
        return tuple(p.name for p in self.parameters)

    @property
    def digest(self) -> str:
        """What makes two sweeps the same: the sweep file's content, the scenario's (a
        changed scenario is another sweep, never resumed into this one's results) and
        the twodof version (another engine may give other numbers)."""
        canon = json.dumps(tomllib.loads(self.text), sort_keys=True, default=str)
        h = hashlib.sha256(canon.encode())
        h.update(b"\0" + self.scenario_text.encode() + b"\0" + __version__.encode())
        return h.hexdigest()

    def _corners(self) -> int:
        return 2 ** len(self.parameters) if self.corners else 0

    def unit_points(self, lo: int = 0, hi: int | None = None) -> np.ndarray:
        """(hi - lo, d) points of the unit cube of variants lo..hi-1: corners first, then
        the samples. Generated for that range only (Sobol fast-forwarded, the random
        stream advanced, the grid indexed), so a chunk's memory is the chunk's; a Latin
        hypercube is one design of all samples, made once per process and sliced.

        Parameters
        ----------
        lo, hi : int
            Variant range (hi default: all).

        Returns
        -------
        ndarray, shape (hi - lo, d)
        """
        d = len(self.parameters)
        hi = self.n_variants if hi is None else min(hi, self.n_variants)
        nc = self._corners()
        parts = []
        if lo < nc:
            k = np.arange(lo, min(hi, nc))
            parts.append(((k[:, None] >> np.arange(d - 1, -1, -1)) & 1).astype(float))
        b0, b1 = max(lo - nc, 0), max(hi - nc, 0)
        if b1 > b0:
            parts.append(self._body(b0, b1, d))
        return np.vstack(parts) if parts else np.zeros((0, d))

    def _body(self, b0, b1, d):
        m = b1 - b0
        if self.sampling == "grid":
            axes = [np.linspace(0.0, 1.0, p.points) if p.dist != "values" else
                    (np.arange(len(p.values)) + 0.5) / len(p.values) for p in self.parameters]
            idx = np.unravel_index(np.arange(b0, b1), tuple(a.size for a in axes))
            return np.column_stack([a[i] for a, i in zip(axes, idx)]).reshape(m, d)
        if self.sampling == "sobol":
            eng = qmc.Sobol(d, scramble=True, seed=self.seed)
            if b0:
                eng.fast_forward(b0)
            with warnings.catch_warnings():     # balance needs 2^m points; any n is kept
                warnings.simplefilter("ignore", UserWarning)
                return eng.random(m)
        if self.sampling == "lhs":
            return _lhs(d, self.samples, self.seed)[b0:b1]
        rng = np.random.default_rng(self.seed)
        rng.bit_generator.advance(b0 * d)        # one 64-bit draw per float
        return rng.random((m, d))

    @property
    def n_variants(self) -> int:
        """Corners plus samples."""
        d = len(self.parameters)
        body = (math.prod(p.points if p.dist != "values" else len(p.values)
                          for p in self.parameters) if self.sampling == "grid" else self.samples)
        return body + (2 ** d if self.corners else 0)

    def values(self, lo: int = 0, hi: int | None = None) -> dict:
        """{parameter: values (hi - lo,)} of variants lo..hi-1.

        Parameters
        ----------
        lo, hi : int
            Variant range (hi default: all).

        Returns
        -------
        dict
        """
        u = self.unit_points(lo, hi)
        return {p.name: p.quantile(u[:, i]) for i, p in enumerate(self.parameters)}

    @property
    def n_chunks(self) -> int:
        """Chunks of `chunk` variants (the last may be shorter)."""
        return -(-self.n_variants // self.chunk)


@functools.lru_cache(maxsize=4)
def _lhs(d, n, seed):
    out = qmc.LatinHypercube(d, seed=seed).random(n)
    out.setflags(write=False)
    return out


def _parameter(name, table, origin, base) -> Parameter:
    """One [parameters.<name>] table; `base` is the scenario's value (relative ranges)."""
    r = TableReader(table, f"[parameters.{name}]", origin, SweepError)
    given = [k for k in ("uniform", "relative", "normal", "values") if r.has(k)]
    if len(given) != 1:
        raise SweepError(f"{origin}: [parameters.{name}] needs exactly one of uniform, "
                         f"relative, normal, values (got {', '.join(given) or 'none'})")
    how = given[0]
    points = _whole(r, "points", 5, 1)

    def limited(key, values):
        for v in np.atleast_1d(values).tolist():
            if not within_limits(v):
                raise SweepError(f"{origin}: [parameters.{name}] {key}: {v:g} is outside "
                                 f"{LIMITS_TEXT} (the command line's limits for numbers)")
        return values
    if how in ("uniform", "relative"):
        lo, hi = limited(how, r.numbers(how, 2, scalar=False))
        if how == "relative":
            if base is None:
                raise SweepError(f"{origin}: [parameters.{name}] relative needs a scalar "
                                 "value in the scenario to be relative to")
            # in decimal: 19.5 and +10 % give the 21.45 the file means, not 21.450000000000003
            lo, hi = (float(Decimal(repr(float(base))) * (1 + Decimal(repr(float(x)))))
                      for x in (lo, hi))
            lo, hi = limited(how, (min(lo, hi), max(lo, hi)))
        if not lo < hi:
            raise SweepError(f"{origin}: [parameters.{name}] {how}: an empty range "
                             f"[{lo:g}, {hi:g}]")
        p = Parameter(name, "uniform", float(lo), float(hi), points=points)
    elif how == "normal":
        mean, std = limited("normal", r.numbers("normal", 2, scalar=False))
        if std <= 0:
            raise SweepError(f"{origin}: [parameters.{name}] normal: the standard deviation "
                             f"must be > 0, got {std:g}")
        lo, hi = limited("truncate", r.numbers("truncate", 2, scalar=False)) \
            if r.has("truncate") else (-math.inf, math.inf)
        if not lo < hi:
            raise SweepError(f"{origin}: [parameters.{name}] truncate: an empty range")
        p = Parameter(name, "normal", float(lo), float(hi), float(mean), float(std),
                      points=points)
    else:
        v = limited("values", r.numbers("values", scalar=False))
        if v.size < 1:
            raise SweepError(f"{origin}: [parameters.{name}] values: none given")
        p = Parameter(name, "values", float(v.min()), float(v.max()), values=tuple(v.tolist()))
    r.done()
    return p


def _base_value(scn, name):
    """The scenario's value of a parameter (robot parameter or event value), or a
    SweepError naming what is unknown."""
    if name.startswith("event"):
        head, _, key = name.partition(".")
        try:
            i = int(head[5:]) - 1
        except ValueError:
            i = -1
        if not 0 <= i < len(scn.events) or not key:
            raise SweepError(f"unknown parameter {name!r}: event parameters are "
                             f"event<i>.<key>, i = 1..{len(scn.events)} (the scenario's "
                             "[[events]] in order)")
        ev = scn.events[i]
        if key not in ev.values:
            raise SweepError(f"unknown parameter {name!r}: event {i + 1} ({ev.label}) has "
                             f"{', '.join(ev.values) or 'no values'}")
        v = np.asarray(ev.values[key], float)
        return float(v.flat[0]) if v.size and np.all(v == v.flat[0]) else None
    plant = build_plant(scn)
    params = getattr(plant, "rigid", plant).params
    if name not in params:
        raise SweepError(f"unknown parameter {name!r}; the plant {plant.name} has "
                         f"{', '.join(sorted(params))}, and events event1..event"
                         f"{len(scn.events)}")
    v = params[name]
    return float(v) if np.ndim(v) == 0 else None


def variant_scenario(scn, values: dict):
    """(scenario with its event values replaced, robot parameters) for one variant or a
    batch: `values` maps parameter names to scalars or arrays (B,).

    Parameters
    ----------
    scn : Scenario
        The sweep's scenario.
    values : dict
        Parameter name -> value or array (B,).

    Returns
    -------
    scenario : Scenario
    params : dict
        The robot parameters to apply.

    Raises
    ------
    SweepError
        A name that is neither a robot parameter nor an event value of the scenario.
    """
    robot, events = {}, list(scn.events)
    for name, v in values.items():
        if name.startswith("event"):
            head, _, key = name.partition(".")
            i = int(head[5:]) - 1
            ev = events[i]
            v = np.asarray(v, float)
            old = np.asarray(ev.values[key], float)
            if old.ndim == 1 and v.ndim <= 1:          # one value for every joint
                v = np.multiply.outer(v, np.ones(old.size)) if v.ndim else np.full(old.size, v)
            events[i] = replace(ev, values={**ev.values, key: v})
        else:
            robot[name] = v
    return replace(scn, events=tuple(events)), robot


def _whole(r, key, default, least):
    """A whole number >= least (a sample count, a seed, a chunk size)."""
    v = r.number(key, float(default))
    if v != int(v) or v < least:
        raise SweepError(f"{r.origin}: {key} must be a whole number >= {least}, got {v!r}")
    return int(v)


def variant_of(scn, values: dict, origin: str = "params"):
    """(scenario, robot parameters, tag) of one variant named by its parameters (robot
    parameters and event values, as a sweep names them: "m1", "event2.torque"): each
    name checked against the scenario, the variant's plant built (so a non-physical one
    is refused before anything is written), and a short tag of the values (for a
    folder name).

    What ``twodof simulate --params`` runs: one variant of a sweep, named as the sweep
    names it.

    Parameters
    ----------
    scn : Scenario
        The scenario.
    values : dict
        Parameter name -> its value: a robot parameter of the simulated plant (e.g.
        "m1", kg) or an event value ``event<i>.<key>`` (e.g. "event2.torque", N m;
        i = 1.. in the scenario's [[events]] order), in the units of the scenario.
    origin : str
        What error messages name as the values' source (e.g. "--params").

    Returns
    -------
    scenario : Scenario
        The scenario with the event values replaced.
    params : dict
        The robot parameters to apply to its plant (``with_params``).
    tag : str
        The first 10 hex digits of the SHA-256 of the sorted name=value pairs.

    Raises
    ------
    SweepError
        An unknown parameter or event value, an event value the event refuses (a
        negative payload), or a variant plant that is not physical (the first line of
        the plant's reason).
    """
    for name, x in values.items():
        _base_value(scn, name)
        if name.startswith("event"):
            _check_event_value(scn, name, x, origin)
    v_scn, robot = variant_scenario(scn, values)
    try:
        build_plant(v_scn).with_params(**robot)
    except TwoDOFError as e:
        raise SweepError(f"{origin}: {str(e).splitlines()[0]}") from None
    tag = hashlib.sha256(",".join(f"{k}={v!r}" for k, v in sorted(values.items())).encode()
                         ).hexdigest()[:10]
    return v_scn, robot, tag


def _check_event_value(scn, name, end, origin):
    """An event value the distribution reaches must be one the event accepts on the plant
    (no negative payload)."""
    scn_v, _ = variant_scenario(scn, {name: end})
    i = int(name.partition(".")[0][5:]) - 1
    plant = build_plant(scn_v)
    try:
        scn_v.events[i].apply(plant, np.zeros((plant.n,)))
    except TwoDOFError as e:
        raise SweepError(f"{origin}: [parameters.{name}] reaches {end:g}, which event {i + 1} "
                         f"refuses: {str(e).splitlines()[0].split(', got')[0]}") from None


def _check_support(scn, params, origin):
    """Every value a distribution can reach must be a valid plant (no negative mass) or a
    valid event value."""
    plant = build_plant(scn)
    for p in params:
        if p.name.startswith("event"):
            for end in (p.lo, p.hi):
                if not math.isfinite(end):
                    raise SweepError(f"{origin}: [parameters.{p.name}] the normal distribution "
                                     "is unbounded: give truncate = [low, high]")
                _check_event_value(scn, p.name, end, origin)
            continue
        for end in (p.lo, p.hi):
            if not math.isfinite(end) and p.name not in getattr(plant, "rigid",
                                                                plant).SIGNED:
                raise SweepError(f"{origin}: [parameters.{p.name}] the normal distribution "
                                 "reaches negative values: give truncate = [low, high]")
            if math.isfinite(end):
                try:
                    plant.with_params(**{p.name: end})
                except TwoDOFError as e:
                    raise SweepError(f"{origin}: [parameters.{p.name}] reaches {end:g}, "
                                     f"which the plant refuses: {str(e).splitlines()[0]}") \
                        from None


def scn_joints(scn) -> tuple:
    """The joint names of a scenario's plant (those of the metric columns).

    Parameters
    ----------
    scn : Scenario
        A scenario.

    Returns
    -------
    tuple of str
    """
    return tuple(build_plant(scn).joint_names)


def _check_physical(spec, scn, origin):
    """Every corner of the robot parameters' box and every variant of the sweep is a
    physical plant: the robot's own validation (no negative mass or length; a chain's
    links of positive mass with an inertia positive definite and within the triangle
    inequality) on the whole combination, and its mass matrix H(q0) at the scenario's
    initial configuration positive definite. Checked CHECK_BLOCK plants at a time.

    The corners catch what the ends alone do not (two inertias each fine, too small
    together); the variants are checked too, since not every condition is convex in the
    parameters (H depends on the lengths)."""
    robot = [(i, p) for i, p in enumerate(spec.parameters) if not p.name.startswith("event")]
    if not robot:
        return
    plant = build_plant(scn)
    rigid = getattr(plant, "rigid", plant)
    q0 = np.zeros(rigid.n) if scn.q0 is None else np.asarray(scn.q0, float)
    # the corners: an unbounded end (a normal without truncate, on a signed parameter)
    # is taken at the mean; the variants below still have their sampled values
    ends = [(p.lo, p.hi) if math.isfinite(p.lo) and math.isfinite(p.hi) else
            (p.mean, p.mean) for _, p in robot]
    d = len(robot)
    for b0 in range(0, 2 ** d, CHECK_BLOCK):
        k = np.arange(b0, min(b0 + CHECK_BLOCK, 2 ** d))
        bits = (k[:, None] >> np.arange(d - 1, -1, -1)) & 1
        vals = {p.name: np.where(bits[:, j] == 1, ends[j][1], ends[j][0])
                for j, (_, p) in enumerate(robot)}
        _check_plants(rigid, q0, vals, lambda m: f"{origin}: the corner "
                      f"{_named(vals, m)} of the box")
    for b0 in range(0, spec.n_variants, CHECK_BLOCK):
        b1 = min(b0 + CHECK_BLOCK, spec.n_variants)
        u = spec.unit_points(b0, b1)
        vals = {p.name: p.quantile(u[:, i]) for i, p in robot}
        _check_plants(rigid, q0, vals, lambda m: f"{origin}: variant {b0 + m} "
                      f"({_named(vals, m)})")


def _named(vals, m) -> str:
    return ", ".join(f"{k}={float(v[m]):.6g}" for k, v in vals.items())


def _check_plants(rigid, q0, vals, where):
    """The robots `rigid` with the batch `vals`, each a physical plant, or a SweepError
    naming the first that is not (`where(member)` says which)."""
    n = len(next(iter(vals.values())))
    try:
        batch = rigid.with_params(**vals)
    except TwoDOFError:
        for m in range(n):             # which member: one at a time, on the error path only
            try:
                rigid.with_params(**{k: float(v[m]) for k, v in vals.items()})
            except TwoDOFError as e:
                raise SweepError(f"{where(m)} is not a physical plant: "
                                 f"{str(e).splitlines()[0]}") from None
        raise
    H = np.broadcast_to(batch.mass_matrix(q0), (n, rigid.n, rigid.n))
    with np.errstate(all="ignore"):
        ev = np.linalg.eigvalsh(H)
    # positive definite to working precision: the least eigenvalue above 1e-12 of the
    # largest (a link without inertia gives an exact 0)
    bad = ~(ev[:, 0] > 1e-12 * np.maximum(np.abs(ev[:, -1]), np.finfo(float).tiny))
    if bad.any():
        m = int(np.argmax(bad))
        raise SweepError(f"{where(m)} is not a physical plant: its mass matrix H(q0) is not "
                         f"positive definite (eigenvalues "
                         f"{', '.join(f'{e:.3g}' for e in ev[m])})")


def shipped() -> list:
    """Names of the shipped sweep files (over the dissertation's scenarios)."""
    d = resources.files("twodof").joinpath("sweeps")
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def load_sweep(path) -> SweepSpec:
    """Read and check a sweep file (see the module docstring), or a shipped one by name.

    Parameters
    ----------
    path : str or Path
        A sweep file, or a shipped sweep's name ("planar-rigid", "scara-regulation").

    Returns
    -------
    SweepSpec

    Raises
    ------
    SweepError
        The file cannot be read, fails a check (unknown keys, a distribution out of range,
        a corner or variant that is not a physical plant), or names an unknown scenario.
    """
    if isinstance(path, str) and path in shipped() and not Path(path).exists():
        text = resources.files("twodof").joinpath("sweeps", f"{path}.toml").read_text()
        origin, base = f"sweep {path!r}", Path(".")
    else:
        path = Path(path)
        text = read_limited(path, MAX_BYTES, SweepError)
        origin, base = str(path), path.parent
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{origin}: not valid TOML: {str(e).splitlines()[0]}") from None
    r = TableReader(data, "the top level", origin, SweepError)
    scen = r.string("scenario")
    scen_ref = str((base / scen).resolve()) if scen.endswith(".toml") else scen
    try:
        scn = load_scenario(scen_ref)
    except ScenarioError as e:
        raise SweepError(f"{origin}: scenario: {str(e).splitlines()[0]}") from None
    scen_text = read_limited(scen_ref, MAX_BYTES, SweepError) if scen.endswith(".toml") \
        else shipped_text(scen)
    ctrls = r.get("controllers", list(scn.controllers))
    if not isinstance(ctrls, list) or not ctrls or not all(isinstance(c, str) for c in ctrls):
        raise SweepError(f"{origin}: controllers must be a list of names")
    if len(set(ctrls)) != len(ctrls):
        raise SweepError(f"{origin}: controllers: each at most once, got {ctrls}")
    for c in ctrls:
        if c not in scn.controllers:
            raise SweepError(f"{origin}: controllers: {scn.origin} has no controller {c!r} "
                             f"(it has {', '.join(scn.controllers)})")
    sampling = r.string("sampling", "sobol", choices=SAMPLINGS)
    if sampling != "grid" and not r.has("samples"):
        raise SweepError(f"{origin}: missing key 'samples' in the top level")
    samples = _whole(r, "samples", 0, 0)
    seed = _whole(r, "seed", 0, 0)
    chunk = _whole(r, "chunk", 256, 1)
    corners = r.get("corners", True)
    if not isinstance(corners, bool):
        raise SweepError(f"{origin}: corners must be true or false")
    ptab = r.get("parameters")
    if not isinstance(ptab, dict) or not ptab:
        raise SweepError(f"{origin}: [parameters] names no uncertain parameter")
    params = []
    for name, table in ptab.items():
        try:
            base = _base_value(scn, name)
        except SweepError as e:
            raise SweepError(f"{origin}: [parameters.{name}] {e}") from None
        params.append(_parameter(name, table, origin, base))
    if len(params) > 20:
        raise SweepError(f"{origin}: {len(params)} parameters; at most 20 (2^d corners)")
    rq = TableReader(r.get("requirements", {}), "[requirements]", origin, SweepError)
    req = {k: rq.number(k, positive=True) for k in REQUIREMENTS if rq.has(k)}
    for k, v in req.items():
        if not within_limits(v):
            raise SweepError(f"{origin}: [requirements] {k}: {v:g} is outside {LIMITS_TEXT} "
                             "(the command line's limits for numbers)")
    rq.done()
    r.done()
    spec = SweepSpec(origin=origin, scenario=scen_ref, controllers=tuple(ctrls),
                     parameters=tuple(params), samples=int(samples), sampling=sampling,
                     seed=int(seed), chunk=int(chunk), corners=corners, requirements=req,
                     text=text, scenario_text=scen_text, joints=tuple(scn_joints(scn)))
    if spec.n_variants < 1:
        raise SweepError(f"{origin}: no variant to run (samples = 0 and no corners)")
    if spec.n_variants > MAX_VARIANTS:
        raise SweepError(f"{origin}: {spec.n_variants} variants, more than {MAX_VARIANTS}")
    if spec.n_chunks > MAX_CHUNKS:
        raise SweepError(f"{origin}: {spec.n_variants} variants in chunks of {spec.chunk} are "
                         f"{spec.n_chunks} chunks, more than {MAX_CHUNKS}: give a larger chunk")
    _check_support(scn, params, origin)
    _check_physical(spec, scn, origin)
    return spec


def meets(cols, joints, requirements) -> np.ndarray:
    """Per row of a results table: stable and every joint's metric within the sweep's
    requirements (a NaN metric, a diverged run, meets none).

    Parameters
    ----------
    cols : dict
        Column name -> array.
    joints : sequence of str
        Joint names.
    requirements : dict
        Metric -> bound.

    Returns
    -------
    ndarray of bool
    """
    ok = cols["stable"].copy()
    for req, bound in requirements.items():
        for jn in joints:
            v = cols[f"{req}.{jn}"]
            ok &= np.nan_to_num(v, nan=math.inf) <= bound
    return ok
