"""Base parameters: the combinations of θ that joint torques determine [Gau90].

Many standard parameters never enter the dynamics (a link turning about a vertical axis
shows no first moment along it) and others enter only together (the mass of link 2 acts
on joint 1 only as l1² M2 next to ZZ1 and as l1 M2 next to MX1). With Y stacked on random
states W (a regressor over the whole joint space), the base parameters are a largest set
of independent columns θ_B and every other column is a combination of them,
W_D = W_B K_D, so that

    W θ = W_B β,   β = θ_B + K_D θ_D                                        [Gau90, (12)]

β are what any run can identify, at best; each is named by its combination
("ZZ1 + 1.1664·M2"). The rank comes from a QR with column pivoting (scipy.linalg.qr) of W
with its columns scaled to unit norm; the independent columns are then taken in a fixed
order (per link, for a joint about z: ZZ, XX, XY, XZ, YZ, MX, MY, MZ, YY, M, and the same
turned to the joint's axis; links from the base out; friction last), each kept when it
is not in the span of those kept before, so that the parameters a link shares with its
predecessor are grouped onto the predecessor's (as the closed-form regrouping of Khalil
and Dombre does: XX − YY, ZZ1 + l1²·M2, ...).

What a *given* run identifies is a question of its own regressor: :func:`run_deficiency`
names the combinations a run leaves unresolved.

[Gau90] M. Gautier, Numerical calculation of the base inertial parameters of robots,
IEEE ICRA 1990, 1020-1025.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .regressor import IdentifyError, Regressor

__all__ = ["BaseParameters", "base_parameters", "run_deficiency", "combination_text",
           "STRUCTURAL_TOL", "RUN_TOL"]

#: a column of the column-scaled random-state W is independent when its part outside the
#: span of the columns before it is above this (rounding leaves ~1e-15)
STRUCTURAL_TOL = 1e-9
#: a run's column-scaled base regressor: a pivot below this times the largest is a
#: combination the run does not resolve (its estimate would be noise amplified 10^7 times)
RUN_TOL = 1e-7
_MOMENTS, _FIRST = ("XX", "YY", "ZZ"), ("MX", "MY", "MZ")


def _prefer(k: int) -> tuple:
    """A link's parameters in the order they are preferred as base columns, for a joint
    about (or along) axis k of its frame: Khalil and Dombre's choice for z (ZZ, XX, the
    products, MX, MY kept; MZ, YY, M grouped away), turned to the link's axis."""
    p1, p2 = (k + 1) % 3, (k + 2) % 3
    return (_MOMENTS[k], _MOMENTS[p1], "XY", "XZ", "YZ", _FIRST[p1], _FIRST[p2], _FIRST[k],
            _MOMENTS[p2], "M")


def _fmt(c: float) -> str:
    return f"{c:.6g}"


def combination_text(terms) -> str:
    """"ZZ1 + 1.1664·M2 − YY2" from [(1.0, "ZZ1"), (1.1664, "M2"), (-1.0, "YY2")].

    Parameters
    ----------
    terms : sequence of (float, str)
        (coefficient, name of a standard parameter) pairs, in the order written.

    Returns
    -------
    str
        The combination: a coefficient of magnitude 1 left out, the others to 6
        significant digits joined by ``·``; signs as " + " and " − " (U+2212).
    """
    out = ""
    for k, (c, name) in enumerate(terms):
        mag = abs(c)
        body = name if abs(mag - 1.0) < 1e-12 else f"{_fmt(mag)}·{name}"
        if k == 0:
            out = ("−" if c < 0 else "") + body
        else:
            out += (" − " if c < 0 else " + ") + body
    return out


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """β = K θ for a regressor (with some joints held, if any).

    Made by :func:`base_parameters` [Gau90]: β are the combinations of θ that the joint
    torques determine, each named by its combination (:attr:`names`).

    Attributes
    ----------
    reg : Regressor
        The regressor (``twodof.identify.regressor.Regressor``) θ belongs to.
    base : tuple of int
        Indices into θ of the base columns, in β's order.
    K : ndarray, shape (b, len θ)
        β = K θ; ``K[k, base[k]] = 1``, and the other nonzero entries of row k are the
        coefficients of the columns grouped onto it.
    held : dict
        0-based joint -> the position it is held at, rad (m for a prismatic joint).
    absent : tuple of int
        Indices into θ of the parameters that do not enter the torques at all.
    """

    reg: Regressor
    base: tuple              #: indices into θ of the base columns, in β's order
    K: np.ndarray            #: (b, len θ): β = K θ, K[k, base[k]] = 1
    held: dict               #: 0-based joint -> the position it is held at
    absent: tuple            #: indices into θ of parameters that do not enter at all

    @property
    def names(self) -> tuple:
        """The base parameters' labels, e.g. "ZZ1 + 1.1664·M2"."""
        return tuple(combination_text(self.terms(k)) for k in range(len(self.base)))

    @property
    def b(self) -> int:
        """The number of base parameters."""
        return len(self.base)

    def terms(self, k: int) -> list:
        """β_k as [(coefficient, name of θ)], its own base column first.

        Parameters
        ----------
        k : int
            Index of the base parameter, 0..b-1.

        Returns
        -------
        list of (float, str)
            ``(1.0, name of θ[base[k]])``, then each column grouped onto it with its
            coefficient; :func:`combination_text` writes it.
        """
        row = self.K[k]
        first = self.base[k]
        rest = [i for i in np.flatnonzero(row) if i != first]
        return [(1.0, self.reg.names[first])] + [(float(row[i]), self.reg.names[i]) for i in rest]

    def values(self, theta) -> np.ndarray:
        """The base parameters β = K θ of standard parameters θ.

        Parameters
        ----------
        theta : array_like, shape (len θ,)
            π then the friction terms, as
            ``twodof.identify.regressor.Regressor.theta`` gives them (kg, kg m,
            kg m², N m s/rad, N m).

        Returns
        -------
        ndarray, shape (b,)
        """
        return self.K @ np.asarray(theta, float)

    def columns(self, Y) -> np.ndarray:
        """W_B: the base columns of a regressor Y (..., len θ).

        Parameters
        ----------
        Y : array_like, shape (..., len θ)
            A regressor (``twodof.identify.regressor.Regressor.matrix``).

        Returns
        -------
        ndarray, shape (..., b)
            Its columns ``base``, in β's order: W_B β = Y θ.
        """
        return np.asarray(Y)[..., list(self.base)]

    @property
    def free(self) -> tuple:
        """The 0-based joints that are not held, in order."""
        return tuple(j for j in range(self.reg.n) if j not in self.held)

    def is_friction(self, k: int) -> bool:
        """Whether base parameter k is a friction term (each is its own base parameter).

        Parameters
        ----------
        k : int
            Index of the base parameter, 0..b-1.

        Returns
        -------
        bool
        """
        return self.base[k] >= self.reg.n_inertial


def _order(reg: Regressor) -> list:
    """θ's indices in the order base columns are preferred (the module docstring)."""
    ni = reg.n_inertial
    rank = {}
    for i, name in enumerate(reg.inertial):
        head = name.rstrip("0123456789")
        order = _prefer(reg.axis[reg.link[i] - 1] if reg.axis else 2)
        rank[i] = (reg.link[i], order.index(head) if head in order else len(order), i)
    return sorted(range(ni), key=rank.__getitem__) + list(range(ni, len(reg.names)))


def random_states(reg: Regressor, held: dict, count: int, seed: int):
    """States over the joint space: q uniform in the joint limits (held joints at their
    position, not moving), q' and q'' standard normal.

    Parameters
    ----------
    reg : Regressor
        The regressor whose robot's ``joint_limits`` bound q.
    held : dict
        0-based joint -> the position it is held at, rad (m).
    count : int
        Number of states.
    seed : int
        Seed of numpy's default generator.

    Returns
    -------
    q, qd, qdd : ndarray, shape (count, n)
        Positions (rad or m), speeds and accelerations (standard normal numbers, read as
        rad/s and rad/s², or m/s and m/s²); a held joint's position its own, its speed
        and acceleration 0.
    """
    rng = np.random.default_rng(seed)
    lim = np.asarray(reg.robot.joint_limits, float)
    n = reg.n
    q = rng.uniform(lim[:, 0], lim[:, 1], (count, n))
    qd = rng.standard_normal((count, n))
    qdd = rng.standard_normal((count, n))
    for j, v in held.items():
        q[:, j], qd[:, j], qdd[:, j] = v, 0.0, 0.0
    return q, qd, qdd


def base_parameters(reg: Regressor, held=None, samples: int | None = None,
                    seed: int = 0) -> BaseParameters:
    """The base parameters of `reg`'s robot, with the joints of `held` (0-based joint ->
    position, rad or m) fixed: their rows are not used (a held joint's torque is the
    holding brake's) and they do not move.

    The regressor is stacked on :func:`random_states`; the rank comes from a QR with
    column pivoting of its column-scaled form, the base columns from the ordered
    selection of the module docstring, and K_D from least squares of the other columns
    on them (checked to reproduce them).

    Parameters
    ----------
    reg : Regressor
        The robot's regressor (:func:`twodof.identify.regressor`).
    held : dict, optional
        0-based joint -> the position it is held at, rad (m for a prismatic joint).
    samples : int, optional
        Random states stacked; default ``max(300, 4 len θ)``.
    seed : int
        Seed of the random states.

    Returns
    -------
    BaseParameters

    Raises
    ------
    IdentifyError
        Every joint held; or a model so ill-conditioned that the pivoted QR's rank and
        the ordered selection disagree, or that the dependent columns are not
        combinations of the base ones.

    References
    ----------
    Gautier (1990), numerical calculation of the base inertial parameters; Khalil and
    Dombre's closed-form regrouping for the order the base columns are chosen in.
    """
    held = dict(held or {})
    n, p = reg.n, len(reg.names)
    free = [j for j in range(n) if j not in held]
    if not free:
        raise IdentifyError(f"{reg.robot.name}: every joint is held; nothing moves")
    count = samples or max(300, 4 * p)
    q, qd, qdd = random_states(reg, held, count, seed)
    W = reg.matrix(q, qd, qdd)[:, free, :].reshape(-1, p)
    norms = np.linalg.norm(W, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    Wn = W / scale
    # rank from a QR with column pivoting of the column-scaled W
    R = scipy.linalg.qr(Wn, mode="r", pivoting=True)[0]
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > STRUCTURAL_TOL * d[0])) if d.size and d[0] > 0 else 0
    # the independent columns in the preferred order, by Gram-Schmidt (twice, for
    # orthogonality to rounding)
    basis, base = [], []
    for i in _order(reg):
        c = Wn[:, i]
        if norms[i] == 0:
            continue
        r = c.copy()
        for _ in range(2):
            for u in basis:
                r -= (u @ r) * u
        nr = np.linalg.norm(r)
        if nr > STRUCTURAL_TOL:
            basis.append(r / nr)
            base.append(i)
    if len(base) != rank:
        raise IdentifyError(f"{reg.robot.name}: base parameters: the pivoted QR finds rank "
                            f"{rank}, the ordered selection {len(base)} columns (an "
                            "ill-conditioned model)")
    base.sort(key=_order(reg).index)
    WB = W[:, base]
    dep = [i for i in range(p) if i not in base]
    K = np.zeros((len(base), p))
    K[np.arange(len(base)), base] = 1.0
    if dep:
        KD = np.linalg.lstsq(WB, W[:, dep], rcond=None)[0]
        KD[np.abs(KD) < 1e-10 * max(1.0, np.abs(KD).max())] = 0.0
        resid = np.abs(WB @ KD - W[:, dep]).max()
        if resid > 1e-8 * max(1.0, np.abs(W).max()):
            raise IdentifyError(f"{reg.robot.name}: base parameters: the dependent columns "
                                f"are not combinations of the base ones ({resid:.2g})")
        K[:, dep] = KD
    absent = tuple(i for i in range(p) if norms[i] == 0)
    return BaseParameters(reg=reg, base=tuple(base), K=K, held=held, absent=absent)


@dataclass(frozen=True)
class Deficiency:
    """What a run leaves unresolved: groups of base parameters it sees only together.

    Attributes
    ----------
    rank : int
        The rank of the run's column-scaled base regressor (pivots above
        :data:`~twodof.identify.base.RUN_TOL` times the largest).
    b : int
        The number of base parameters (the regressor's columns).
    combos : tuple
        Per unresolved base parameter d: ``(d, [(k_i, i), ...])``, W_d = Σ k_i W_i on the
        resolved columns i, so that the run determines only β_i + k_i β_d; an empty list
        when column d is not excited at all.
    cond : float
        The condition number of the column-scaled run regressor (inf when singular).
    """

    rank: int
    b: int
    combos: tuple            #: per unresolved base parameter d: (d, [(coef, i), ...])
    cond: float              #: condition number of the column-scaled run regressor


def run_deficiency(WB) -> Deficiency:
    """The rank of a run's base regressor W_B (rows, b) and, beyond it, each unresolved
    base parameter d with the combinations β_i + k_i β_d that the run does determine
    (W_d = Σ k_i W_i on the column-scaled W_B; QR with column pivoting).

    Parameters
    ----------
    WB : array_like, shape (rows, b)
        The run's base regressor, one row per (sample, joint) used
        (:meth:`BaseParameters.columns` of its regressor).

    Returns
    -------
    Deficiency
        ``combos`` lists only the coefficients above 1e-6 on the column-scaled W_B,
        given back in the unscaled columns' units.
    """
    WB = np.asarray(WB, float)
    b = WB.shape[1]
    norms = np.linalg.norm(WB, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    Wn = WB / scale
    Q, R, P = scipy.linalg.qr(Wn, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > RUN_TOL * d[0])) if d.size and d[0] > 0 else 0
    sv = np.linalg.svd(Wn, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    combos = []
    if rank < b:
        ind, dep = P[:rank], P[rank:]
        if rank:
            k = np.linalg.lstsq(Wn[:, ind], Wn[:, dep], rcond=None)[0]
        else:
            k = np.zeros((0, len(dep)))
        for c, dd in enumerate(dep):
            # unscale: W_d / s_d = Σ k_i W_i / s_i  ->  W_d = Σ (k_i s_d / s_i) W_i
            terms = [(float(k[r, c] * scale[dd] / scale[i]), int(i))
                     for r, i in enumerate(ind) if abs(k[r, c]) > 1e-6]
            combos.append((int(dd), terms))
    return Deficiency(rank=rank, b=b, combos=tuple(combos), cond=cond)
