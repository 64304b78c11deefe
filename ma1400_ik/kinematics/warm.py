"""
The warm start in plain Python and numpy: the secant search along the seed's branch.

``RobotModel`` runs the compiled twins of these (``kernels.local_solve``) by default; these
are the reference the kernels are tested against (``kernels.ENABLED = False`` runs them).
"""

import numpy as np

from .branch import _branch_terms, _F_TOL, _NEWTON_H, branch_eval, branch_scalar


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
