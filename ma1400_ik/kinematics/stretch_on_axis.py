"""
Solutions at full stretch with C on axis 1 at once, by a joint-space search (numba kernel).

There the reduction to theta6 is singular twice over: C on axis 1 leaves theta1 undefined
by C, and full stretch makes the two elbows meet at the reach boundary. The arm itself is
singular only once (J loses the elbow direction; with the offset wrist, C on axis 1 is no
singularity of J), so its solutions there are found in joint space instead:

1. Full stretch with C on axis 1 puts C at one of two points of the axis, and fixes
   theta2 and theta3. Where the circle C(theta6) of the pose passes within ``NEAR`` of one,
   its nearest theta6 fixes x5, z4 and theta5's axis; theta1 is then a root of
   z3(theta1) . z4 = cos(alpha4), and theta4, theta5 follow from the frames. This gives up
   to four exact double-singular configurations near the solutions.
2. There J is singular (the fold), and the solutions near a seed lie along its null
   direction v, about s = sqrt(2 t) away on either side: to second order the pose error
   e0 = J dq + t w, with w the flange's second derivative along v (``_across_the_fold``).
   Each of the two predictions is taken to a solution by Levenberg-Marquardt
   (``kernels.converge``: 7-10 us from there, against 35-55 us from the seed itself). Where
   neither lands (the model has no real s, or its predictions are too far off), the seed
   itself is. On 96 test poses (C 0..1e-4 m from the axis, the elbow 0..1e-4 rad from
   stretch) this finds the pose's source configuration in 76, against 55 from the seed alone.
3. The partner of a close pair across a fold lies along J's null direction, so where J is
   that near singular at a solution (``PARTNER_BELOW``), the partner's distance along that
   direction is predicted by the second-order model there (``_partner_step``, about
   -2 sigma / a: sigma J's smallest singular value, a the flange's curvature along v) and
   converged from. (Seeds at six fixed distances, 1e-7..1e-2 rad, on both sides, cost 12
   Levenberg-Marquardt runs per solution where this costs one; judged against the dense
   reference on the poses whose rows changed, they did no better.)

Every row is returned unverified: ``enumeration.verified_solutions`` and the numpy
enumeration FK-check and merge them with the reduction's rows.
"""

import math

import numpy as np

from .kernels import (_CONVERGE_TRIALS, _dh_step, _flange_error, _I_A1, _I_A2, _I_A5,
                      _I_BETA, _I_DH_CA, _I_DH_SA, _I_L, _I_SHIFT, _I_SIGN, _I_TOL, _kernel,
                      _wrap, arm_branch, converge, null_direction)

#: C's circle within this (m) of a stretch-on-axis point of C: search there. Judged on hunt
#: poses without this search, the reduction alone had defects on 2 of 20 poses with C 1e-5 m
#: from the axis and none of 37 at 1e-4 m or 18 at 1e-3 m (full stretch to 1e-5 rad).
NEAR = 2e-4
#: How far a double-singular seed, or a prediction from it, may move (rad) on its way to a
#: solution.
SEED_MOVE = 0.5
#: ``_across_the_fold``: the step (rad) of its second difference along J's null direction,
#: and the shift (in units of |J|^2) of the inverse iteration that finds that direction where
#: J is singular to rounding (its next singular value is about 1e-2 of its size).
FOLD_STEP, FOLD_SHIFT = 1e-4, 1e-12
#: A partner seed only where J's smallest singular value is below this fraction of its size:
#: a close pair across a fold (the failures without this search had 1e-7 and below; the
#: MA1400 pair 8e-6 rad apart at C 1e-5 m from the axis, 3.4e-7).
PARTNER_BELOW = 1e-5
#: Rows one pose can add: 4 seeds, up to three starts each (two predictions, then the seed
#: where neither lands near it), each with its partner.
MAX_ROWS = 12 * 2
#: A partner seed converges moving at most twice its step, and at least this (rad).
PARTNER_MOVE = 2e-7
#: Two rows of this search closer than this (rad, every joint) are kept once.
_SAME = 1e-9
#: A Levenberg-Marquardt end point solves the pose to this (m and rad), or is dropped: one
#: that stalls above it is a near miss (the pose just out of reach there), not a solution.
CONVERGED = 1e-12
#: A row of this search that stalled above STALLED (m + rad; exact ones reach 1e-16..1e-15)
#: within STALL_RADIUS (rad; model.MERGE_RADIUS's value) of another of its rows that did not
#: is dropped: it is that row's solution, or a point of the curved valley between it and its
#: close partner (seen: 2e-13, half way between a pair 1.7e-5 rad apart). The reduction's
#: rows are not FK-checked yet here, so they do not count.
STALLED, STALL_RADIUS = 1e-14, 1e-4
#: Every Levenberg-Marquardt run here stops once |e| has not halved over this many trials
#: (``kernels.converge``'s patience). Near the double singularity it otherwise crawls along
#: the valley of near-solutions for up to 300 trials, polishing a point of it at 1e-16 ..
#: 1e-12 or stalling above it at 1e-12 .. 1e-10.
PATIENCE = 16


@_kernel
def _seeds(params, P, out):
    """
    Fill ``out`` (4, 6) with the stretch-on-axis configurations nearest pose floats ``P``.

    :return: how many (DH angles, rad).
    """
    a1, R = params[_I_A1], params[_I_A2] + params[_I_L]
    h2 = R * R - a1 * a1
    if not h2 > 0.0:
        return 0
    a5 = params[_I_A5]
    ux, uy, uz, vx, vy, vz = P[0], P[1], P[2], P[3], P[4], P[5]
    wx, wy, wz = P[6], P[7], P[8]
    t3 = -params[_I_BETA]
    k = 0
    for side in (1.0, -1.0):
        t2 = math.atan2(side * math.sqrt(h2), -a1)
        # The frames at theta1 = 0 (C is on axis 1 for every theta1); C is frame 4's origin.
        r = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        for j, th in ((0, 0.0), (1, t2), (2, t3)):
            r = _dh_step(params, j, th, *r)
        W = (r[2], r[5], r[8])                             # z3 at theta1 = 0
        r = _dh_step(params, 3, 0.0, *r)
        Cx, Cy, Cz = r[9], r[10], r[11]
        # C(t6) = c0 - a5 x5(t6), x5 = cos t6 u - sin t6 v: the nearest point of the circle.
        dx, dy, dz = Cx - P[9], Cy - P[10], Cz - P[11]
        t6 = math.atan2(dx * vx + dy * vy + dz * vz, -(dx * ux + dy * uy + dz * uz))
        ct, st = math.cos(t6), math.sin(t6)
        x5x, x5y, x5z = ct * ux - st * vx, ct * uy - st * vy, ct * uz - st * vz
        gap = math.sqrt((P[9] - a5 * x5x - Cx) ** 2 + (P[10] - a5 * x5y - Cy) ** 2
                        + (P[11] - a5 * x5z - Cz) ** 2)
        if not gap <= NEAR:
            continue
        z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
        # z3(theta1) = Rz(theta1) W: A cos theta1 + B sin theta1 = cos(alpha4) - W_z z4_z.
        A = W[0] * z4x + W[1] * z4y
        B = W[0] * z4y - W[1] * z4x
        rho = math.hypot(A, B)
        if not rho > 0.0:
            continue
        ratio = max(-1.0, min(1.0, (params[_I_DH_CA + 3] - W[2] * z4z) / rho))
        centre, half = math.atan2(B, A), math.acos(ratio)
        for t1 in (centre + half, centre - half):
            r = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
            for j, th in ((0, t1), (1, t2), (2, t3)):
                r = _dh_step(params, j, th, *r)
            # z4 in frame 3 is (sin a4 sin t4, -sin a4 cos t4, cos a4).
            v0 = r[0] * z4x + r[3] * z4y + r[6] * z4z
            v1 = r[1] * z4x + r[4] * z4y + r[7] * z4z
            sa4 = params[_I_DH_SA + 3]
            t4 = math.atan2(v0 * sa4, -v1 * sa4)
            r = _dh_step(params, 3, t4, *r)
            # x5 = cos t5 x4 + sin t5 y4.
            t5 = math.atan2(r[1] * x5x + r[4] * x5y + r[7] * x5z,
                            r[0] * x5x + r[3] * x5y + r[6] * x5z)
            out[k, 0], out[k, 1], out[k, 2] = t1, t2, t3
            out[k, 3], out[k, 4], out[k, 5] = t4, t5, t6
            k += 1
    return k


@_kernel
def _solve6(M, b):
    """
    Solve M x = b in place (b (6,) becomes x) by Gaussian elimination with partial pivoting.

    M (6, 6) is overwritten. :return: False when M is singular or nearly so (a pivot below
    1e-12 of M's largest entry).
    """
    size = 0.0
    for r in range(6):
        for k in range(6):
            size = max(size, abs(M[r, k]))
    for c in range(6):
        p = c
        for r in range(c + 1, 6):
            if abs(M[r, c]) > abs(M[p, c]):
                p = r
        if not abs(M[p, c]) > 1e-12 * size:
            return False
        if p != c:
            for k in range(6):
                M[c, k], M[p, k] = M[p, k], M[c, k]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, 6):
            factor = M[r, c] / M[c, c]
            for k in range(c, 6):
                M[r, k] -= factor * M[c, k]
            b[r] -= factor * b[c]
    for r in range(5, -1, -1):
        s = b[r]
        for k in range(r + 1, 6):
            s -= M[r, k] * b[k]
        b[r] = s / M[r, r]
    return True


@_kernel
def _second_difference(params, P, q, v, J, e0, w):
    """
    Fill J (6, 6) and e0 (6,) at ``q`` (:func:`kernels._flange_error`) and ``w`` (6,).

    w = -(e(q + h v) + e(q - h v) - 2 e0) / h^2, h = ``FOLD_STEP``: the flange's second
    derivative along the joint direction ``v`` (6,).
    """
    J_step = np.empty((6, 6))
    vecs = np.empty((3, 6))
    e_plus, e_minus, step = vecs[0], vecs[1], vecs[2]
    _flange_error(params, q, P, J, e0)
    for j in range(6):
        step[j] = q[j] + FOLD_STEP * v[j]
    _flange_error(params, step, P, J_step, e_plus)
    for j in range(6):
        step[j] = q[j] - FOLD_STEP * v[j]
    _flange_error(params, step, P, J_step, e_minus)
    for r in range(6):
        w[r] = -(e_plus[r] + e_minus[r] - 2.0 * e0[r]) / (FOLD_STEP * FOLD_STEP)


@_kernel
def _across_the_fold(params, P, q, out):
    """
    Fill ``out`` (2, 6) with the solutions near a double-singular seed ``q`` (6,), predicted.

    At q, J has a null direction v (``kernels.null_direction``). To second order in a move
    dq + s v (dq normal to v), the flange pose error e0 (``kernels._flange_error``) is met
    where e0 = J dq + t w, t = s^2 / 2 and w = -(e(q + h v) + e(q - h v) - 2 e0) / h^2, the
    flange's second derivative along v: one linear system in (dq, t), (J + w v^T) x = e0
    with t = v . x. Where t > 0 the two predictions are q + dq +- sqrt(2 t) v, one each side
    of the fold.

    :return: 2, or 0 when the model has none (t <= 0: the pose is out of reach near q to
        second order, or a singular system).
    """
    mats = np.empty((2, 6, 6))
    J, J_step = mats[0], mats[1]
    vecs = np.empty((4, 6))
    e0, v, w, step = vecs[0], vecs[1], vecs[2], vecs[3]
    null_direction(params, P, q, v, FOLD_SHIFT)
    norm = 0.0
    for j in range(6):
        norm += v[j] * v[j]
    if not norm > 0.5:
        return 0
    _second_difference(params, P, q, v, J, e0, w)
    for r in range(6):
        for k in range(6):
            J_step[r, k] = J[r, k] + w[r] * v[k]
        step[r] = e0[r]
    if not _solve6(J_step, step):
        return 0
    t = 0.0
    for j in range(6):
        t += v[j] * step[j]
    if not t > 0.0:
        return 0
    s = math.sqrt(2.0 * t)
    for j in range(6):
        d = step[j] - t * v[j]
        out[0, j] = q[j] + d + s * v[j]
        out[1, j] = q[j] + d - s * v[j]
    return 2


@_kernel
def _partner_step(params, P, q, v):
    """
    Predict where along J's null direction ``v`` (6,) the partner of a solution ``q`` lies.

    Along q + s v (the move normal to v is of second order) the pose error is, to second
    order, e0 - s J v - s^2 w / 2, w the flange's second derivative along v; on
    u = J v / |J v| (J's left singular vector there, u . J dq = 0 for dq normal to v):
    b - sigma s - a s^2 / 2 = 0 with sigma = |J v|, a = u . w and b = u . e0. Of its two
    roots one is q itself (about b / sigma), the other the partner (about -2 sigma / a).

    :return: the partner's s (rad), or 0.0 when the model has none.
    """
    J = np.empty((6, 6))
    vecs = np.empty((2, 6))
    e0, w = vecs[0], vecs[1]
    _second_difference(params, P, q, v, J, e0, w)
    sigma2 = a_sigma = b_sigma = 0.0
    for r in range(6):
        jv = 0.0
        for k in range(6):
            jv += J[r, k] * v[k]
        sigma2 += jv * jv
        a_sigma += jv * w[r]
        b_sigma += jv * e0[r]
    sigma = math.sqrt(sigma2)
    if not (sigma > 0.0 and a_sigma != 0.0):
        return 0.0
    a, b = a_sigma / sigma, b_sigma / sigma
    disc = sigma2 + 2.0 * a * b
    if not disc >= 0.0:
        return 0.0
    return -(sigma + math.sqrt(disc)) / a


@_kernel
def _add(params, q, tol, pe, oe, theta, branch, n, first, stalled):
    """
    Append q's DH angles to theta at row n when q solves to ``tol`` and is new.

    New: no row from ``first`` on within ``_SAME``. ``stalled[n - first]`` records whether
    it stalled above ``STALLED`` (for :func:`_drop_stalled`). :return: the new row count.
    """
    if not (pe <= tol and oe <= tol) or n >= theta.shape[0]:
        return n
    for i in range(first, n):
        d = 0.0
        for j in range(6):
            x = params[_I_SIGN + j] * q[j] + params[_I_SHIFT + j] - theta[i, j]
            d = max(d, abs(_wrap(x)))
        if d <= _SAME:
            return n
    if n - first >= stalled.shape[0]:
        return n
    for j in range(6):
        theta[n, j] = params[_I_SIGN + j] * q[j] + params[_I_SHIFT + j]
    branch[n, 0], branch[n, 1] = arm_branch(params, theta[n, 1], theta[n, 2])
    stalled[n - first] = pe + oe > STALLED
    return n + 1


@_kernel
def _drop_stalled(theta, branch, first, n, stalled):
    """
    Drop the rows from ``first`` on flagged ``stalled`` that lie near another row.

    Near: within ``STALL_RADIUS`` of an unflagged row from ``first`` on (this search's own,
    solved to rounding). :return: the new row count (the rows kept keep their order).
    """
    drop = np.zeros(n - first, dtype=np.bool_)
    for i in range(first, n):
        if not stalled[i - first]:
            continue
        for k in range(first, n):
            if stalled[k - first]:
                continue
            d = 0.0
            for j in range(6):
                d = max(d, abs(_wrap(theta[i, j] - theta[k, j])))
            if d <= STALL_RADIUS:
                drop[i - first] = True
                break
    kept = first
    for i in range(first, n):
        if not drop[i - first]:
            for j in range(6):
                theta[kept, j] = theta[i, j]
            branch[kept, 0], branch[kept, 1] = branch[i, 0], branch[i, 1]
            kept += 1
    return kept


@_kernel
def stretch_axis_rows(params, P, T, theta, branch, n):
    """
    Append the solutions near full stretch with C on axis 1 to rows ``n``.. of ``theta``.

    :param P: ndarray (12,), the flange pose floats of tool pose ``T`` (4, 4).
    :param theta: ndarray (M, 6), DH angles (rad), and ``branch`` (M, 2) their (shoulder,
        elbow) signs: rows from n on are written while they fit.
    :return: the new row count (n when the pose is not near such a configuration).
    """
    buf = np.empty((4, 6))
    m = _seeds(params, P, buf)
    if m == 0:
        return n
    tol = min(params[_I_TOL], CONVERGED)
    vecs = np.empty((4, 6))
    q, base, direction, seed = vecs[0], vecs[1], vecs[2], vecs[3]
    starts = np.empty((3, 6))           # the predictions, then the seed itself
    stalled = np.zeros(MAX_ROWS, dtype=np.bool_)   # per row from ``first`` on (_add)
    first = n
    for s in range(m):
        for j in range(6):
            seed[j] = _wrap(params[_I_SIGN + j] * (buf[s, j] - params[_I_SHIFT + j]))
        k = _across_the_fold(params, P, seed, starts[:2])
        for j in range(6):
            starts[k, j] = seed[j]
        landed = False
        for i in range(k + 1):
            if i == k and landed:
                break               # the seed itself only where no prediction solved
            for j in range(6):
                q[j] = starts[i, j]
            pe, oe = converge(params, P, T, q, SEED_MOVE, _CONVERGE_TRIALS, PATIENCE)
            if not (pe <= tol and oe <= tol):
                continue
            # A prediction landed when it solved within SEED_MOVE of the seed (a far one,
            # from a nearly singular model, may have found an unrelated solution).
            far = 0.0
            for j in range(6):
                far = max(far, abs(_wrap(q[j] - seed[j])))
            landed = landed or far <= SEED_MOVE
            n = _add(params, q, tol, pe, oe, theta, branch, n, first, stalled)
            for j in range(6):
                base[j] = q[j]
            if null_direction(params, P, base, direction) > PARTNER_BELOW:
                continue            # no fold near: the reduction resolves any partner
            step = _partner_step(params, P, base, direction)
            if step == 0.0:
                continue
            for j in range(6):
                q[j] = base[j] + step * direction[j]
            pe, oe = converge(params, P, T, q, max(2.0 * abs(step), PARTNER_MOVE),
                              _CONVERGE_TRIALS, PATIENCE)
            n = _add(params, q, tol, pe, oe, theta, branch, n, first, stalled)
    return _drop_stalled(theta, branch, first, n, stalled)
