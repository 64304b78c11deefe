"""
The warm start in plain Python and numpy: the secant search and the certificate.

The secant search follows the seed's branch to the nearest root; the certificate proves no
other solution is nearer the seed; :func:`path_block` runs both on many poses of a path at
once (the numpy ``ik_path``).

``RobotModel`` runs the compiled twins of these (``kernels.local_solve``,
``kernels.locally_unique``) by default; these are the reference the kernels are tested
against (``kernels.ENABLED = False`` runs them).
"""

import math

import numpy as np

from .branch import _branch_terms, _F_TOL, _NEWTON_H, arm_measures, branch_eval, branch_scalar
from .transforms import pose_errors

#: The warm-start fast path is used only within this distance (rad) of the seed.
WARM_RADIUS = 0.25

# The warm certificate (locally_unique and its batch twin): the separation its bounds prove
# is 2 step + CERT_SLACK; the sampled same-branch check looks SAMPLE_EXTRA further and
# wants f_b within LINEAR_TOL of its tangent line at these fractions of its window.
CERT_SLACK = 1e-6
SAMPLE_EXTRA = 0.02
SAMPLE_FRACTIONS = (-1.0, -0.5, 0.5, 1.0)
LINEAR_TOL = 0.5


def local_solve(geom, P, t6, shoulder, elbow, max_iterations=12):
    """
    Secant search for the root of f_b nearest ``t6`` along one branch.

    :return: (t6, f, iterations, slope): ``f`` is the residual at the returned ``t6`` and
        ``slope`` the last secant estimate of f_b' there (0 when unknown).
    """
    t0, f0 = t6, branch_scalar(geom, P, t6, shoulder, elbow)
    t1 = t0 + _NEWTON_H
    f1 = branch_scalar(geom, P, t1, shoulder, elbow)
    if abs(f0) <= _F_TOL:
        return t0, f0, 0, (f1 - f0) / _NEWTON_H
    for it in range(1, max_iterations + 1):
        if f1 == f0:
            return t1, f1, it, 0.0
        slope = (f1 - f0) / (t1 - t0)
        step = -f1 / slope
        if step > 0.05:
            step = 0.05
        elif step < -0.05:
            step = -0.05
        t0, f0 = t1, f1
        t1 = t1 + step
        f1 = branch_scalar(geom, P, t1, shoulder, elbow)
        if abs(f1) <= _F_TOL:
            return t1, f1, it, slope
    return t1, f1, max_iterations, 0.0


def local_solve_batch(geom, pose, t6, shoulder, elbow, max_iterations=20):
    """
    :func:`local_solve` for many poses at once, all on one branch (numpy).

    :param pose: :func:`pose_vectors`-like tuple whose vectors have shape (3, n): pose j in
        column j. :param t6: ndarray (n,), the starting guesses (rad).
    :return: (t6, f, slope, converged, K): ndarrays (n,); ``slope`` is the last secant
        estimate of f_b' (as ``local_solve`` returns it) and K the elbow cosine at t6.
    """
    t0 = np.array(t6, dtype=float)
    f0 = branch_eval(geom, pose, t0, shoulder, elbow, angles=False)
    t1 = t0 + _NEWTON_H
    f1 = branch_eval(geom, pose, t1, shoulder, elbow, angles=False)
    done = np.abs(f0) <= _F_TOL
    t_out, f_out, slope_out = t0.copy(), f0.copy(), (f1 - f0) / _NEWTON_H
    for _ in range(max_iterations):
        if np.all(done):
            break
        denom = t1 - t0
        slope = (f1 - f0) / np.where(denom != 0.0, denom, 1.0)
        step = np.clip(-f1 / np.where(slope != 0.0, slope, 1.0), -0.05, 0.05)
        t0, f0 = t1, f1
        t1 = t1 + np.where(done | (slope == 0.0), 0.0, step)
        f1 = branch_eval(geom, pose, t1, shoulder, elbow, angles=False)
        new = ~done & (np.abs(f1) <= _F_TOL) & (slope != 0.0)
        t_out = np.where(new, t1, t_out)
        f_out = np.where(new, f1, f_out)
        slope_out = np.where(new, slope, slope_out)
        done |= new
    K = _branch_terms(geom, pose, t_out, shoulder, elbow)[3]
    return t_out, f_out, slope_out, done, K


def locally_unique(g, P, t6, shoulder, elbow, K, step, slope):
    """
    Check that no other solution lies within ``step`` (rad, every joint) of the seed.

    Such a solution would be within 2 step of this one in every joint, so its theta6 lies
    in the window ``|t6' - t6| < w = 2 step``, over which C moves by at most a5 w:

    - other shoulder: theta1 differs by pi less the angle a5 w subtends at axis 1;
    - other elbow: theta3 differs by phi + phi' (or 2 pi minus it), with the elbow angle
      phi' bounded through |dK| <= (2 |P| a5 w + (a5 w)^2) / (2 a2 L);
    - same branch: f_b stays within 50 % of its tangent line at four points of the window
      (a sampled check, not a bound).
    """
    # 2 step (plus a hair for rounding) is both the theta6 window of the two bounds and
    # the separation they must prove; the sampled same-branch check looks wider.
    margin = 2.0 * step + CERT_SLACK
    ux, uy, uz, vx, vy, vz, wx, wy, wz, cx, cy, cz = P
    ct, st = math.cos(t6), math.sin(t6)
    Cx = cx - g.a5 * (ct * ux - st * vx)
    Cy = cy - g.a5 * (ct * uy - st * vy)
    Cz = cz - g.a5 * (ct * uz - st * vz)
    rho = math.hypot(Cx, Cy)
    moved = g.a5 * margin
    if not moved < rho or math.pi - math.asin(moved / rho) < margin:
        return False
    radial = shoulder * rho - g.a1
    dK = (2.0 * math.hypot(radial, g.d1 - Cz) * moved + moved * moved) / g.k_div
    phi_min = math.acos(min(1.0, K + dK))
    phi_max = math.acos(max(-1.0, K - dK))
    if 2.0 * phi_min < margin or 2.0 * math.pi - 2.0 * phi_max < margin:
        return False
    if slope == 0.0:      # the secant's last slope estimate of f_b' at t6
        return False
    window = 2.0 * step + SAMPLE_EXTRA
    for x in (a * window for a in SAMPLE_FRACTIONS):
        fx = branch_scalar(g, P, t6 + x, shoulder, elbow)
        if abs(fx - slope * x) > LINEAR_TOL * abs(slope * x):
            return False
    return True


def locally_unique_batch(g, pose, t6, shoulder, elbow, K, step, slope):
    """:func:`locally_unique` for many poses of one branch (numpy); bool (n,)."""
    margin = 2.0 * step + CERT_SLACK
    u, v, w, c0 = pose
    ct, st = np.cos(t6), np.sin(t6)
    C = [c0[i] - g.a5 * (ct * u[i] - st * v[i]) for i in range(3)]
    rho = np.hypot(C[0], C[1])
    moved = g.a5 * margin
    ok = (moved < rho) & (np.pi - np.arcsin(np.minimum(moved / rho, 1.0)) >= margin)
    radial = shoulder * rho - g.a1
    dK = (2.0 * np.hypot(radial, g.d1 - C[2]) * moved + moved * moved) / g.k_div
    phi_min = np.arccos(np.minimum(1.0, K + dK))
    phi_max = np.arccos(np.maximum(-1.0, K - dK))
    ok &= (2.0 * phi_min >= margin) & (2.0 * np.pi - 2.0 * phi_max >= margin)
    ok &= slope != 0.0
    x = np.array(SAMPLE_FRACTIONS)[:, None] * (2.0 * step + SAMPLE_EXTRA)
    fx = branch_eval(g, pose, t6 + x, shoulder, elbow, angles=False)
    ok &= np.all(np.abs(fx - slope * x) <= LINEAR_TOL * np.abs(slope * x), axis=0)
    return ok


def path_block(model, Ts, prev, rate, max_step):
    """
    Solve consecutive poses of a path at once, as the warm path would one by one.

    Newton on the branch of ``prev`` for every pose (theta6 guesses extrapolated at
    ``rate`` rad per pose), then per pose the warm path's acceptance: converged, within
    the limits at the winding nearest the previous pose's solution, on the same branch,
    FK-verified, within ``WARM_RADIUS`` and ``max_step`` of the previous solution, and
    certified nearest to it by ``warm.locally_unique``'s tests. Each accepted solution is
    therefore exactly the chain's answer for its pose.

    :param Ts: ndarray (n, 4, 4), rigid tool poses. :param prev: ndarray (6,), the
        solution before Ts[0] (rad).
    :return: (Q, t6, t6_start): the leading k poses accepted, Q (k, 6) and their t6
        (k,); t6_start is prev's theta6.
    """
    # Poses out of reach overflow to inf/NaN here; the acceptance tests reject those.
    with np.errstate(all='ignore'):
        return _path_block_values(model, Ts, prev, rate, max_step)


def _path_block_values(model, Ts, prev, rate, max_step):
    g = model.geometry
    theta_prev = model.q_to_theta(prev)
    shoulder, elbow = model.arm_signs(theta_prev)
    F = model.flange_pose(Ts)                             # (n, 4, 4)
    u, v, w, p = F[:, :3, 0].T, F[:, :3, 1].T, F[:, :3, 2].T, F[:, :3, 3].T
    pose = (u, v, w, p - g.d6 * w)
    t_start = float(theta_prev[5])
    guess = t_start + rate * np.arange(1, Ts.shape[0] + 1)
    t6, f, slope, converged, K = local_solve_batch(g, pose, guess, shoulder, elbow)
    _, theta, _ = branch_eval(g, pose, t6, shoulder, elbow)
    q = model.joint_sign * (theta - model._theta_shift)
    q = np.unwrap(np.vstack([prev, q]), axis=0)           # the winding nearest the last
    step = np.max(np.abs(np.diff(q, axis=0)), axis=1)
    q = q[1:]
    good = converged & (np.abs(f) <= 1e-13) & (np.abs(K) <= 1.0) & (step <= WARM_RADIUS)
    good &= model.within_limits(q)
    if max_step is not None:
        good &= step <= max_step
    th = model.q_to_theta(q)
    radial, elbow_sin = arm_measures(g, th[:, 1], th[:, 2], np.cos, np.sin)
    good &= (np.where(radial >= 0.0, 1.0, -1.0) == shoulder)
    good &= (np.where(elbow_sin >= 0.0, 1.0, -1.0) == elbow)
    pe, oe = pose_errors(model.fk(q), Ts)
    good &= (pe <= model.tolerance) & (oe <= model.tolerance)
    good &= locally_unique_batch(g, pose, t6, shoulder, elbow, K, step, slope)
    k = int(np.argmin(good)) if not good.all() else good.size
    return q[:k], t6[:k], t_start
