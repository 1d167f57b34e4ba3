"""Reading TOML tables field by field, with one-line errors naming the field:
the scenario files and the controller files both use this."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TableReader", "MAX_LIST", "per_joint"]

#: the longest list of numbers a file may hold (polynomials of degree 100 are beyond any
#: design here; longer lists are junk or an attack on memory)
MAX_LIST = 101


def _short(v, width=60) -> str:
    """repr(v), cut to `width` characters for one-line messages."""
    r = repr(v)
    return r if len(r) <= width else r[:width - 3] + "..."


def per_joint(value, n: int, name: str, error=ValueError) -> np.ndarray:
    """`value` (a number or a sequence of n) as n floats, one per joint; `error` (an
    exception class, or a callable making one from the message) names `name` otherwise.
    Values are not judged here: what takes them does (ρ ≤ 0, a NaN:
    :func:`twodof.design.lqr_2dof` says so). The one broadcaster of per-joint values:
    scenario tables, the command line, design-robot and the designer use it."""
    try:
        arr = np.atleast_1d(np.asarray(value, float))
    except (TypeError, ValueError):
        raise error(f"{name} must be a number or {n} numbers (one per joint), got "
                    f"{value!r}") from None
    if arr.ndim != 1:
        raise error(f"{name} must be one number or {n} (one per joint), got shape "
                    f"{arr.shape}")
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise error(f"{name} must be one number or {n} (one per joint), got {arr.size}")
    return arr


class TableReader:
    """Typed access to one table of a TOML file, with errors that name the file,
    the table and the key (raised as `error`, a TwoDOFError/ValueError class)."""

    def __init__(self, table, where: str, origin: str, error):
        self.error = error
        if not isinstance(table, dict):
            raise error(f"{origin}: {where} must be a table")
        self.t, self.where, self.origin = table, where, origin
        self.used = set()

    def _err(self, key, msg):
        return self.error(f"{self.origin}: {self.where} {key}: {msg}")

    def has(self, key):
        return key in self.t

    def get(self, key, default=...):
        self.used.add(key)
        if key not in self.t:
            if default is ...:
                raise self.error(f"{self.origin}: missing key {key!r} in {self.where}")
            return default
        return self.t[key]

    def number(self, key, default=..., positive=False, nonneg=False):
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self._err(key, f"must be a finite number, got {_short(v)}")
        if positive and v <= 0:
            raise self._err(key, f"must be > 0, got {v!r}")
        if nonneg and v < 0:
            raise self._err(key, f"must be >= 0, got {v!r}")
        return float(v)

    def boolean(self, key, default=...):
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        if not isinstance(v, bool):
            raise self._err(key, f"must be true or false, got {_short(v)}")
        return v

    def string(self, key, default=..., choices=None):
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        if not isinstance(v, str):
            raise self._err(key, f"must be a string, got {_short(v)}")
        if choices and v not in choices:
            raise self._err(key, f"must be one of {', '.join(choices)}, got {_short(v)}")
        return v

    def numbers(self, key, n=None, default=..., nonneg=False, scalar=True, positive=False,
                infinite=False):
        """A list of finite numbers (a scalar is repeated n times when `scalar`); with
        `infinite`, TOML's inf and -inf are taken too (no bound), never nan."""
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        one = scalar and isinstance(v, (int, float)) and not isinstance(v, bool)
        a = self.numbers_value(key, [v] if one else v, infinite)
        if n is not None:
            # a number stands for every joint; a list has one value per joint
            got = a.size

            def wrong(msg):
                return self._err(key, f"needs {n} values (one per joint), got {got}")
            if not one and got != n:
                raise wrong("")
            a = per_joint(a, n, key, wrong)
        if nonneg and np.any(a < 0):
            raise self._err(key, f"must be >= 0, got {_short(v)}")
        if positive and np.any(a <= 0):
            raise self._err(key, f"must be > 0, got {_short(v)}")
        return a

    def numbers_value(self, key, v, infinite=False):
        """`v` checked to be a non-empty list of finite numbers (at most MAX_LIST; with
        `infinite`, ±inf allowed)."""
        if not isinstance(v, list) or not v or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise self._err(key, f"must be a list of numbers, got {_short(v)}")
        if len(v) > MAX_LIST:
            raise self._err(key, f"has {len(v)} values, more than the {MAX_LIST} accepted")
        a = np.asarray(v, float)
        if np.any(np.isnan(a)) if infinite else not np.all(np.isfinite(a)):
            raise self._err(key, f"must be {'numbers or ±inf' if infinite else 'finite'}, "
                                 f"got {_short(v)}")
        return a

    def strings(self, key, n, default=..., choices=None):
        """n strings (a single string is repeated n times)."""
        v = self.get(key, default)
        if isinstance(v, str):
            v = [v] * n
        if not isinstance(v, list) or len(v) != n or not all(isinstance(x, str) for x in v):
            raise self._err(key, f"must be a string or a list of {n} strings, got {_short(v)}")
        if choices:
            for x in v:
                if x not in choices:
                    raise self._err(key, f"must be one of {', '.join(choices)}, got {_short(x)}")
        return list(v)

    def done(self):
        extra = sorted(set(self.t) - self.used)
        if extra:
            raise self.error(f"{self.origin}: unknown key {extra[0]!r} in {self.where}")
