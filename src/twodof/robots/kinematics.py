"""Denavit–Hartenberg forward kinematics (standard convention, [AS86])."""

from __future__ import annotations

import numpy as np

__all__ = ["dh_transform", "dh_chain"]


def dh_transform(alpha, a, d, theta) -> np.ndarray:
    """A_i = Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α), shape (..., 4, 4). Angles rad, lengths m.

    Parameters
    ----------
    alpha, a, d, theta : array_like
        The DH parameters: rad, m, m, rad (broadcast together).

    Returns
    -------
    ndarray, shape (..., 4, 4)

    References
    ----------
    Denavit and Hartenberg (1955); Bisso (1999), Table A.1.
    """
    alpha, a, d, theta = np.broadcast_arrays(*(np.asarray(x, float) for x in (alpha, a, d, theta)))
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    z, o = np.zeros_like(ct), np.ones_like(ct)
    rows = [[ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [z, sa, ca, d],
            [z, z, z, o]]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def dh_chain(table) -> np.ndarray:
    """T_0^n = A_1 A_2 … A_n for rows (alpha, a, d, theta) of a DH table.

    Parameters
    ----------
    table : iterable of (alpha, a, d, theta)
        The DH rows, base to tip.

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    T = None
    for alpha, a, d, theta in table:
        A = dh_transform(alpha, a, d, theta)
        T = A if T is None else T @ A
    return T
