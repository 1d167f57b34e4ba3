"""Reading TOML tables field by field, with one-line errors naming the field:
the scenario files and the controller files both use this."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TableReader"]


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
            raise self._err(key, f"must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise self._err(key, f"must be > 0, got {v!r}")
        if nonneg and v < 0:
            raise self._err(key, f"must be >= 0, got {v!r}")
        return float(v)

    def string(self, key, default=..., choices=None):
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        if not isinstance(v, str):
            raise self._err(key, f"must be a string, got {v!r}")
        if choices and v not in choices:
            raise self._err(key, f"must be one of {', '.join(choices)}, got {v!r}")
        return v

    def numbers(self, key, n=None, default=..., nonneg=False, scalar=True):
        """A list of finite numbers (a scalar is repeated n times when `scalar`)."""
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        if scalar and isinstance(v, (int, float)) and not isinstance(v, bool):
            v = [v] * (n or 1)
        if not isinstance(v, list) or not v or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise self._err(key, f"must be a list of numbers, got {v!r}")
        a = np.asarray(v, float)
        if not np.all(np.isfinite(a)):
            raise self._err(key, f"must be finite, got {v!r}")
        if n is not None and a.size != n:
            raise self._err(key, f"needs {n} values (one per joint), got {a.size}")
        if nonneg and np.any(a < 0):
            raise self._err(key, f"must be >= 0, got {v!r}")
        return a

    def strings(self, key, n, default=..., choices=None):
        v = self.get(key, default)
        if v is default and default is not ...:
            return v
        if isinstance(v, str):
            v = [v] * n
        if not isinstance(v, list) or len(v) != n or not all(isinstance(x, str) for x in v):
            raise self._err(key, f"must be a string or a list of {n} strings, got {v!r}")
        if choices:
            for x in v:
                if x not in choices:
                    raise self._err(key, f"must be one of {', '.join(choices)}, got {x!r}")
        return list(v)

    def done(self):
        extra = sorted(set(self.t) - self.used)
        if extra:
            raise self.error(f"{self.origin}: unknown key {extra[0]!r} in {self.where}")
