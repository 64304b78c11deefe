"""
An independent, slow IK reference for the tests: dense searches in three parametrisations.

It shares no solver code with ``ma1400_ik.kinematics``: the arm is solved here by the law of
cosines in the shoulder plane, the joint-4 axis comes from multiplying DH matrices, and the
roots of the coplanarity condition ``z3 . (x5 x w) = 0`` are found by sign changes on dense
grids and bisection. Three grids, each regular where another one is singular:

- theta6 (the origin C of frame 4 is then fixed; singular where C is on axis 1, because
  theta1 = atan2(C_y, C_x) is undefined there, and at full stretch or fold of the elbow);
- theta1 (the plane of the arm is then fixed and theta6 follows from C lying in it, two
  roots in closed form; regular where C is on axis 1);
- the signed elbow angle near each reach boundary (full stretch or fold), where the elbow
  angle, not theta6, resolves the solutions.

Every root is completed to six joints and checked by the model's DH FK; a root that solves
the pose only loosely (an ill-conditioned grid, as near full stretch with C near axis 1) is
first refined by Gauss-Newton on its own DH product with a finite-difference Jacobian. Each
row is then taken to the exact root it lies at by Newton's method at 40 significant digits
(mpmath, :func:`polish`), so that the rows are the roots themselves even where the pose pins
the joints only loosely. The union is deduplicated at ``REFERENCE_DUPLICATE`` (rad), keeping
the most accurate row.
"""

import math

import mpmath
import numpy as np

#: FK acceptance of a reference root (max abs entry of the 4 x 4 difference).
REFERENCE_FK = 1e-9
#: Rows of the reference closer than this (rad, every joint) are one solution; so are rows
#: within REFERENCE_MERGE whose connecting segment is a solution to REFERENCE_NOISE.
REFERENCE_DUPLICATE = 1e-6
REFERENCE_MERGE = 1e-4
REFERENCE_NOISE = 1e-14
#: A joint-space search's end point solves the pose to this (max abs entry), or is dropped.
REFERENCE_CONVERGED = 1e-12
#: Roots with an FK error (max abs entry) in this range are refined before the check.
REFERENCE_REFINE = (1e-14, 1e-6)
#: :func:`polish`: Newton's method at this many significant digits, ending when a step is
#: below ``POLISH_CONVERGED`` (rad) within ``POLISH_ITERATIONS``, never further than
#: ``POLISH_MOVE`` (rad) from the start. Rows found within ``POLISH_SAME`` (rad) of each other
#: are polished once.
POLISH_DIGITS, POLISH_CONVERGED, POLISH_ITERATIONS, POLISH_MOVE = 40, 1e-24, 60, 1e-3
#: From this step on, a step larger than the one before ends :func:`polish` (no root near).
POLISH_SETTLE = 5
POLISH_SAME = 1e-12


def dh_matrix(theta, d, a, alpha):
    """One standard DH matrix per entry of ``theta`` (shape (N,)) -> (N, 4, 4)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    A = np.zeros(theta.shape + (4, 4))
    A[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
    A[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
    A[..., 2, 1], A[..., 2, 2], A[..., 2, 3], A[..., 3, 3] = sa, ca, d, 1.0
    return A


def _plane_arm(model, theta1, radial, height, inner):
    """theta1..3 (DH) for the arm plane at theta1, C at (radial, height) in it, elbow ``inner``."""
    a, d = model.dh.a, model.dh.d
    theta3 = inner - np.arctan2(d[3], a[2])
    # In the shoulder plane (x along the radial direction, y down), link 2 points at
    # angle theta2 and the forearm adds (a3 cos t3 - d4 sin t3, a3 sin t3 + d4 cos t3).
    fx = a[1] + a[2] * np.cos(theta3) - d[3] * np.sin(theta3)
    fy = a[2] * np.sin(theta3) + d[3] * np.cos(theta3)
    theta2 = np.arctan2(-height, radial) - np.arctan2(fy, fx)
    return np.stack([theta1, theta2, theta3], -1)


def _cos_elbow(model, radial, height):
    a, d = model.dh.a, model.dh.d
    forearm = np.hypot(a[2], d[3])
    return (radial ** 2 + height ** 2 - a[1] ** 2 - forearm ** 2) / (2 * a[1] * forearm)


def _arm(model, C, shoulder, elbow):
    """theta1..3 (DH) placing the origin of frame 4 at C (N, 3); NaN where unreachable."""
    a, d = model.dh.a, model.dh.d
    theta1 = np.arctan2(shoulder * C[:, 1], shoulder * C[:, 0])
    radial = shoulder * np.hypot(C[:, 0], C[:, 1]) - a[0]
    height = C[:, 2] - d[0]
    with np.errstate(invalid='ignore'):
        inner = elbow * np.arccos(_cos_elbow(model, radial, height))
    return _plane_arm(model, theta1, radial, height, inner)


class _Pose:
    """The flange pose split for the searches: u, v, w, p and the DH columns."""

    def __init__(self, model, T_flange):
        self.model = model
        self.a, self.d, self.alpha = model.dh.a, model.dh.d, model.dh.alpha
        self.u, self.v, self.w = T_flange[:3, 0], T_flange[:3, 1], T_flange[:3, 2]
        self.p = T_flange[:3, 3]
        self.T = T_flange

    def x5(self, t6):
        return np.cos(t6)[:, None] * self.u - np.sin(t6)[:, None] * self.v

    def centre(self, t6):
        return self.p - self.d[5] * self.w - self.a[4] * self.x5(t6)

    def condition(self, th, t6):
        """z3 . (x5 x w) for arm angles th (N, 3) and theta6 (N,); also R03 (N, 4, 4)."""
        a, d, alpha = self.a, self.d, self.alpha
        R03 = (dh_matrix(th[:, 0], d[0], a[0], alpha[0])
               @ dh_matrix(th[:, 1], d[1], a[1], alpha[1])
               @ dh_matrix(th[:, 2], d[2], a[2], alpha[2]))
        z3 = R03[:, :3, 2]
        return np.einsum('ij,ij->i', z3, np.cross(self.x5(t6), self.w)), R03

    def complete(self, th, t6):
        """Six DH angles from arm angles th (3,) and theta6 (float)."""
        a, d, alpha, w = self.a, self.d, self.alpha, self.w
        _, R03 = self.condition(th[None], np.array([t6]))
        R03 = R03[0, :3, :3]
        x5 = self.x5(np.array([t6]))[0]
        z4_in3 = R03.T @ np.cross(x5, w)
        theta4 = np.arctan2(z4_in3[0], -z4_in3[1])
        R34 = dh_matrix(np.array([theta4]), d[3], a[3], alpha[3])[0, :3, :3]
        x5_in4 = (R03 @ R34).T @ x5
        theta5 = np.arctan2(x5_in4[1], x5_in4[0])
        return [th[0], th[1], th[2], theta4, theta5, t6]


def _bisect(f, lo, hi, flo, iterations=60):
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if fm * flo > 0.0:
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


#: A grid value below this that is a local minimum of |f| is examined for a near-double root.
_DIP = 1e-5
#: |f| at a dip's extremum below this is a double root (the pose is on a fold to rounding).
_TOUCH = 1e-15


def _golden_min(f, lo, hi, iterations=80):
    """Minimise f over [lo, hi] by golden-section search; return the argument."""
    r = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def _roots_on_grid(f_grid, f_scalar, x):
    """
    Roots of f on the grid x (f_grid: values on x, NaN where undefined).

    Sign changes are bisected. A local minimum of |f| without a sign change (two roots
    within one grid cell, near a fold) is searched for the extremum of f between its
    neighbours: past zero, both crossings are bisected; touching zero, it is a double root.
    """
    f = f_grid
    finite = np.isfinite(f)
    idx = np.flatnonzero(finite[:-1] & finite[1:] & (f[:-1] * f[1:] <= 0.0))
    out = [_bisect(f_scalar, x[i], x[i + 1], f[i]) for i in idx]
    af = np.abs(np.where(finite, f, np.inf))
    dips = np.flatnonzero((af[1:-1] < _DIP) & (af[1:-1] <= af[:-2]) & (af[1:-1] <= af[2:])
                          & (f[:-2] * f[1:-1] > 0.0) & (f[2:] * f[1:-1] > 0.0)) + 1
    for i in dips:
        sign = np.sign(f[i])
        lo, hi = x[i - 1], x[i + 1]
        xm = _golden_min(lambda y: sign * f_scalar(y), lo, hi)
        fm = f_scalar(xm)
        if not np.isfinite(fm):
            continue
        if sign * fm < 0.0:
            out.append(_bisect(f_scalar, lo, xm, f[i - 1]))
            out.append(_bisect(f_scalar, xm, hi, fm))
        elif abs(fm) <= _TOUCH:
            out.append(xm)
    return out


def _theta6_search(pose, n):
    found = []
    t = np.linspace(-np.pi, np.pi, n + 1)
    for shoulder in (1.0, -1.0):
        for elbow in (1.0, -1.0):
            def f_of(t6):
                th = _arm(pose.model, pose.centre(t6), shoulder, elbow)
                return pose.condition(th, t6)[0], th

            for t6 in _roots_on_grid(f_of(t)[0], lambda x: f_of(np.array([x]))[0][0], t):
                th = f_of(np.array([t6]))[1][0]
                if np.all(np.isfinite(th)):
                    found.append(pose.complete(th, t6))
    return found


def _theta1_search(pose, n):
    """Fix the arm plane (theta1); theta6 puts C in it: a5 (A cos t6 - B sin t6) = D."""
    found = []
    a, d = pose.a, pose.d
    c0 = pose.p - d[5] * pose.w
    x = np.linspace(-np.pi, np.pi, n + 1)
    for root in (1.0, -1.0):
        for elbow in (1.0, -1.0):
            def f_of(theta1):
                c1, s1 = np.cos(theta1), np.sin(theta1)
                A = -s1 * pose.u[0] + c1 * pose.u[1]
                B = -s1 * pose.v[0] + c1 * pose.v[1]
                D = -s1 * c0[0] + c1 * c0[1]
                R = np.hypot(A, B)
                with np.errstate(invalid='ignore', divide='ignore'):
                    t6 = -np.arctan2(B, A) + root * np.arccos(D / (a[4] * R))
                t6 = np.pi - np.mod(np.pi - t6, 2.0 * np.pi)
                C = pose.centre(np.nan_to_num(t6))
                radial = c1 * C[:, 0] + s1 * C[:, 1] - a[0]
                height = C[:, 2] - d[0]
                with np.errstate(invalid='ignore'):
                    inner = elbow * np.arccos(_cos_elbow(pose.model, radial, height))
                th = _plane_arm(pose.model, theta1, radial, height, inner)
                f = pose.condition(np.nan_to_num(th), np.nan_to_num(t6))[0]
                bad = ~(np.isfinite(t6) & np.all(np.isfinite(th), axis=1))
                return np.where(bad, np.nan, f), th, t6

            for t1 in _roots_on_grid(f_of(x)[0], lambda y: f_of(np.array([y]))[0][0], x):
                _, th, t6 = f_of(np.array([t1]))
                if np.isfinite(t6[0]) and np.all(np.isfinite(th)):
                    found.append(pose.complete(th[0], t6[0]))
    return found


def _elbow_search(pose, n_boundary, n_elbow, width=3e-3):
    """Near each reach boundary, the signed elbow angle psi (inner = psi or pi - psi)."""
    found = []
    a = pose.a
    t = np.linspace(-np.pi, np.pi, n_boundary + 1)
    for shoulder in (1.0, -1.0):
        def reach(t6):
            C = pose.centre(t6)
            radial = shoulder * np.hypot(C[:, 0], C[:, 1]) - a[0]
            return _cos_elbow(pose.model, radial, C[:, 2] - pose.d[0]), C, radial

        k = reach(t)[0]
        for level in (1.0, -1.0):
            excess = k * level - 1.0            # > 0 out of reach
            idx = np.flatnonzero(np.isfinite(excess[:-1]) & (excess[:-1] * excess[1:] <= 0.0))
            for i in idx:
                # Bisect to the boundary and keep the end that is out of reach (or on it),
                # so that [tb, far] brackets every cos_elbow = level cos(psi).
                out, inside = (t[i], t[i + 1]) if excess[i] >= 0.0 else (t[i + 1], t[i])
                far = inside
                for _ in range(80):
                    mid = 0.5 * (out + inside)
                    if reach(np.array([mid]))[0][0] * level - 1.0 >= 0.0:
                        out = mid
                    else:
                        inside = mid
                tb = out
                far = tb + np.sign(far - tb) * (t[1] - t[0])

                def t6_of(psi):
                    # Solve cos_elbow(t6) = level cos(psi) between tb and far (vectorised).
                    target = level * np.cos(psi)
                    lo, hi = np.full(psi.shape, tb), np.full(psi.shape, far)
                    klo = reach(lo)[0] - target
                    for _ in range(80):
                        mid = 0.5 * (lo + hi)
                        km = reach(mid)[0] - target
                        same = km * klo > 0.0
                        lo, klo = np.where(same, mid, lo), np.where(same, km, klo)
                        hi = np.where(same, hi, mid)
                    return 0.5 * (lo + hi)

                def f_of(psi):
                    t6 = t6_of(psi)
                    _, C, radial = reach(t6)
                    theta1 = np.arctan2(shoulder * C[:, 1], shoulder * C[:, 0])
                    inner = psi if level > 0 else np.pi - psi
                    th = _plane_arm(pose.model, theta1, radial, C[:, 2] - pose.d[0], inner)
                    # psi beyond what [tb, far] brackets: undefined here.
                    bracketed = reach(np.array([far]))[0][0] * level <= np.cos(psi)
                    f = pose.condition(th, t6)[0]
                    return np.where(bracketed, f, np.nan), th, t6

                s = np.linspace(-width, width, n_elbow + 1)
                for psi in _roots_on_grid(f_of(s)[0], lambda y: f_of(np.array([y]))[0][0], s):
                    _, th, t6 = f_of(np.array([psi]))
                    found.append(pose.complete(th[0], t6[0]))
    return found


def _stretch_axis_search(pose, n, near=1e-2):
    """
    Full stretch with C on axis 1 at once: theta2, theta3 fixed there, theta1 on a grid.

    C is then one of two points of axis 1. theta6 is where the pose's circle C(t6) passes
    nearest (a grid and golden section); the coplanarity condition's roots in theta1 give
    configurations within about that distance of the solutions, which a damped Gauss-Newton
    (:func:`_converge`) takes to them. The partner of a close pair across the fold lies
    along the Jacobian's least singular direction: seeds on both sides of it are converged
    too.
    """
    a, d = pose.a, pose.d
    reach = a[1] + np.hypot(a[2], d[3])
    if reach <= abs(a[0]):
        return []
    found = []
    t = np.linspace(-np.pi, np.pi, 3601)
    for height in (np.sqrt(reach ** 2 - a[0] ** 2), -np.sqrt(reach ** 2 - a[0] ** 2)):
        target = np.array([0.0, 0.0, d[0] + height])

        def gap(t6):
            return np.linalg.norm(pose.centre(np.atleast_1d(t6)) - target, axis=1)

        i = int(np.argmin(gap(t)))
        t6 = _golden_min(lambda x: gap(x)[0], t[i - 1], t[(i + 1) % len(t)])
        if gap(t6)[0] > near:
            continue
        # radial = -a1 puts C on axis 1 for every theta1; inner = 0 is full stretch.
        x = np.linspace(-np.pi, np.pi, n + 1)

        def f_of(theta1):
            th = _plane_arm(pose.model, theta1, np.full(theta1.shape, -a[0]),
                            np.full(theta1.shape, height), np.zeros(theta1.shape))
            return pose.condition(th, np.full(theta1.shape, t6))[0], th

        for t1 in _roots_on_grid(f_of(x)[0], lambda y: f_of(np.array([y]))[0][0], x):
            seed = np.array(pose.complete(f_of(np.array([t1]))[1][0], t6))
            row = _converge(pose.model, pose.T, seed)
            if not _converged(pose, row):
                continue
            found.append(row)
            direction = np.linalg.svd(_jacobian(pose.model, pose.T, row))[2][-1]
            for step in (3e-7, 3e-6, 3e-5, 3e-4, 3e-3, 3e-2):
                for sign in (1.0, -1.0):
                    other = _converge(pose.model, pose.T, row + sign * step * direction,
                                      max_move=3.0 * step)
                    if _converged(pose, other):
                        found.append(other)
    return found


def _converged(pose, theta):
    """
    Tell whether a damped Gauss-Newton end point solves the pose to REFERENCE_CONVERGED.

    One that stalls above it is a near miss (the pose just out of reach there).
    """
    return np.abs(pose.model.dh.fk(theta) - pose.T).max() <= REFERENCE_CONVERGED


def _jacobian(model, T_flange, theta, h=1e-7):
    """Central-difference Jacobian (12, 6) of the top three rows of FK(theta) - T_flange."""
    probes = np.concatenate([theta + h * np.eye(6), theta - h * np.eye(6)])
    D = (_dh_product(model, probes) - T_flange)[:, :3].reshape(12, 12)
    return ((D[:6] - D[6:]) / (2.0 * h)).T


def _converge(model, T_flange, theta, max_move=0.5, iterations=150):
    """
    Levenberg-Marquardt on the top three rows of FK(theta) - T_flange, from ``theta`` (6,).

    Each damped step is tried at lengths 1, 0.3, 0.1 and 0.03; the damping starts at |e|^2
    and is divided by 4 when one of them lowers the largest entry of the error, multiplied
    by 8 otherwise. No angle moves further than ``max_move`` from the start.
    :return: the best angles found.
    """
    def error(th):
        return (_dh_product(model, th[None])[0] - T_flange)[:3].ravel()

    start, best = theta.copy(), theta.copy()
    e = error(best)
    lam = float(e @ e)
    for _ in range(iterations):
        if not np.abs(e).max() > 0.0:
            break
        J = _jacobian(model, T_flange, best)
        A = J.T @ J
        if lam > 1e6 * np.trace(A):
            break
        try:
            step = -np.linalg.solve(A + (lam + 1e-20 * np.trace(A)) * np.eye(6), J.T @ e)
        except np.linalg.LinAlgError:          # J exactly singular and lam 0
            lam = 8.0 * lam + 1e-30
            continue
        for length in (1.0, 0.3, 0.1, 0.03):
            trial = best + length * step
            e_trial = error(trial)
            if (np.abs(trial - start).max() <= max_move
                    and np.abs(e_trial).max() < np.abs(e).max()):
                best, e, lam = trial, e_trial, lam / 4.0
                break
        else:
            lam = 8.0 * lam + 1e-30
    return best


def reference_solutions(model, T_flange, n=40000, singular=False):
    """
    Every DH solution of a flange pose (no base/tool), by dense search.

    :param n: grid points of the theta6 (and, with ``singular``, theta1) search.
    :param singular: also run the theta1 and elbow-angle searches (slower; needed where C
        is on or near axis 1 and at full stretch or fold).
    :return: ndarray (k, 6) of DH angles, each FK-checked to ``REFERENCE_FK``, one row per
        solution.
    """
    pose = _Pose(model, T_flange)
    found = _theta6_search(pose, n)
    if singular:
        found += _theta1_search(pose, n)
        found += _elbow_search(pose, 4096, 4000)
        found += _stretch_axis_search(pose, 3600)
    rows, errors = [], []
    for theta in found:
        theta = np.array(theta)
        err = np.abs(model.dh.fk(theta) - T_flange).max()
        if REFERENCE_REFINE[0] < err <= REFERENCE_REFINE[1]:
            theta = _refine(model, T_flange, theta)
            err = np.abs(model.dh.fk(theta) - T_flange).max()
        if err < REFERENCE_FK:
            rows.append(theta)
            errors.append(err)
    if not rows:
        return np.zeros((0, 6))
    rows, errors = _polished(model, T_flange, rows, errors)
    order = np.argsort(errors, kind='stable')
    rows, errors = np.array(rows)[order], np.array(errors)[order]
    keep = []
    for i, r in enumerate(rows):
        if not any(_same_solution(model, T_flange, r, rows[j], errors[i], errors[j])
                   for j in keep):
            keep.append(i)
    return rows[keep]


def _polished(model, T_flange, rows, errors):
    """
    Take each row to the exact root it lies at (:func:`polish`), where it converges.

    Near a fold the pose pins the joints only loosely, and a double-precision refinement
    stops up to 1e-4 rad from the root (at an FK error near 1e-13): two such rows of one
    root would stay apart, and a row between a close pair would match neither. A row whose
    Newton iteration does not converge (a pair of roots the pose's rounding made complex,
    leaving a near-root only) is kept as it is. Rows closer than ``POLISH_SAME`` are
    polished once.
    :return: (rows, errors) as lists.
    """
    out_rows, out_errors, done = [], [], []
    for theta, err in zip(rows, errors):
        for start, polished in done:
            if np.max(np.abs(np.angle(np.exp(1j * (theta - start))))) <= POLISH_SAME:
                break
        else:
            polished = polish(model, T_flange, theta)
            done.append((theta, polished))
        if polished is not None:
            theta = polished
            err = np.abs(model.dh.fk(theta) - T_flange).max()
        if err < REFERENCE_FK:
            out_rows.append(theta)
            out_errors.append(err)
    return out_rows, out_errors


def _dh_entries(model):
    """Return (a, d, cos alpha, sin alpha) per joint as mpf, rounded to 0 as the DH table does."""
    out = []
    for a, d, alpha in zip(model.dh.a, model.dh.d, model.dh.alpha):
        ca, sa = math.cos(alpha), math.sin(alpha)
        ca, sa = (0.0 if abs(ca) < 1e-15 else ca), (0.0 if abs(sa) < 1e-15 else sa)
        out.append(tuple(mpmath.mpf(float(v)) for v in (a, d, ca, sa)))
    return out


def _frames_mp(entries, theta):
    """
    Joint axes and origins, and the flange frame, of DH angles, in mpmath.

    :param entries: per joint (a, d, cos alpha, sin alpha) as mpf.
    :return: (axes, origins, R, p): the z axis and origin of frames 0..5 (the axes of joints
        1..6, as 3-lists), and the flange rotation (3 x 3 nested lists) and position.
    """
    one, zero = mpmath.mpf(1), mpmath.mpf(0)
    R = [[one, zero, zero], [zero, one, zero], [zero, zero, one]]
    p = [zero, zero, zero]
    axes, origins = [], []
    for (a, d, ca, sa), th in zip(entries, theta):
        axes.append([R[0][2], R[1][2], R[2][2]])
        origins.append(p)
        ct, st = mpmath.cos(th), mpmath.sin(th)
        # The DH matrix's columns: x = (ct, st, 0), y = (-st ca, ct ca, sa),
        # z = (st sa, -ct sa, ca), origin (a ct, a st, d).
        yx, yy, zx, zy = -st * ca, ct * ca, st * sa, -ct * sa
        p = [r[0] * a * ct + r[1] * a * st + r[2] * d + p[i] for i, r in enumerate(R)]
        R = [[r[0] * ct + r[1] * st, r[0] * yx + r[1] * yy + r[2] * sa,
              r[0] * zx + r[1] * zy + r[2] * ca] for r in R]
    return axes, origins, R, p


def _newton_system(entries, R_target, p_target, theta):
    """
    Six equations of the pose and their Jacobian (6 x 6), in mpmath.

    The equations: the position error, and the skew part of R(theta)^T R_target (zero where
    R(theta) is the rotation nearest R_target, its polar factor: the double-precision
    R_target is orthonormal only to rounding). The Jacobian is the geometric one: columns
    z x (p - o) and R^T z for each joint axis z through o, exact for the orientation rows
    where R(theta) = R_target.
    """
    axes, origins, R, p = _frames_mp(entries, theta)
    M = [[sum(R[k][i] * R_target[k][j] for k in range(3)) for j in range(3)]
         for i in range(3)]
    r = [p[0] - p_target[0], p[1] - p_target[1], p[2] - p_target[2],
         (M[1][2] - M[2][1]) / 2, (M[2][0] - M[0][2]) / 2, (M[0][1] - M[1][0]) / 2]
    J = [[None] * 6 for _ in range(6)]
    for j, (z, o) in enumerate(zip(axes, origins)):
        u = [p[i] - o[i] for i in range(3)]
        J[0][j] = z[1] * u[2] - z[2] * u[1]
        J[1][j] = z[2] * u[0] - z[0] * u[2]
        J[2][j] = z[0] * u[1] - z[1] * u[0]
        for i in range(3):
            J[3 + i][j] = R[0][i] * z[0] + R[1][i] * z[1] + R[2][i] * z[2]
    return r, J


def _solve_mp(J, b):
    """Solve J x = b (6 x 6 nested lists, 6-list) by Gaussian elimination, partial pivoting."""
    M = [list(row) + [b[i]] for i, row in enumerate(J)]
    for c in range(6):
        pivot = max(range(c, 6), key=lambda i: abs(M[i][c]))
        if M[pivot][c] == 0:
            raise ZeroDivisionError('singular Jacobian')
        M[c], M[pivot] = M[pivot], M[c]
        for i in range(c + 1, 6):
            f = M[i][c] / M[c][c]
            M[i] = [M[i][k] - f * M[c][k] for k in range(7)]
    x = [None] * 6
    for i in range(5, -1, -1):
        x[i] = (M[i][6] - sum(M[i][k] * x[k] for k in range(i + 1, 6))) / M[i][i]
    return x


def polish(model, T_flange, theta):
    """
    Newton's method on the pose at ``POLISH_DIGITS`` digits, from DH angles ``theta`` (6,).

    It converges to a simple root in a few steps and to a double one linearly.
    :return: the root rounded to floats (6,), or None when it does not converge within
        ``POLISH_ITERATIONS`` steps and ``POLISH_MOVE`` of the start.
    """
    with mpmath.workdps(POLISH_DIGITS):
        entries = _dh_entries(model)
        R_target = [[mpmath.mpf(float(T_flange[i, j])) for j in range(3)] for i in range(3)]
        p_target = [mpmath.mpf(float(T_flange[i, 3])) for i in range(3)]
        start = [mpmath.mpf(float(x)) for x in theta]
        x, last = list(start), math.inf
        for k in range(POLISH_ITERATIONS):
            r, J = _newton_system(entries, R_target, p_target, x)
            try:
                dx = _solve_mp(J, [-v for v in r])
            except ZeroDivisionError:
                return None
            x = [x[j] + dx[j] for j in range(6)]
            size = max(abs(v) for v in dx)
            if size < POLISH_CONVERGED:
                return np.array([float(v) for v in x])
            # Near a root the steps shrink (halving at a double one); growing ones, after
            # the first few, mean there is none near (a complex pair) and it wanders.
            if (max(abs(x[j] - start[j]) for j in range(6)) > POLISH_MOVE
                    or (k >= POLISH_SETTLE and size > last)):
                return None
            last = size
    return None


def _dh_product(model, thetas):
    """Flange poses (N, 4, 4) of DH angles (N, 6), as products of :func:`dh_matrix`."""
    T = np.broadcast_to(np.eye(4), (len(thetas), 4, 4))
    for i in range(6):
        T = T @ dh_matrix(thetas[:, i], model.dh.d[i], model.dh.a[i], model.dh.alpha[i])
    return T


def _refine(model, T_flange, theta, h=1e-6, iterations=40, max_move=1e-4):
    """
    Gauss-Newton on the 12 entries of the pose error, from ``theta`` (6,), DH angles (rad).

    Central differences give the Jacobian; a step is kept only where the largest entry of
    the error falls, and no angle moves further than ``max_move`` from where it started.
    :return: the refined angles (``theta`` itself when nothing improved).
    """
    def error(th):
        return (_dh_product(model, th[None])[0] - T_flange)[:3].ravel()

    start, best = theta.copy(), theta.copy()
    e = error(best)
    for _ in range(iterations):
        probes = np.concatenate([best + h * np.eye(6), best - h * np.eye(6)])
        D = (_dh_product(model, probes) - T_flange)[:, :3].reshape(12, 12)
        J = ((D[:6] - D[6:]) / (2.0 * h)).T
        step = np.linalg.lstsq(J, -e, rcond=None)[0]
        trial = best + step
        if np.abs(trial - start).max() > max_move:
            break
        e_trial = error(trial)
        if not np.abs(e_trial).max() < np.abs(e).max():
            break
        best, e = trial, e_trial
    return best


def same_solution(model, T_flange, r, s):
    """
    Tell whether DH rows ``r`` and ``s`` (6,) are one solution of the flange pose.

    By the reference's own rule, :func:`_same_solution`.
    """
    def error(theta):
        return np.abs(model.dh.fk(theta) - T_flange).max()

    return _same_solution(model, T_flange, r, s, error(r), error(s))


def _same_solution(model, T_flange, r, s, err_r, err_s):
    """
    Tell whether two reference rows are one solution.

    Closer than ``REFERENCE_DUPLICATE``, or within ``REFERENCE_MERGE`` with the straight
    segment between them solving the pose as well as they do (to ``REFERENCE_NOISE``): a
    double root found twice. Two distinct roots have a residual bump between them. Or, where
    that segment leaves a curved valley of solutions, its midpoint taken back to the
    solutions (:func:`_converge`) lands between the two, at least a quarter of the gap from
    each: at two distinct roots it falls onto one of them or stays above the bound.
    """
    step = np.angle(np.exp(1j * (s - r)))
    gap = np.max(np.abs(step))
    if gap <= REFERENCE_DUPLICATE:
        return True
    if gap > REFERENCE_MERGE:
        return False
    bound = 2.0 * max(err_r, err_s) + REFERENCE_NOISE
    worst = max(np.abs(model.dh.fk(r + a * step) - T_flange).max() for a in (0.25, 0.5, 0.75))
    if worst <= bound:
        return True
    # A curved valley of solutions to rounding (full stretch with C on axis 1 at once): the
    # midpoint, taken back to the solutions, stays between the two rows.
    mid = _converge(model, T_flange, r + 0.5 * step, max_move=0.5 * gap)
    if np.abs(model.dh.fk(mid) - T_flange).max() > bound:
        return False
    return min(np.max(np.abs(np.angle(np.exp(1j * (mid - x))))) for x in (r, s)) >= 0.25 * gap
