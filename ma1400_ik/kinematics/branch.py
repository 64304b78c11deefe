"""
The branch function f_b of the offset wrist, in every form the solvers use, side by side.

For a trial theta6 (``t6``) the x axis of frame 5 is ``x5 = cos(t6) u - sin(t6) v`` and the
origin of frame 4 is ``C(t6) = p - d6 w - a5 x5`` (``u, v, w, p``: the columns of the flange
pose ``T_base_flange``). C fixes theta1..3 up to four arm branches b = (shoulder, elbow), and
the pose is reached exactly iff the joint-4 axis ``z3`` is perpendicular to ``z4 = x5 x w``::

    f_b(t6) = z3(t6) . (x5(t6) x w) = 0

The forms, each pinned equal to the others by ``test/test_branch.py``:

- vectorised (numpy), for grids and batches: :func:`branch_eval` (f_b and the DH angles; the
  elbow may be given by its signed angle ``phi``, the arm plane by ``theta1``) and
  :func:`branch_product` (g, the product over the four branches with the square roots
  cleared: a trigonometric polynomial of degree 10);
- scalar (plain Python floats), for single roots: :func:`branch_scalar`,
  :func:`_abs_branch_values` (all four at once), :func:`_branch_scalar_phi` and
  :func:`_reach_cos`;
- compiled (numba): ``kernels.branch_value`` / ``branch_angles`` and ``enumeration``'s
  ``branch_product``, ``_scan_column`` and ``_branch_phi``, written from these.

Inputs: ``geom`` a :class:`Geometry`; ``pose`` the vectors of :func:`pose_vectors`, or ``P``
the 12 floats of :func:`pose_floats`; angles in rad, lengths in m.
"""

import math

import numpy as np

#: Shoulder (front = +1, back = -1) and elbow (up = +1, down = -1) signs of the four branches.
BRANCHES = ((1, 1), (1, -1), (-1, 1), (-1, -1))
_SHOULDER_PAIR = np.array([[1.0], [-1.0]])
#: |f_b| at which a search or a polish stops (f_b is a cosine: dimensionless).
_F_TOL = 1e-14
#: Forward-difference step (rad) for f_b' estimates.
_NEWTON_H = 1e-7


class Geometry:
    """
    The lengths the solver needs, taken from a DH table of the supported family.

    :param a1, a2, a3, a5, d1, d4, d6: floats, metres.
    """

    def __init__(self, a1, a2, a3, a5, d1, d4, d6):
        self.a1, self.a2, self.a3, self.a5 = float(a1), float(a2), float(a3), float(a5)
        self.d1, self.d4, self.d6 = float(d1), float(d4), float(d6)
        self.L = math.hypot(self.a3, self.d4)
        self.beta = math.atan2(self.d4, self.a3)
        self.cos_beta, self.sin_beta = math.cos(self.beta), math.sin(self.beta)
        self.k_sub = self.a2 ** 2 + self.L ** 2
        self.k_div = 2.0 * self.a2 * self.L

    @property
    def spherical(self):
        """Tell whether a5 = 0: then the wrist is spherical and the closed form applies."""
        return self.a5 == 0.0


def pose_vectors(T_base_flange, geom):
    """
    Split a flange pose into the solver's inputs.

    :param T_base_flange: ndarray, shape (4, 4).
    :return: tuple (u, v, w, c0) of ndarrays, shape (3,); ``c0 = p - d6 w`` (m).
    """
    u, v, w = T_base_flange[:3, 0], T_base_flange[:3, 1], T_base_flange[:3, 2]
    return u, v, w, T_base_flange[:3, 3] - geom.d6 * w


def _branch_terms(geom, pose, t6, shoulder, elbow, phi=None, theta1=None):
    """
    Shared intermediate quantities of branch (shoulder, elbow) at ``t6``.

    ``t6``, ``shoulder`` and ``elbow`` broadcast together (shape S); vectors are returned as
    (x, y, z) tuples of arrays of shape S. Outside the reach (|K| > 1) the elbow square root
    is clipped to 0 and the caller's ``reachable`` flag says so. With ``phi`` (signed elbow
    angle, theta3 + beta) the elbow is set from it instead of from K(t6): near full stretch
    acos(K) cannot resolve small elbow angles, and there C barely depends on phi.
    With ``theta1`` the arm plane is given instead of taken from C (``shoulder`` is then
    ignored): ``r`` is the signed radial coordinate of C in that plane, which is how the
    solutions with C on or near axis 1 are resolved.
    """
    u, v, w, c0 = pose
    ct, st = np.cos(t6), np.sin(t6)
    x5 = (ct * u[0] - st * v[0], ct * u[1] - st * v[1], ct * u[2] - st * v[2])
    C = (c0[0] - geom.a5 * x5[0], c0[1] - geom.a5 * x5[1], c0[2] - geom.a5 * x5[2])
    rho = np.hypot(C[0], C[1])
    if theta1 is None:
        r = shoulder * rho
    else:
        r = np.cos(theta1) * C[0] + np.sin(theta1) * C[1]
    Px = r - geom.a1
    Py = geom.d1 - C[2]
    P2 = Px * Px + Py * Py
    K = (P2 - geom.k_sub) / geom.k_div
    if phi is None:
        sigma = elbow * np.sqrt(np.clip(1.0 - K * K, 0.0, None))
        X = geom.a2 * K + geom.L
        norm = P2
    else:
        sigma, K = np.sin(phi), np.cos(phi)
        X = geom.a2 * K + geom.L
        norm = np.sqrt(P2 * (geom.k_sub + geom.k_div * K))
    # exp(i (theta2 + theta3)) = (Px + i Py)(a2 K + L + i a2 sigma) exp(-i beta) / |P|^2.
    Y = geom.a2 * sigma
    n_cos = Px * X - Py * Y
    n_sin = Px * Y + Py * X
    c23_num = n_cos * geom.cos_beta + n_sin * geom.sin_beta
    s23_num = n_sin * geom.cos_beta - n_cos * geom.sin_beta
    P2 = norm
    z4 = (x5[1] * w[2] - x5[2] * w[1], x5[2] * w[0] - x5[0] * w[2],
          x5[0] * w[1] - x5[1] * w[0])
    return C, rho, r, K, sigma, P2, c23_num, s23_num, x5, z4


def branch_product(geom, pose, t6):
    """
    ``g(t6) = prod_b F_b(t6)``, with ``F_b = r |P|^2 f_b``: all square roots cancel.

    Per shoulder, ``F = F0 + sigma F1`` with sigma the elbow square root, so the product
    over the two elbows is ``F0^2 - (1 - K^2) F1^2``, real even outside the reach.

    :param t6: ndarray, shape (M,), rad.
    :return: ndarray, shape (M,).
    """
    u, v, w, c0 = pose
    ct, st = np.cos(t6), np.sin(t6)
    x5 = (ct * u[0] - st * v[0], ct * u[1] - st * v[1], ct * u[2] - st * v[2])
    C = (c0[0] - geom.a5 * x5[0], c0[1] - geom.a5 * x5[1], c0[2] - geom.a5 * x5[2])
    z4 = (x5[1] * w[2] - x5[2] * w[1], x5[2] * w[0] - x5[0] * w[2],
          x5[0] * w[1] - x5[1] * w[0])
    Q = C[0] * z4[0] + C[1] * z4[1]
    r = np.hypot(C[0], C[1]) * _SHOULDER_PAIR          # (2, M): front, back
    Px = r - geom.a1
    Py = geom.d1 - C[2]
    K = (Px * Px + Py * Py - geom.k_sub) / geom.k_div
    alpha = Px * geom.cos_beta + Py * geom.sin_beta
    gamma = Py * geom.cos_beta - Px * geom.sin_beta
    F0 = (geom.a2 * K + geom.L) * (gamma * Q + r * alpha * z4[2])
    F1 = geom.a2 * (alpha * Q - r * gamma * z4[2])
    pair = F0 * F0 - (1.0 - K * K) * F1 * F1
    return pair[0] * pair[1]


def branch_eval(geom, pose, t6, shoulder, elbow, angles=True, phi=None, theta1=None):
    """
    ``f_b(t6)`` and the DH angles of branch (shoulder, elbow).

    :param t6: ndarray, shape S (rad); ``shoulder``, ``elbow``: +-1, broadcast to S.
    :param phi: optional signed elbow angle (rad), replacing acos(K) (see _branch_terms).
    :param theta1: optional arm-plane angle (rad), replacing atan2(C_y, C_x); it broadcasts
        with t6 (see _branch_terms).
    :return: (f, theta, reachable): shapes S, S + (6,), S. ``theta`` is exact for the
        pose when f = 0 and ``reachable``. Without ``angles``, only f.
    """
    t6 = np.asarray(t6, dtype=float)
    C, rho, r, K, sigma, P2, c23n, s23n, x5, z4 = _branch_terms(
        geom, pose, t6, shoulder, elbow, phi, theta1)
    if theta1 is None:
        safe = rho > 1e-300
        inv_rho = shoulder / np.where(safe, rho, 1.0)
        c1 = np.where(safe, C[0] * inv_rho, 1.0)
        s1 = np.where(safe, C[1] * inv_rho, 0.0)
    else:
        c1, s1 = np.cos(theta1) + 0.0 * t6, np.sin(theta1) + 0.0 * t6
    c23 = c23n / P2
    s23 = s23n / P2
    f = -c23 * z4[2] - s23 * (c1 * z4[0] + s1 * z4[1])
    if not angles:
        return f
    # x3 = (c1 c23, s1 c23, -s23), y3 = (s1, -c1, 0), z3 = (-c1 s23, -s1 s23, -c23).
    theta1 = np.arctan2(s1, c1)
    theta3 = np.arctan2(sigma, K) - geom.beta
    theta23 = np.arctan2(s23, c23)
    z4_x3 = c23 * (c1 * z4[0] + s1 * z4[1]) - s23 * z4[2]
    z4_y3 = s1 * z4[0] - c1 * z4[1]
    theta4 = np.arctan2(z4_x3, -z4_y3)
    c4, s4 = np.cos(theta4), np.sin(theta4)
    x5_x3 = c23 * (c1 * x5[0] + s1 * x5[1]) - s23 * x5[2]
    x5_y3 = s1 * x5[0] - c1 * x5[1]
    x5_z3 = -s23 * (c1 * x5[0] + s1 * x5[1]) - c23 * x5[2]
    theta5 = np.arctan2(x5_z3, c4 * x5_x3 + s4 * x5_y3)
    theta = np.stack([theta1, theta23 - theta3, theta3, theta4, theta5,
                      np.broadcast_to(t6, theta1.shape)], axis=-1)
    reachable = np.abs(K) <= 1.0 + 1e-12
    if phi is not None:
        reachable = np.ones_like(f, dtype=bool)
    return f, theta, reachable


def pose_floats(T_base_flange, geom):
    """Return the 12 floats (u, v, w, c0) of a flange pose, for the scalar functions."""
    m = T_base_flange.tolist()
    wx, wy, wz = m[0][2], m[1][2], m[2][2]
    return (m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1], wx, wy, wz,
            m[0][3] - geom.d6 * wx, m[1][3] - geom.d6 * wy, m[2][3] - geom.d6 * wz)


def _as_floats(pose):
    """Return the 12 floats of :func:`pose_floats` from the vectors of :func:`pose_vectors`."""
    return tuple(float(x) for vec in pose for x in vec.tolist())


def _frame5(geom, P, t6):
    """
    Compute what every branch shares at ``t6`` (plain Python): x5, centre C, |C_xy|, z4.

    :param P: the 12 floats of :func:`pose_floats`.
    :return: (x5x, x5y, x5z, Cx, Cy, Cz, rho, z4x, z4y, z4z).
    """
    ux, uy, uz, vx, vy, vz, wx, wy, wz, cx, cy, cz = P
    ct, st = math.cos(t6), math.sin(t6)
    x5x, x5y, x5z = ct * ux - st * vx, ct * uy - st * vy, ct * uz - st * vz
    a5 = geom.a5
    Cx, Cy, Cz = cx - a5 * x5x, cy - a5 * x5y, cz - a5 * x5z
    return (x5x, x5y, x5z, Cx, Cy, Cz, math.hypot(Cx, Cy),
            x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx)


def branch_scalar(geom, P, t6, shoulder, elbow, angles=False):
    """
    ``f_b(t6)`` for one branch in plain Python; the same formulas as :func:`branch_eval`.

    :param P: the 12 floats of :func:`pose_floats`.
    :return: f (float); with ``angles``, (f, [theta1..theta6], K) where |K| <= 1 is reachable.
    """
    x5x, x5y, x5z, Cx, Cy, Cz, rho, z4x, z4y, z4z = _frame5(geom, P, t6)
    if rho > 1e-300:
        c1, s1 = shoulder * Cx / rho, shoulder * Cy / rho
    else:
        c1, s1 = 1.0, 0.0
    Px = shoulder * rho - geom.a1
    Py = geom.d1 - Cz
    P2 = Px * Px + Py * Py
    K = (P2 - geom.k_sub) / geom.k_div
    sigma = elbow * math.sqrt(1.0 - K * K) if -1.0 < K < 1.0 else 0.0
    X = geom.a2 * K + geom.L
    Y = geom.a2 * sigma
    n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
    c23 = (n_cos * geom.cos_beta + n_sin * geom.sin_beta) / P2
    s23 = (n_sin * geom.cos_beta - n_cos * geom.sin_beta) / P2
    f = -c1 * s23 * z4x - s1 * s23 * z4y - c23 * z4z
    if not angles:
        return f
    theta3 = math.atan2(sigma, min(max(K, -1.0), 1.0)) - geom.beta
    # x3 = (c1 c23, s1 c23, -s23), y3 = (s1, -c1, 0), z3 = (-c1 s23, -s1 s23, -c23).
    theta4 = math.atan2(z4x * c1 * c23 + z4y * s1 * c23 - z4z * s23, -(z4x * s1 - z4y * c1))
    c4, s4 = math.cos(theta4), math.sin(theta4)
    x4x, x4y, x4z = c4 * c1 * c23 + s4 * s1, c4 * s1 * c23 - s4 * c1, -c4 * s23
    theta5 = math.atan2(-(x5x * c1 * s23 + x5y * s1 * s23 + x5z * c23),
                        x5x * x4x + x5y * x4y + x5z * x4z)
    theta = [math.atan2(s1, c1), math.atan2(s23, c23) - theta3, theta3, theta4, theta5, t6]
    return f, theta, K


def _abs_branch_values(geom, P, t6):
    """
    |f_b(t6)| of the four branches in BRANCHES order (inf where out of reach), in one pass.

    The same formulas as :func:`branch_scalar`, sharing what the branches have in common.
    """
    x5x, x5y, x5z, Cx, Cy, Cz, rho, z4x, z4y, z4z = _frame5(geom, P, t6)
    if rho > 1e-300:
        c1, s1 = Cx / rho, Cy / rho
    else:
        c1, s1 = 1.0, 0.0
    radial = c1 * z4x + s1 * z4y          # for the front shoulder; the back one negates it
    out = []
    Py = geom.d1 - Cz
    for shoulder in (1.0, -1.0):
        Px = shoulder * rho - geom.a1
        P2 = Px * Px + Py * Py
        K = (P2 - geom.k_sub) / geom.k_div
        reachable = abs(K) <= 1.0 + 1e-12
        root = math.sqrt(1.0 - K * K) if -1.0 < K < 1.0 else 0.0
        X = geom.a2 * K + geom.L
        for elbow in (1.0, -1.0):
            if not reachable:
                out.append(math.inf)
                continue
            Y = geom.a2 * elbow * root
            n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
            c23 = (n_cos * geom.cos_beta + n_sin * geom.sin_beta) / P2
            s23 = (n_sin * geom.cos_beta - n_cos * geom.sin_beta) / P2
            out.append(abs(-shoulder * s23 * radial - c23 * z4z))
    return out


def _reach_cos(geom, P, t6, shoulder):
    """Return the elbow cosine K of one shoulder at t6 (plain Python; |K| > 1: no reach)."""
    _, _, _, _, _, Cz, rho, _, _, _ = _frame5(geom, P, t6)
    Px = shoulder * rho - geom.a1
    Py = geom.d1 - Cz
    return (Px * Px + Py * Py - geom.k_sub) / geom.k_div


def _branch_scalar_phi(geom, P, t6, shoulder, phi):
    """f_b at t6 with the elbow set by its signed angle phi: branch_eval's phi, in Python."""
    x5x, x5y, x5z, Cx, Cy, Cz, rho, z4x, z4y, z4z = _frame5(geom, P, t6)
    if rho > 1e-300:
        c1, s1 = shoulder * Cx / rho, shoulder * Cy / rho
    else:
        c1, s1 = 1.0, 0.0
    Px = shoulder * rho - geom.a1
    Py = geom.d1 - Cz
    K = math.cos(phi)
    X = geom.a2 * K + geom.L
    Y = geom.a2 * math.sin(phi)
    norm = math.sqrt((Px * Px + Py * Py) * (geom.k_sub + geom.k_div * K))
    n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
    c23 = (n_cos * geom.cos_beta + n_sin * geom.sin_beta) / norm
    s23 = (n_sin * geom.cos_beta - n_cos * geom.sin_beta) / norm
    return -c1 * s23 * z4x - s1 * s23 * z4y - c23 * z4z


def arm_measures(g, theta2, theta3, cos, sin):
    """
    Measure the shoulder and elbow branch: their signs are those of the results.

    :return: (radial reach of the wrist centre along x1 (m), sin(theta3 + beta)); ``cos``
        and ``sin`` are math's (floats) or numpy's (arrays).
    """
    t23 = theta2 + theta3
    return (g.a1 + g.a2 * cos(theta2) + g.a3 * cos(t23) - g.d4 * sin(t23),
            sin(theta3 + g.beta))
