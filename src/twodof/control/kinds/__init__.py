"""Controller kinds, registered: see :mod:`twodof.control.kinds.base`.

Built in: "2dof" (chapter 3), "pd", "pid" (the baselines), "polynomial" (any
u = (q r − h y)/k) and "cascade-2dof", "cascade-pd" (chapter 5). A kind of
your own is one module like these: subclass :class:`ControllerKind`, fill
in what it offers, and :func:`register` an instance.
"""

from .base import (ControllerKind, ControllerKindError, DigitalController, get, names, of,
                   per_joint, per_joint_names, register)
from . import polynomial, tdof, pd, pid, cascade  # noqa: E402,F401  (register the built-ins)

__all__ = ["ControllerKind", "ControllerKindError", "register", "get", "names", "of",
           "per_joint_names", "per_joint", "DigitalController"]
