"""A physically consistent robot nearest to the identified base parameters.

The base parameters β̂ fix some combinations of the standard parameters and leave the
others free; they may also, by noise, be no rigid body's at all (a negative mass, an
inertia violating the triangle inequalities). The robot that design and simulation take
is a full parameter set p that is a rigid body for every link and whose base parameters
are nearest to the estimate in its own metric [SC14, WKS17]:

    min_p  ‖L⁻¹ (β(p) − β̂)‖² + ε² ‖(p − p₀) / s‖²,   L Lᵀ = cov(β̂)

The second term, small (ε = 1e-3), only picks among the sets with the same base
parameters the one closest to the description the user gave (the nominal robot p₀:
the URDF's CAD values, the parameter file's): a run says nothing about the
combinations outside β.

Physical consistency holds by construction, so the fit is an unconstrained (or
bound-constrained) nonlinear least-squares problem, solved by scipy.optimize
.least_squares (trust-region reflective):

- for an arm from a URDF, each link is parameterized by the log-Cholesky factor of its
  pseudo-inertia J = [[Σ, h], [hᵀ, m]] ⪰ 0, Σ = ½ tr(I_O) 1 − I_O [RW22]: J = U Uᵀ with
  U upper triangular, exp on its diagonal; every U is a rigid body (positive mass,
  inertia about the centre of mass positive definite and within the triangle
  inequalities: J ≻ 0 is exactly that [WKS17]) and every rigid body has one U;
- for planar2 and scara4 the parameters are the kind's own (m, lc, J per link, m and J
  for the SCARA's links 3, 4), a rigid body of that model when each is ≥ 0: bounds.

This is why scipy and not an SDP solver (cvxpy with SCS or MOSEK): the LMI J ⪰ 0 never
needs to be stated, the problem is small (10 unknowns per link), and no further
dependency is needed. Friction is not among the fit's unknowns: each friction term is its
own base parameter, taken from the estimate (viscous and Coulomb clipped at ≥ 0, the
offset as estimated). In the code the pull towards p₀ is weighted ε √SIGMA_FLOOR and
measured in the fit's own coordinates (the kind's parameters, or each link's log-Cholesky
coordinates), see :func:`consistent`.

[SC14] C. D. Sousa, R. Cortesão, Physical feasibility of robot base inertial parameter
identification: a linear matrix inequality approach, Int. J. Robot. Res. 33(6), 931-944,
2014. [WKS17] P. M. Wensing, S. Kim, J.-J. E. Slotine, Linear matrix inequalities for
physically consistent inertial parameter identification: a statistical perspective on
the mass distribution, IEEE Robot. Autom. Lett. 3(1), 60-67, 2017. [RW22] C. Rucker,
P. M. Wensing, Smooth parameterization of rigid-body inertia, IEEE Robot. Autom. Lett.
7(2), 2771-2778, 2022.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import scipy.optimize

from ..robots import RobotError
from .base import BaseParameters
from .regressor import IdentifyError, Regressor

__all__ = ["Consistent", "consistent", "EPSILON", "kind_parameters", "pseudo_inertia_ok"]

#: weight of the pull towards the nominal description (see the module docstring)
EPSILON = 1e-3
#: a standard deviation is floored at this fraction of its estimate in the fit (a
#: noise-free log gives ~1e-12: the metric stays well scaled)
SIGMA_FLOOR = 1e-10
#: a projected pseudo-inertia's eigenvalues are at least this fraction of its largest: a
#: start well inside the rigid bodies (1e-6 started the fit at a nearly flat body, from
#: which it crawled: 1220 evaluations against 99 for the UR5)
PROJECT_FLOOR = 1e-3

_LINK = {"planar2": (("m1", "lc1", "J1"), ("m2", "lc2", "J2")),
         "scara4": (("m1", "lc1", "J1"), ("m2", "lc2", "J2"), ("m3", "J3"), ("m4", "J4"))}


def kind_parameters(robot) -> tuple:
    """The parameters of a robot that identification fits (its inertial ones).

    Parameters
    ----------
    robot : RigidRobot
        A planar2, scara4 or chain robot.

    Returns
    -------
    tuple of str
        planar2: ``m1 lc1 J1 m2 lc2 J2``; scara4: those and ``m3 J3 m4 J4``; a chain:
        per link j ``m{j}``, the centre of mass ``c{j}x c{j}y c{j}z`` and the inertia
        about it ``I{j}xx I{j}xy I{j}xz I{j}yy I{j}yz I{j}zz`` (kg, m, kg m²).
    """
    kind = robot.kind.name
    if kind in _LINK:
        return tuple(k for link in _LINK[kind] for k in link)
    out = []
    for j in range(1, robot.n + 1):
        out += [f"m{j}", f"c{j}x", f"c{j}y", f"c{j}z"] + [
            f"I{j}{a}" for a in ("xx", "xy", "xz", "yy", "yz", "zz")]
    return tuple(out)


# ------------------------------------------------------------------ log-Cholesky

def _pseudo(pi10):
    """J (4, 4) of a link's ten standard parameters (M, MX, MY, MZ, XX, XY, XZ, YY, YZ, ZZ)."""
    m, hx, hy, hz, xx, xy, xz, yy, yz, zz = pi10
    IO = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    S = 0.5 * np.trace(IO) * np.eye(3) - IO
    J = np.zeros((4, 4))
    J[:3, :3], J[:3, 3], J[3, :3], J[3, 3] = S, (hx, hy, hz), (hx, hy, hz), m
    return J


def pseudo_inertia_ok(pi10, tol=0.0) -> bool:
    """Whether ten standard parameters are a rigid body's (J ⪰ −tol).

    Parameters
    ----------
    pi10 : array_like, shape (10,)
        One link's standard parameters in the order
        ``M, MX, MY, MZ, XX, XY, XZ, YY, YZ, ZZ`` (kg, kg m, kg m²; the inertia about the
        frame's origin).
    tol : float
        Slack on the smallest eigenvalue of the pseudo-inertia J (kg m²).

    Returns
    -------
    bool
        Whether the smallest eigenvalue of J = [[½ tr(I_O) 1 − I_O, h], [hᵀ, m]] is
        at least −`tol`.

    References
    ----------
    Wensing, Kim and Slotine (2017): J ⪰ 0 is physical consistency.
    """
    return bool(np.linalg.eigvalsh(_pseudo(pi10))[0] >= -tol)


def _from_U(x):
    """The ten standard parameters of log-Cholesky coordinates x (10,) [RW22]."""
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = x
    U = np.exp(a) * np.array([[np.exp(d1), s12, s13, t1], [0.0, np.exp(d2), s23, t2],
                              [0.0, 0.0, np.exp(d3), t3], [0.0, 0.0, 0.0, 1.0]])
    J = U @ U.T
    S, h, m = J[:3, :3], J[:3, 3], J[3, 3]
    IO = np.trace(S) * np.eye(3) - S
    return np.array([m, *h, IO[0, 0], IO[0, 1], IO[0, 2], IO[1, 1], IO[1, 2], IO[2, 2]])


def _pi_of_J(J):
    """The ten standard parameters of a pseudo-inertia (linear in J)."""
    S = J[:3, :3]
    IO = np.trace(S) * np.eye(3) - S
    return np.array([J[3, 3], J[0, 3], J[1, 3], J[2, 3], IO[0, 0], IO[0, 1], IO[0, 2],
                     IO[1, 1], IO[1, 2], IO[2, 2]])


#: the entry of U each log-Cholesky coordinate after α sets, in order d1 d2 d3 s12 s23 s13
#: t1 t2 t3 (the first three through exp)
_ENTRY = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))


def _jac_U(x):
    """∂π/∂x (10, 10) of one link's log-Cholesky coordinates: dJ = dU Uᵀ + U dUᵀ."""
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = x
    ea = np.exp(a)
    U = ea * np.array([[np.exp(d1), s12, s13, t1], [0.0, np.exp(d2), s23, t2],
                       [0.0, 0.0, np.exp(d3), t3], [0.0, 0.0, 0.0, 1.0]])
    out = np.empty((10, 10))
    dU = U                                                  # ∂U/∂α = U
    out[:, 0] = _pi_of_J(dU @ U.T + U @ dU.T)
    for k, (r, c) in enumerate(_ENTRY):
        dU = np.zeros((4, 4))
        dU[r, c] = U[r, c] if k < 3 else ea
        out[:, k + 1] = _pi_of_J(dU @ U.T + U @ dU.T)
    return out


def _to_U(pi10):
    """log-Cholesky coordinates of a rigid body's ten parameters (a nearly degenerate
    one, a point mass, is nudged to J ≻ 0)."""
    J = _pseudo(pi10)
    scale = max(abs(J[3, 3]), 1e-12)
    w = np.linalg.eigvalsh(J)[0]
    if w <= 1e-12 * scale * max(1.0, np.abs(J).max()):
        J = J + (abs(w) + 1e-9 * scale * max(1.0, np.abs(J[:3, :3]).max())) * np.eye(4)
    P = np.eye(4)[::-1]
    L = np.linalg.cholesky(P @ J @ P)
    U = P @ L @ P
    ea = U[3, 3]
    return np.array([np.log(ea), np.log(U[0, 0] / ea), np.log(U[1, 1] / ea),
                     np.log(U[2, 2] / ea), U[0, 1] / ea, U[1, 2] / ea, U[0, 2] / ea,
                     U[0, 3] / ea, U[1, 3] / ea, U[2, 3] / ea])


# ------------------------------------------------------------------ families

class _Family:
    """How a kind's robot is built from the fit's unknowns x."""

    def __init__(self, reg: Regressor, nominal):
        self.reg, self.nominal = reg, nominal
        self.kind = nominal.kind.name
        if self.kind in _LINK:
            self.names = kind_parameters(nominal)
            self.x0 = np.array([float(nominal.params[k]) for k in self.names])
            self.lower = np.zeros_like(self.x0)
            mag = np.abs(self.x0)
            self.scale = np.maximum(mag, 1e-6 + 0.01 * mag.max())
        else:
            pi0 = reg.pi(nominal.with_params(mL=0.0, JL=0.0))
            self.x0 = np.concatenate([_to_U(pi0[10 * i:10 * i + 10]) for i in range(reg.n)])
            self.lower = np.full_like(self.x0, -np.inf)
            self.scale = np.tile([1.0, 1.0, 1.0, 1.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05], reg.n)

    def from_pi(self, pi, tol=1e-12):
        """The family's coordinates of standard parameters π if they are a rigid body per
        link (the model's: m > 0, lc >= 0, J >= 0 for planar2 and scara4), else None."""
        pi = np.asarray(pi, float)
        if self.kind in _LINK:
            x = []
            k = 0
            for link in _LINK[self.kind]:
                if len(link) == 3:                        # M, MX, ZZ -> m, lc, J
                    M, MX, ZZ = pi[k:k + 3]
                    if not (M > 0 and MX >= 0 and ZZ - MX * MX / M >= -tol * abs(ZZ)):
                        return None
                    x += [M, MX / M, max(ZZ - MX * MX / M, 0.0)]
                    k += 3
                else:                                     # M, ZZ -> m, J
                    M, ZZ = pi[k:k + 2]
                    if not (M > 0 and ZZ >= 0):
                        return None
                    x += [M, ZZ]
                    k += 2
            return np.array(x)
        out = []
        for i in range(self.reg.n):
            p = pi[10 * i:10 * i + 10]
            J = _pseudo(p)
            w = np.linalg.eigvalsh(J)
            if not (p[0] > 0 and w[0] > tol * max(w[-1], 1e-300)):
                return None
            out.append(_to_U(p))
        return np.concatenate(out)

    def project(self, pi):
        """Coordinates near π that are a rigid body per link (the fit's start): masses
        and moments clipped at small positive values, pseudo-inertias' eigenvalues too."""
        pi = np.asarray(pi, float)
        if self.kind in _LINK:
            x, k = [], 0
            for link in _LINK[self.kind]:
                if len(link) == 3:
                    M = max(pi[k], 1e-6 * max(abs(pi[k]), 1e-3))
                    lc = max(pi[k + 1] / M, 0.0)
                    x += [M, lc, max(pi[k + 2] - M * lc * lc, 0.0)]
                    k += 3
                else:
                    x += [max(pi[k], 1e-9), max(pi[k + 1], 0.0)]
                    k += 2
            return np.maximum(np.array(x), self.lower)
        out = []
        for i in range(self.reg.n):
            J = _pseudo(pi[10 * i:10 * i + 10])
            w, V = np.linalg.eigh(J)
            w = np.maximum(w, PROJECT_FLOOR * max(w[-1], 1e-9))
            out.append(_to_U(_pi_of_J((V * w) @ V.T)))
        return np.concatenate(out)

    def jac(self, x):
        """∂π/∂x: analytic for the log-Cholesky links, central differences for the kinds'
        own (few, polynomial) parameters."""
        if self.kind in _LINK:
            h = 1e-7 * np.maximum(np.abs(x), 1e-3)
            cols = [(self.pi(x + e) - self.pi(x - e)) / (2 * e[k])
                    for k, e in enumerate(np.diag(h))]
            return np.column_stack(cols)
        n = self.reg.n
        out = np.zeros((10 * n, 10 * n))
        for i in range(n):
            out[10 * i:10 * i + 10, 10 * i:10 * i + 10] = _jac_U(x[10 * i:10 * i + 10])
        return out

    def pi(self, x):
        if self.kind in _LINK:
            # the regressor's π reads only .params: no robot is built per evaluation
            vals = dict(self.nominal.params)
            vals.update(zip(self.names, (float(v) for v in x)))
            vals.update(mL=0.0, JL=0.0)
            return np.asarray(self.reg._pi(SimpleNamespace(params=vals)), float)
        return np.concatenate([_from_U(x[10 * i:10 * i + 10]) for i in range(self.reg.n)])

    def robot_params(self, x, as_robot=False):
        """The kind's parameters of x (a dict), or the robot."""
        if self.kind in _LINK:
            vals = {k: float(v) for k, v in zip(self.names, x)}
            vals.update(mL=0.0, JL=0.0)
        else:
            pi = self.pi(x)
            vals = {"mL": 0.0, "JL": 0.0}
            for j in range(1, self.reg.n + 1):
                m, hx, hy, hz, xx, xy, xz, yy, yz, zz = pi[10 * (j - 1):10 * j]
                c = np.array([hx, hy, hz]) / m
                IO = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
                Ic = IO - m * (c @ c * np.eye(3) - np.outer(c, c))
                vals.update({f"m{j}": m, f"c{j}x": c[0], f"c{j}y": c[1], f"c{j}z": c[2],
                             f"I{j}xx": Ic[0, 0], f"I{j}xy": Ic[0, 1], f"I{j}xz": Ic[0, 2],
                             f"I{j}yy": Ic[1, 1], f"I{j}yz": Ic[1, 2], f"I{j}zz": Ic[2, 2]})
            vals = {k: float(v) for k, v in vals.items()}
        return self.nominal.with_params(**vals) if as_robot else vals


@dataclass(frozen=True, eq=False)
class Consistent:
    """The identified robot: a rigid body per link, its friction, and how well its base
    parameters meet the estimate.

    Attributes
    ----------
    robot : RigidRobot
        The identified robot: the nominal's kind with the fitted parameters, no payload
        (mL = JL = 0).
    params : dict
        Its fitted parameters (:func:`kind_parameters`) -> value (kg, m, kg m²).
    theta : ndarray
        Its θ: π (``twodof.identify.regressor.Regressor.pi``), then the friction
        terms.
    beta : ndarray, shape (b,)
        Its base parameters K θ.
    misfit : ndarray, shape (b,)
        (β − β̂) / σ per base parameter, σ the estimate's standard deviation.
    viscous : ndarray, shape (n,)
        Viscous friction per joint, N m s/rad (N s/m); 0 for a held joint.
    coulomb : ndarray, shape (n,)
        Coulomb friction per joint, N m (N); 0 for a held joint.
    offset : ndarray, shape (n,)
        Constant torque offset per joint, N m (N); 0 for a held joint.
    sigma_params : dict
        Per fitted parameter: its standard deviation with the others held at the
        estimate, 1 / ‖L⁻¹ ∂β/∂p‖ (nan: it does not enter the base parameters).
    """

    robot: object            #: the identified robot (the nominal's kind, no payload)
    params: dict             #: its fitted parameters (kind_parameters)
    theta: np.ndarray        #: its θ (π and friction)
    beta: np.ndarray         #: its base parameters K θ
    misfit: np.ndarray       #: (β − β̂) / σ per base parameter
    viscous: np.ndarray      #: (n,) N m s/rad
    coulomb: np.ndarray      #: (n,) N m
    offset: np.ndarray       #: (n,) N m
    sigma_params: dict       #: per fitted parameter: its std with the others held (nan:
                             #: it does not enter the base parameters)


def _pi_scale(reg, pi0):
    """Per standard parameter, the scale its distance to the description is measured in:
    its own magnitude, at least a hundredth of the largest of its kind (masses, first
    moments, inertias) over the robot."""
    heads = [nm.rstrip("0123456789") for nm in reg.inertial]
    kind = ["m" if h == "M" else "h" if h in ("MX", "MY", "MZ") else "I" for h in heads]
    out = np.abs(np.asarray(pi0, float))
    for k in set(kind):
        sel = np.array([x == k for x in kind])
        top = float(out[sel].max()) if sel.any() else 0.0
        out[sel] = np.maximum(out[sel], max(0.01 * top, 1e-9))
    return out


def consistent(beta_hat, cov, B: BaseParameters, nominal, epsilon: float = EPSILON
               ) -> Consistent:
    """The nearest physically consistent robot (module docstring) to base parameters
    `beta_hat` with covariance `cov`, pulled towards `nominal`.

    First the standard parameters whose base parameters are β̂ exactly and which are
    nearest to the description, ‖(π − π₀)/s‖ (a linear least-norm problem, closed form:
    the limit ε → 0 of the objective); when that set is a rigid body per link it is the
    answer. Otherwise (an estimate no body has, by noise) the nonlinear fit of the module
    docstring, started from it projected onto the rigid bodies. Friction is taken from
    its own base parameters, viscous and Coulomb clipped at 0.

    Parameters
    ----------
    beta_hat : array_like, shape (b,)
        The estimated base parameters (:class:`twodof.identify.estimate.Estimate`'s
        ``beta``).
    cov : array_like, shape (b, b)
        Their covariance; each standard deviation is floored at
        ``SIGMA_FLOOR`` times its estimate for the metric L Lᵀ.
    B : BaseParameters
        The base parameters β̂ estimates.
    nominal : RigidRobot
        The description the user gave (p₀): its kind, kinematics and nominal inertia.
    epsilon : float
        Weight of the pull towards `nominal` in the nonlinear fit. As the code applies
        it, the fit's residual is ``epsilon · sqrt(SIGMA_FLOOR) · (x − x₀) / s`` in the
        fit's own coordinates x (the kind's parameters, or each link's log-Cholesky
        coordinates) against the ε of the module docstring's objective.

    Returns
    -------
    Consistent

    Raises
    ------
    IdentifyError
        The nonlinear fit ends at coordinates that are not finite.

    References
    ----------
    Sousa and Cortesão (2014) and Wensing, Kim and Slotine (2017), physical consistency
    (J ⪰ 0); Rucker and Wensing (2022), the log-Cholesky parameterization.
    """
    reg = B.reg
    n, ni = reg.n, reg.n_inertial
    fam = _Family(reg, nominal)
    beta_hat = np.asarray(beta_hat, float)
    cov = np.asarray(cov, float)
    sd = np.sqrt(np.diag(cov))
    floor = SIGMA_FLOOR * np.maximum(np.abs(beta_hat), np.abs(beta_hat).max() * 1e-6)
    adj = np.maximum(sd, floor)
    C = cov / np.outer(np.maximum(sd, 1e-300), np.maximum(sd, 1e-300)) * np.outer(adj, adj)
    np.fill_diagonal(C, adj ** 2)
    try:
        L = np.linalg.cholesky(C)
    except np.linalg.LinAlgError:
        L = np.diag(adj)
    Kin, Kfr = B.K[:, :ni], B.K[:, ni:]
    # friction: each friction term is its own base parameter; viscous and Coulomb >= 0,
    # held joints' 0
    phi = np.zeros(3 * n)
    for k, col in enumerate(B.base):
        if col >= ni:
            phi[col - ni] = beta_hat[k]
    phi = np.maximum(phi, np.tile([0.0, 0.0, -np.inf], n))
    # the least-norm standard parameters with these base parameters
    pi0 = reg.pi(nominal)
    scale = _pi_scale(reg, pi0)
    rows = [k for k in range(B.b) if not B.is_friction(k)]
    A = Kin[rows]
    As = A * scale
    pi = pi0 + scale * (As.T @ np.linalg.solve(As @ As.T, beta_hat[rows] - A @ pi0))
    x = fam.from_pi(pi)
    if x is None:
        x = _nearest_fit(fam, fam.project(pi), phi, L, Kin, Kfr, beta_hat, epsilon)
    robot = fam.robot_params(x, as_robot=True)
    theta = np.concatenate([reg.pi(robot), phi])
    beta = B.values(theta)
    params = fam.robot_params(x)
    names = kind_parameters(nominal)
    sig = _conditional_sigma(B, robot, names, L, reg)
    return Consistent(robot=robot, params={k: params[k] for k in names}, theta=theta,
                      beta=beta, misfit=(beta - beta_hat) / np.maximum(sd, 1e-300),
                      viscous=phi[0::3].copy(), coulomb=phi[1::3].copy(),
                      offset=phi[2::3].copy(), sigma_params=sig)


def _nearest_fit(fam, x0, phi, L, Kin, Kfr, beta_hat, epsilon):
    """Rigid-body coordinates whose base parameters are nearest β̂ in the estimate's own
    metric ‖L⁻¹(β(x) − β̂)‖, from x0 (the least-norm set projected onto rigid bodies):
    scipy.optimize.least_squares, trust-region reflective (bounds where the family has
    them), the Jacobian analytic. The trust region keeps the steps, and so the result,
    near x0 in the directions the base parameters do not fix; a pull of weight
    `epsilon` towards the description (the module docstring) is kept for the directions
    no base parameter fixes at all."""
    Li = np.linalg.inv(L)
    LKin = Li @ Kin
    target = Li @ (beta_hat - Kfr @ phi)
    reg_scale = epsilon * np.sqrt(SIGMA_FLOOR) / fam.scale

    def resid(x):
        # a trial step may overflow exp: a huge residual, which the trust region refuses
        with np.errstate(over="ignore", invalid="ignore"):
            r = np.concatenate([LKin @ fam.pi(x) - target, reg_scale * (x - fam.x0)])
        return np.clip(np.where(np.isfinite(r), r, 1e100), -1e100, 1e100)

    def jac(x):
        with np.errstate(over="ignore", invalid="ignore"):
            Jm = np.vstack([LKin @ fam.jac(x), np.diag(reg_scale)])
        return np.where(np.isfinite(Jm), Jm, 0.0)
    lower = fam.lower
    fin = np.isfinite(lower)
    x0 = x0.copy()
    x0[fin] = np.maximum(x0[fin], lower[fin] + 1e-12 * (1 + np.abs(lower[fin])))
    sol = scipy.optimize.least_squares(resid, x0, jac=jac, bounds=(lower, np.inf), method="trf",
                                       x_scale="jac", xtol=1e-10, ftol=1e-12, gtol=1e-10,
                                       max_nfev=20 * (x0.size + 1))
    if not np.all(np.isfinite(sol.x)):
        raise IdentifyError("the physically consistent fit did not converge")
    return sol.x


def _conditional_sigma(B, robot, names, L, reg) -> dict:
    """For each fitted parameter p_k: 1/‖L⁻¹ ∂β/∂p_k‖, its standard deviation with every
    other parameter held at the estimate (central differences; one-sided at a bound)."""
    Kin = B.K[:, :reg.n_inertial]

    base = dict(robot.params)
    signed = set(getattr(robot, "SIGNED", ()))

    def beta(k, v):
        if v < 0 and k not in signed:
            raise RobotError(f"{k} < 0")
        # π reads only .params: no robot is built per difference
        return Kin @ np.asarray(reg._pi(SimpleNamespace(params={**base, k: v})), float)
    out = {}
    for k in names:
        v = float(robot.params[k])
        h = 1e-6 * max(abs(v), 1e-3)
        try:
            b1 = beta(k, v + h)
            try:
                b0, step = beta(k, v - h), 2 * h
            except RobotError:                  # at a bound (a mass, a length at 0)
                b0, step = beta(k, v), h
        except RobotError:
            out[k] = float("nan")
            continue
        g = np.linalg.solve(L, (b1 - b0) / step)
        nrm = float(np.linalg.norm(g))
        out[k] = 1.0 / nrm if nrm > 0 else float("nan")
    return out
