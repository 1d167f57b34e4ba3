"""Controllers as the compiled core runs them: banks of per-joint systems in
observable canonical form.

Every linear controller of twodof — 2DOF, PD, PID, analog or digital, and
both stages of the chapter-5 cascade — is a state-space system per joint
(:mod:`twodof.control.linear`) with inputs w = (r, r', y, y') and output u.
In observable canonical form a joint's m states cost m multiply-adds on x_0
and the superdiagonal shift instead of a dense m x m product, so the core
keeps only the first column of A, B and D (packed as in
``twodof.sim.layout``).

Controllers are recognized by what they offer, not by their class: a
cascade has ``engine_form()``; a per-joint controller has polynomials
h, q, k (and a period T when digital) or a state-space form.
"""

from __future__ import annotations

import numpy as np

from ..control.linear import JointSS, as_joint_ss
from ..errors import TwoDOFError
from .layout import Control

__all__ = ["canonical", "pack_banks", "open_loop", "control_for", "rest_states"]


def canonical(js: JointSS) -> JointSS:
    """The same controller in observable canonical form (A companion with first column
    −k(s)'s coefficients, ones above the diagonal, C = e1): what
    :func:`~twodof.control.linear.joint_ss` builds from polynomials. A JointSS given in
    another form is converted through its transfer functions (scipy.signal.ss2tf per
    input).

    Parameters
    ----------
    js : JointSS
        One joint's controller (:class:`~twodof.control.linear.JointSS`).

    Returns
    -------
    JointSS
        `js` itself when its A and C already have the canonical pattern (B is not
        looked at), else a new one with the same D, T and name.
    """
    m = js.order
    A, B, C = np.asarray(js.A, float), np.asarray(js.B, float), np.asarray(js.C, float)
    if m == 0 or (np.array_equal(A[:-1, 1:], np.eye(m - 1)) and not np.any(A[-1, 1:])
                  and np.array_equal(C[0], np.eye(m)[0])):
        return js
    from scipy import signal    # ~0.6 s (it imports scipy.stats): a simulate call needs it
    #                             only for a controller not in this form
    nums = []
    for c in range(4):
        num, den = signal.ss2tf(A, B[:, c:c + 1], C, np.zeros((1, 1)))
        nums.append(num[0][-m:] if num.size else np.zeros(m))
    Ac = np.zeros((m, m))
    Ac[:, 0] = -den[1:]
    Ac[:-1, 1:] = np.eye(m - 1)
    return JointSS(A=Ac, B=np.stack(nums, axis=1), C=np.eye(m)[:1], D=np.asarray(js.D, float),
                   T=js.T, name=js.name)


def pack_banks(*banks):
    """Up to two banks (each a list of one JointSS per joint) as the core's (BO, BF, BD)
    of ``twodof.sim.layout``; a missing bank is empty.

    Each joint is put in canonical form first (:func:`canonical`).

    Parameters
    ----------
    *banks : list of JointSS
        One or two banks of n systems each: the per-joint controllers, or the link
        and rotor stages of the cascade (5.8)–(5.15).

    Returns
    -------
    BO : ndarray of int64, shape (2, n + 1)
        State offsets: joint i of bank b owns states BO[b, i]:BO[b, i + 1].
    BF : ndarray, shape (2, M, 5)
        Per state k, (a_k, B_k0..B_k3): the first column of A and the row of B; M the
        larger bank's number of states (at least 1).
    BD : ndarray, shape (2, n, 4)
        Each joint's D row on w = (r, r', y, y').

    Raises
    ------
    ValueError
        A bank with another number of systems than the first (a plain ValueError, not
        a twodof error class).
    """
    n = len(banks[0])
    joints = [[canonical(j) for j in bk] for bk in banks]
    M = max([1] + [sum(j.order for j in bk) for bk in joints])
    BO = np.zeros((2, n + 1), np.int64)
    BF = np.zeros((2, M, 5))
    BD = np.zeros((2, n, 4))
    for b, bk in enumerate(joints):
        if len(bk) != n:
            raise ValueError("the banks of a controller need one system per joint each")
        k = 0
        for i, j in enumerate(bk):
            BO[b, i] = k
            m = j.order
            if m:
                BF[b, k:k + m, 0] = j.A[:, 0]
                BF[b, k:k + m, 1:] = j.B
            BD[b, i] = j.D[0]
            k += m
        BO[b, n] = k
    return BO, BF, BD


def _no_bank(n):
    """A bank with no states and zero output."""
    return [as_joint_ss(None)] * n


def open_loop(n, umax, nparams=1):
    """The Control of a run without controllers: u = u_ff, clipped to umax (a single inf:
    no limit).

    Parameters
    ----------
    n : int
        Number of joints.
    umax : ndarray
        Torque limits per joint, N m (N), shape (n,); or ``[inf]`` for none.
    nparams : int
        Length of the (unused) nominal parameter row ``Pn``.

    Returns
    -------
    Control
        ``twodof.sim.layout``'s Control with mode 0 and two empty banks.
    """
    return Control(0, 0, False, *pack_banks(_no_bank(n), _no_bank(n)), umax, np.zeros(nparams),
                   np.ones(n), np.ones(n))


def _joints(controllers, free, error):
    try:
        joints = [as_joint_ss(None if not free[j] else c) for j, c in enumerate(controllers)]
    except TwoDOFError as e:
        raise error(str(e)) from e
    Ts = {j.T for j, f in zip(joints, free) if f}
    if len(Ts) > 1:
        raise error("controllers must all be analog or all digital with one period T")
    T = Ts.pop() if Ts else None
    return [j if j.T == T else JointSS(j.A, j.B, j.C, j.D, T=T) for j in joints], T


def control_for(robot, controllers, free, umax, dt, error):
    """The core's Control for `controllers` on `robot`, and what the result should say
    about it (meta). `error` is the exception class for a set-up that cannot run.

    Parameters
    ----------
    robot : RigidRobot or FlexibleRobot
        The simulated robot (its ``n``, ``FLEXIBLE``, ``kind`` and ``name`` are read).
    controllers : sequence, cascade or None
        None: open loop; an object with ``engine_form()`` (a
        :class:`~twodof.control.cascade.CascadeController`, flexible robots only); or
        one controller per joint, each anything :func:`twodof.control.linear.as_joint_ss`
        takes, all analog or all digital with one period T.
    free : ndarray of bool, shape (n,)
        The joints not locked; a locked joint's controller is not used.
    umax : ndarray
        Torque limits per joint, N m (N); none finite: no limit.
    dt : float
        The integration step, s; a digital period T must be a multiple of it.
    error : type
        The exception class raised for a set-up that cannot run (the engine passes
        :class:`~twodof.sim.engine.SimulationError`).

    Returns
    -------
    ctrl : Control
        ``twodof.sim.layout``'s Control: mode 0 (open loop), 1 (per joint) or 2
        (cascade), ns = T/dt integration steps per sample (0: analog), the banks.
    meta : dict
        "T" (s, or None for analog) and "mode" ("open loop", "cascade", "per joint",
        or "rigid" for per-joint controllers on a flexible robot); a cascade adds
        "zd_dot_needed".

    Raises
    ------
    TwoDOFError
        Of class `error`: a cascade on a rigid robot, of the wrong size, with digital
        stages, or whose nominal model is of another kind or a batch; controllers that
        are not a sequence of n; a controller :func:`~twodof.control.linear.as_joint_ss`
        refuses; analog and digital mixed or two periods; a period that is not a
        multiple of `dt`.

    References
    ----------
    Bisso (1999), (3.3), (B.3), (5.8)–(5.15).
    """
    n = robot.n
    flexible = robot.FLEXIBLE
    if not np.any(np.isfinite(umax)):
        umax = np.full(1, np.inf)           # no limit: the core skips the clipping
    if controllers is None:
        return open_loop(n, umax), {"T": None, "mode": "open loop"}
    if hasattr(controllers, "engine_form"):
        if not flexible:
            raise error("a cascade on inverse dynamics (5.8)-(5.15) controls flexible-joint "
                        "robots; this robot is rigid")
        link, rotor, nominal, need = controllers.engine_form()
        if len(link) != n or len(rotor) != n:
            raise error(f"a cascade for {n} joints needs {n} link and {n} rotor controllers")
        if any(j.T is not None for j in (*link, *rotor)):
            raise error("the cascade runs analog controllers")
        if nominal.kind is not robot.kind or nominal.n != n:
            raise error("the cascade's nominal model is not of the simulated robot's kind")
        if nominal.batch_shape:
            raise error("the cascade's nominal model must be a single robot")
        Pn = np.ascontiguousarray(nominal.rigid.param_matrix(()), dtype=float)
        # new writable arrays (the robot's are read-only): the per-joint Control's Kn, Jn
        # are writable, and a read-only one is another type, another compile of the engine
        ctrl = Control(2, 0, bool(need), *pack_banks(link, rotor), umax, Pn,
                       np.array(nominal.K, dtype=float, order="C"),
                       np.array(nominal.J, dtype=float, order="C"))
        return ctrl, {"T": None, "mode": "cascade", "zd_dot_needed": bool(need)}
    try:
        count = len(controllers)
    except TypeError:
        raise error(f"controllers must be a sequence of {n} (one per joint), a cascade or "
                    f"None, got {type(controllers).__name__}") from None
    if count != n:
        raise error(f"{robot.name} has {n} joints, got {count} controllers")
    joints, T = _joints(controllers, free, error)
    ns = 0
    if T is not None:
        ns = int(round(T / dt))
        if ns < 1 or abs(ns * dt - T) > 1e-9 * T:
            raise error(f"the sample period T = {T} s must be a multiple of dt = {dt} s")
    ctrl = Control(1, ns, False, *pack_banks(joints, _no_bank(n)), umax, np.zeros(1), np.ones(n),
                   np.ones(n))
    return ctrl, {"T": T, "mode": "rigid" if flexible else "per joint"}


def rest_states(ctrl, q0, u_target, basis=None):
    """Controller states of bank 0 at rest: every joint held at q0 (its reference at q0 as
    well, speeds zero) with output u_target (N m), as if the controllers had held the
    robot there before t = 0. q0, u_target: (nb, n); returns (nb, number of states).

    For each joint the fixed point of its canonical form, analog (0 = A x + B w) or
    sampled (x = A x + B w), with u = x_0 + D w. With integral action (A, or I − A,
    singular) the fixed points form a line and the one with u = u_target is taken;
    without, the fixed point is unique and u is what it gives. Linear in (w, u_target):
    solved once per joint for unit inputs (:func:`rest_basis`, or `basis` if given),
    then applied to every batch member.

    Parameters
    ----------
    ctrl : Control
        The run's Control (:func:`control_for`); its bank 0 is used.
    q0 : array_like, shape (nb, n)
        Joint positions per batch member, rad (m).
    u_target : array_like, shape (nb, n)
        The torque each joint's controller should be giving, N m (N).
    basis : list, optional
        :func:`rest_basis` of `ctrl`, if already computed.

    Returns
    -------
    ndarray, shape (nb, number of states of bank 0)
        The states; those of joints without states are absent, of joints without
        integral action independent of `u_target`.
    """
    q0 = np.asarray(q0, float)
    u_target = np.asarray(u_target, float)
    nb, n = q0.shape
    out = np.zeros((nb, int(ctrl.BO[0, n])))
    for i, s0, s1, xq, xu in (rest_basis(ctrl) if basis is None else basis):
        out[:, s0:s1] = q0[:, i:i + 1] * xq[None, :] + u_target[:, i:i + 1] * xu[None, :]
    return out


def rest_basis(ctrl) -> list:
    """(joint, first state, end state, x per unit q0, x per unit u_target) of every joint
    with states: :func:`rest_states`' solutions for unit inputs (a bank's constant).

    Parameters
    ----------
    ctrl : Control
        The run's Control; bank 0 and ``ns`` (0: analog, the fixed point of
        0 = A x + B w; else of x = A x + B w) are read.

    Returns
    -------
    list of tuple
        (i, s0, s1, xq, xu): joint i's states s0:s1, xq (s1 − s0,) per unit q0 and
        xu (s1 − s0,) per unit u_target (zero where the fixed point is unique).
    """
    BO, BF, BD = ctrl.BO, ctrl.BF, ctrl.BD
    n = BO.shape[1] - 1
    basis = []
    for i in range(n):
        s0, s1 = int(BO[0, i]), int(BO[0, i + 1])
        m = s1 - s0
        if m == 0:
            continue
        A = np.zeros((m, m))
        A[:, 0] = BF[0, s0:s1, 0]
        A[:-1, 1:] += np.eye(m - 1)
        B = BF[0, s0:s1, 1:5]                  # (m, 4) on w = (r, r', y, y')
        D = BD[0, i]
        M = A if ctrl.ns == 0 else np.eye(m) - A
        sign = -1.0 if ctrl.ns == 0 else 1.0   # M x = sign B w
        w_rest = np.array([1.0, 0.0, 1.0, 0.0])  # per unit q0: r = y = q0
        Bw, Dw = B @ w_rest, float(D @ w_rest)
        if np.linalg.matrix_rank(M, tol=1e-10 * max(1.0, np.abs(M).max())) == m:
            xq = np.linalg.solve(M, sign * Bw)             # x per unit q0
            xu = np.zeros(m)                               # u_target cannot be chosen
        else:
            C = np.zeros((1, m))
            C[0, 0] = 1.0
            K = np.vstack([M, C])
            xq = np.linalg.lstsq(K, np.concatenate([sign * Bw, [-Dw]]), rcond=None)[0]
            xu = np.linalg.lstsq(K, np.concatenate([np.zeros(m), [1.0]]), rcond=None)[0]
        basis.append((i, s0, s1, xq, xu))
    return basis
