"""
An independent, slow IK reference for the tests: dense search over theta6.

It shares no solver code with ``ma1400_ik.kinematics``: the arm is solved here by the law of
cosines in the shoulder plane, the joint-4 axis comes from multiplying DH matrices, and the
roots of the coplanarity condition are found by sign changes on a dense grid and bisection.
Every root is then completed to six joints and checked by the model's FK.
"""

import numpy as np


def dh_matrix(theta, d, a, alpha):
    """One standard DH matrix per entry of ``theta`` (shape (N,)) -> (N, 4, 4)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    A = np.zeros(theta.shape + (4, 4))
    A[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
    A[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
    A[..., 2, 1], A[..., 2, 2], A[..., 2, 3], A[..., 3, 3] = sa, ca, d, 1.0
    return A


def _arm(model, C, shoulder, elbow):
    """theta1..3 (DH) placing the origin of frame 4 at C (N, 3); NaN where unreachable."""
    a, d = model.dh.a, model.dh.d
    theta1 = np.arctan2(shoulder * C[:, 1], shoulder * C[:, 0])
    radial = shoulder * np.hypot(C[:, 0], C[:, 1]) - a[0]
    height = C[:, 2] - d[0]
    forearm = np.hypot(a[2], d[3])
    dist2 = radial ** 2 + height ** 2
    cos_elbow = (dist2 - a[1] ** 2 - forearm ** 2) / (2 * a[1] * forearm)
    with np.errstate(invalid='ignore'):
        inner = elbow * np.arccos(cos_elbow)         # angle of the forearm w.r.t. link 2
    theta3 = inner - np.arctan2(d[3], a[2])
    # In the shoulder plane (x along the radial direction, y down), link 2 points at
    # angle theta2 and the forearm adds (a3 cos t3 - d4 sin t3, a3 sin t3 + d4 cos t3).
    fx = a[1] + a[2] * np.cos(theta3) - d[3] * np.sin(theta3)
    fy = a[2] * np.sin(theta3) + d[3] * np.cos(theta3)
    theta2 = np.arctan2(-height, radial) - np.arctan2(fy, fx)
    return np.stack([theta1, theta2, theta3], -1)


def reference_solutions(model, T_flange, n=40000):
    """
    Every DH solution of a flange pose (no base/tool), by dense search.

    :return: ndarray (k, 6) of DH angles, each FK-checked to 1e-9.
    """
    a, d, alpha = model.dh.a, model.dh.d, model.dh.alpha
    u, v, w, p = T_flange[:3, 0], T_flange[:3, 1], T_flange[:3, 2], T_flange[:3, 3]
    found = []
    for shoulder in (1.0, -1.0):
        for elbow in (1.0, -1.0):
            def f_of(t6):
                x5 = np.cos(t6)[:, None] * u - np.sin(t6)[:, None] * v
                C = p - d[5] * w - a[4] * x5
                th = _arm(model, C, shoulder, elbow)
                R03 = (dh_matrix(th[:, 0], d[0], a[0], alpha[0])
                       @ dh_matrix(th[:, 1], d[1], a[1], alpha[1])
                       @ dh_matrix(th[:, 2], d[2], a[2], alpha[2]))
                z3 = R03[:, :3, 2]
                return np.einsum('ij,ij->i', z3, np.cross(x5, w)), th, R03, x5

            t = np.linspace(-np.pi, np.pi, n + 1)
            f = f_of(t)[0]
            idx = np.flatnonzero(np.isfinite(f[:-1]) & np.isfinite(f[1:])
                                 & (f[:-1] * f[1:] <= 0.0))
            for i in idx:
                lo, hi, flo = t[i], t[i + 1], f[i]
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    fm = f_of(np.array([mid]))[0][0]
                    if fm * flo > 0.0:
                        lo, flo = mid, fm
                    else:
                        hi = mid
                t6 = np.array([0.5 * (lo + hi)])
                _, th, R03, x5 = f_of(t6)
                R03, x5 = R03[0, :3, :3], x5[0]
                z4_in3 = R03.T @ np.cross(x5, w)
                theta4 = np.arctan2(z4_in3[0], -z4_in3[1])
                R34 = dh_matrix(np.array([theta4]), d[3], a[3], alpha[3])[0, :3, :3]
                x5_in4 = (R03 @ R34).T @ x5
                theta5 = np.arctan2(x5_in4[1], x5_in4[0])
                found.append([th[0, 0], th[0, 1], th[0, 2], theta4, theta5, t6[0]])
    out = []
    for theta in found:
        T = model.dh.fk(np.array(theta))
        if np.abs(T - T_flange).max() < 1e-9:
            out.append(theta)
    return np.array(out).reshape(-1, 6)
