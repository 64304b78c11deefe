"""
The paper's method, implemented faithfully (Wu, Kung, Lee, Chen, IEEE 2015).

See ``paper_notes.md``: IK as the root of ``Error(t6g) = Inv_g(t6g) - t6g``, in degrees.

For a guess t6g, eqs. (4)-(9) give the point C and theta1..3 for a chosen arm branch, eqs.
(11)-(13) give theta4..6 for a chosen wrist sign, and ``Inv_g(t6g)`` is the theta6 they
produce. Steps 1-6 search Error = 0 by the secant rule with the paper's point-replacement
and +-360 rules. This module is kept for comparison and for reproducing the paper's
figures; the default solver (``enumeration``, ``offset_wrist``) is exact where this one is
not (theta5 near 0). :func:`ik` is ``RobotModel.ik(..., method='paper')``, and
:func:`initial_guess` the paper's Step 1 guess (the a5 = 0 closed form).
"""

import math

import numpy as np

from . import offset_wrist
from .branch import Geometry, pose_floats
from .result import IKResult
from .transforms import pose_errors, wrap_angle

TWO_PI = 2.0 * math.pi

#: Error tolerance of Step 4 (degrees), as in the paper.
PAPER_TOLERANCE_DEG = 1e-10
#: Size of the second guess in Step 2 (degrees).
SECOND_POINT_DEG = 0.1


def inverse_given_t6(geom, P, t6g_deg, shoulder, elbow, wrist):
    """
    Eqs. (4)-(13) for one guess.

    :param P: the 12 floats of ``branch.pose_floats``.
    :param t6g_deg: guess of theta6 (deg), any real value.
    :param shoulder, elbow, wrist: +-1 branch signs (wrist = sign of theta5).
    :return: (inv_g_deg, theta) with theta the six DH angles (rad), or (nan, None) when
        the guess puts C out of reach or sin(theta5) = 0 (the paper divides by it).
    """
    ux, uy, uz, vx, vy, vz, wx, wy, wz, cx, cy, cz = P
    t = math.radians(t6g_deg)
    ct, st = math.cos(t), math.sin(t)
    Cx = cx - geom.a5 * (ct * ux - st * vx)
    Cy = cy - geom.a5 * (ct * uy - st * vy)
    Cz = cz - geom.a5 * (ct * uz - st * vz)
    theta1 = math.atan2(shoulder * Cy, shoulder * Cx)                  # (7a/b)
    c1, s1 = math.cos(theta1), math.sin(theta1)
    Px = Cx * c1 + Cy * s1 - geom.a1
    Py = geom.d1 - Cz
    K = (Px * Px + Py * Py - geom.k_sub) / geom.k_div                  # (9)
    if not -1.0 <= K <= 1.0:
        return float('nan'), None
    phi = elbow * math.acos(K)
    theta3 = phi - geom.beta
    theta2 = math.atan2(Py, Px) - math.atan2(geom.L * math.sin(phi),
                                             geom.a2 + geom.L * math.cos(phi))
    c23, s23 = math.cos(theta2 + theta3), math.sin(theta2 + theta3)
    # z3 = (-c1 s23, -s1 s23, -c23) in DH angles (the paper's (c1 c23, s1 c23, -s23)).
    z3w = -c1 * s23 * wx - s1 * s23 * wy - c23 * wz
    theta5 = wrist * math.acos(max(-1.0, min(1.0, z3w)))               # (11)
    s5 = math.sin(theta5)
    if s5 == 0.0:
        return float('nan'), None
    c4 = -(c1 * c23 * wx + s1 * c23 * wy - s23 * wz) / s5              # (12)
    s4 = -(s1 * wx - c1 * wy) / s5
    c6 = (-c1 * s23 * ux - s1 * s23 * uy - c23 * uz) / s5              # (13)
    s6 = -(-c1 * s23 * vx - s1 * s23 * vy - c23 * vz) / s5
    theta4, theta6 = math.atan2(s4, c4), math.atan2(s6, c6)
    return math.degrees(theta6), [theta1, theta2, theta3, theta4, theta5, theta6]


def error_deg(geom, P, t6g_deg, shoulder, elbow, wrist):
    """
    Evaluate the paper's ``Error(t6g)`` (deg), limited to (-180, 180]; NaN if undefined.

    :return: (error_deg, theta) as :func:`inverse_given_t6`.
    """
    inv_g, theta = inverse_given_t6(geom, P, t6g_deg, shoulder, elbow, wrist)
    if theta is None:
        return float('nan'), None
    return _limit_180(inv_g - t6g_deg), theta


def solve(geom, P, guess_deg, shoulder, elbow, wrist, tol_deg=PAPER_TOLERANCE_DEG,
          max_iterations=100):
    """
    Run Steps 1-6 of the paper from the initial guess ``guess_deg`` (Step 1).

    :return: (theta, iterations, error_deg): DH angles (rad) of the last point and the
        number of secant steps (Step 3 evaluations); theta is None when the search failed
        (undefined Error, or no convergence within ``max_iterations``).
    """
    t1 = _into_domain(guess_deg)
    e1, theta = error_deg(geom, P, t1, shoulder, elbow, wrist)            # Step 2
    if theta is None:
        return None, 0, e1
    if abs(e1) < tol_deg:
        return theta, 0, e1
    t2 = t1 + SECOND_POINT_DEG if e1 < 0.0 else t1 - SECOND_POINT_DEG
    e2, theta = error_deg(geom, P, t2, shoulder, elbow, wrist)
    if theta is None:
        return None, 0, e2
    for iteration in range(1, max_iterations + 1):
        if e2 == e1:
            return None, iteration, e2
        t3 = _into_domain(t1 - (t2 - t1) / (e2 - e1) * e1)              # Step 3, eq. (15)
        e3, theta = error_deg(geom, P, t3, shoulder, elbow, wrist)
        if theta is None:
            return None, iteration, e3
        if abs(e3) < tol_deg:                                           # Step 4
            return theta, iteration, e3
        if e1 * e2 > 0.0:                                               # Step 5
            if abs(e2) < abs(e1):
                t1, e1 = t2, e2
            t2, e2 = t3, e3
        else:
            if e3 * e2 < 0.0:
                t1, e1 = t2, e2
            t2, e2 = t3, e3
    return None, max_iterations, e2


def _limit_180(x_deg):
    """Map an angle difference into (-180, 180]."""
    y = math.fmod(x_deg, 360.0)
    if y > 180.0:
        y -= 360.0
    elif y <= -180.0:
        y += 360.0
    return y


def _into_domain(t_deg):
    """Keep a guess in the paper's extended domain (-540, 540] by shifting 360 deg."""
    while t_deg > 540.0:
        t_deg -= 360.0
    while t_deg <= -540.0:
        t_deg += 360.0
    return t_deg


def ik(model, T, seed_q):
    """
    Run the paper's Steps 1-6 on the seed's branch (or the home-nearest a5 = 0 guess).

    ``RobotModel.ik(T, seed, method='paper')``: the same checks, then this.

    :param T: ndarray (4, 4), a rigid tool pose (m). :param seed_q: ndarray (6,) or None.
    :return: IKResult.
    """
    g = model.geometry
    T_f = model.flange_pose(T)
    if seed_q is not None:
        theta_s = model.q_to_theta(seed_q)
        shoulder, elbow = model.arm_signs(theta_s)
        wrist = 1.0 if math.sin(theta_s[4]) >= 0.0 else -1.0
        guess = math.degrees(theta_s[5])
    else:
        guess_theta, guess_branch = spherical_guesses(g, T_f)
        if guess_theta.shape[0] == 0:
            return IKResult.failure('not_converged', "The paper's a5 = 0 initial guess "
                                    'does not exist for this pose (its wrist centre is out '
                                    'of reach); give a seed or use method="robust".')
        Qg = model.theta_to_q(guess_theta)
        i = int(np.argmin(np.max(np.abs(wrap_angle(Qg - model.home)), axis=-1)))
        shoulder, elbow = guess_branch[i]
        wrist = 1.0 if math.sin(guess_theta[i, 4]) >= 0.0 else -1.0
        guess = math.degrees(guess_theta[i, 5])
    P = pose_floats(T_f, g)
    theta, iterations, err = solve(g, P, guess, shoulder, elbow, wrist)
    if theta is None:
        return IKResult.failure('not_converged', "The paper's method did not converge "
                                '(Error = %.3g deg); use method="robust".' % err,
                                iterations)
    q = model.theta_to_q(np.array(theta))
    if seed_q is not None:
        q = q + TWO_PI * np.round((seed_q - q) / TWO_PI)
    pe, oe = pose_errors(model.fk(q), T)
    if not (pe <= model.tolerance and oe <= model.tolerance):
        return IKResult.failure('not_converged', "The paper's method stopped at a point "
                                'that misses the target by %.3g m, %.3g rad.' % (pe, oe),
                                iterations)
    return IKResult(True, q, 'success', iterations, float(pe), float(oe),
                    "Solved by the paper's method.", model.branch_of(q))


def spherical_guesses(geom, T_base_flange):
    """
    Solve a flange pose in closed form with a5 = 0: the paper's initial guesses.

    :return: (theta, branch) as ``offset_wrist.solve_all``.
    """
    sph = Geometry(geom.a1, geom.a2, geom.a3, 0.0, geom.d1, geom.d4, geom.d6)
    return offset_wrist.solve_all(sph, T_base_flange)


def initial_guess(model, T, like_q):
    """
    Make the paper's Step 1 guess: the a5 = 0 solution on the branch of ``like_q``.

    :param T: ndarray (4, 4), tool pose (m). :param like_q: ndarray (6,), rad, whose
        shoulder, elbow and wrist branch the guess must share.
    :return: ndarray (6,), rad, or None when that branch has no a5 = 0 solution.
    """
    theta, _ = spherical_guesses(model.geometry, model.flange_pose(T))
    want = model.branch_of(like_q)
    for th in theta:
        q = model.theta_to_q(th)
        if model.branch_of(q) == want:
            return q
    return None
