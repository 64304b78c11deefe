"""
Compiled enumeration of every IK solution (numba, from this source): ``ik_all`` and cold ``ik``.

The same method as ``offset_wrist.solve_all`` (read its module docstring first), written as
plain loops over floats so numba compiles it (``kernels._kernel``):

1. g, the product of the four branch functions, sampled at 32 points; a 32-point DFT gives
   its degree-10 trigonometric coefficients and the rounding noise of its values;
2. its real roots isolated on a 512-point grid by the rigorous interval tests, subdivided
   16-fold where undecided, and closed by safeguarded Newton;
3. each root given the branch whose f_b vanishes there and polished on f_b;
4. the stretches where g is below its noise (and the roots that would not polish) scanned
   branch by branch: sign changes closed by the Illinois method, dips of |f_b| refined to
   their extremum, reach boundaries (full stretch or fold) searched over the elbow angle;
5. where C passes within ``_AXIS_NEAR`` of axis 1, the theta1 search instead of the theta6
   search there;
6. every row FK-verified, duplicates merged, 2 pi windings within the limits added and the
   rows ordered by their distance from a reference.

The kernels leave to ``offset_wrist``'s searches (the caller runs ``solve_all``) the poses
whose structure they do not handle: a branch that vanishes all along (a continuum), g
degenerate, a spherical wrist, or an output that would not fit.
Those kernels return ``HANDOFF``.

Names as in ``kernels``: ``params`` (``kernels.pack_model``), ``F`` the flange pose (4, 4),
``T`` the tool pose (4, 4), ``P`` the 12 floats (u, v, w, c0) of ``F``, ``q`` joint values
and ``theta`` DH angles (rad).
"""

import math

import numpy as np

from . import offset_wrist as ow
from .branch import _F_TOL, _NEWTON_H
from .kernels import (_branch_terms, _I_A1, _I_A2, _I_A5, _I_BETA, _I_COS_BETA, _I_D1, _I_HI,
                      _I_K_DIV, _I_K_SUB, _I_L, _I_LO, _I_SHIFT, _I_SIGN, _I_SIN_BETA,
                      _I_SPHERICAL, _I_TOL, _I_WARM_RADIUS, _kernel, _refine_within_limits,
                      _warm_solve, _wrap, all_finite, arm_branch, branch_angles, branch_value,
                      CERTIFIED, fk_residual, flange_floats, INVALID_POSE, INVALID_SEED,
                      is_rigid, NO_RESULT, one_curve, refine, REFINE_ABOVE, REFINE_BELOW,
                      REFINE_MOVE, terms_angles, TWO_PI, VERIFIED, warm_branch)
from .stretch_on_axis import stretch_axis_rows
from .warm import CERT_SLACK

#: Returned by the kernels for a pose they leave to ``offset_wrist.solve_all``.
HANDOFF = -1
#: Returned when ``Q_out`` is full (the caller grows it).
FULL = -2

_N = ow._N_SAMPLES
_D = ow._POLY_DEGREE
_J = np.arange(_N)
_DFT_COS = np.cos(2.0 * np.pi * np.outer(np.arange(_N // 2 + 1), _J) / _N)
_DFT_SIN = np.sin(2.0 * np.pi * np.outer(np.arange(_N // 2 + 1), _J) / _N)
_SAMPLE_T6 = ow._SAMPLE_T6
_GRID = ow._GRID
_GRID_T = ow._GRID_T
_GRID_COS = np.ascontiguousarray(ow._GRID_COS)
_GRID_SIN = np.ascontiguousarray(ow._GRID_SIN)
_SUBDIVIDE = ow._SUBDIVIDE
_LEVELS = ow._LEVELS
# Offsets of a subdivision's points from its interval's start, per level (the sub-interval
# width sub of level L is 2 pi / _GRID / _SUBDIVIDE^(L + 1)): the inner ends j sub
# (j = 1 .. _SUBDIVIDE - 1) and the midpoints (j + 1/2) sub (j = 0 .. _SUBDIVIDE - 1).
_SUB_WIDTH = 2.0 * np.pi / _GRID / float(_SUBDIVIDE) ** np.arange(1, _LEVELS + 1)
_SUB_COS = np.cos(np.multiply.outer(_SUB_WIDTH, np.arange(1, _SUBDIVIDE)))
_SUB_SIN = np.sin(np.multiply.outer(_SUB_WIDTH, np.arange(1, _SUBDIVIDE)))
_MID_COS = np.cos(np.multiply.outer(_SUB_WIDTH, np.arange(_SUBDIVIDE) + 0.5))
_MID_SIN = np.sin(np.multiply.outer(_SUB_WIDTH, np.arange(_SUBDIVIDE) + 0.5))
_MAX_UNDECIDED = ow._MAX_UNDECIDED
_AXIS_COS, _AXIS_SIN = ow._AXIS_COS, ow._AXIS_SIN
_AXIS_NEAR = ow._AXIS_NEAR
_SELECT_TOL, _POLISH_ABOVE = ow._SELECT_TOL, ow._POLISH_ABOVE
_GOLDEN, _TOUCH, _DIP_DEPTH = ow._GOLDEN, ow._TOUCH, ow._DIP_DEPTH
#: The psi grid of a reach boundary is first sampled at every _PSI_STRIDE-th point (and at
#: psi = 0). The rest of the grid is evaluated only in the spans between neighbouring
#: samples that do not stay further from zero than _PSI_MARGIN times the largest step of
#: the span and its neighbours (plus _DIP_DEPTH) with no sign change (``_psi_spans``).
_PSI_STRIDE, _PSI_MARGIN = 4, 4.0
assert (ow._PSI_POINTS - 1) % _PSI_STRIDE == 0, 'the psi grid must end on a screening sample'
_SCAN_STEP = ow._SCAN_STEP
#: Moves of a window end's closed-form theta1, by the bisection's stop width, before that
#: bisection takes over (``_axis_window_edge``).
_EDGE_STEPS = 8
_REACH = 1.0 + 1e-12           # |K| up to this is within reach (as offset_wrist)
_K_ROUNDING = 1e-15            # |K| this close below _REACH is at the boundary to rounding
_CAP_INTERVALS = 4096          # undecided intervals of one subdivision level
_CAP_SPANS = 256               # brackets of g, flat stretches, scan windows
_CAP_RAW = 256                 # unverified rows of one pose
#: Rows ``verified_solutions`` may write: its output arrays need this many.
CAP_ROWS = _CAP_RAW
_WINDINGS = (-2.0, -1.0, 0.0, 1.0, 2.0)


# --------------------------------------------------------------------------------------------
# g and its coefficients.
# --------------------------------------------------------------------------------------------

@_kernel
def branch_product(params, P, t6):
    """``g(t6)``: ``branch.branch_product`` at one theta6 (rad)."""
    a5 = params[_I_A5]
    ct, st = math.cos(t6), math.sin(t6)
    x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
    Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
    wx, wy, wz = P[6], P[7], P[8]
    z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
    Q = Cx * z4x + Cy * z4y
    rho = math.hypot(Cx, Cy)
    a2, L, cb, sb = params[_I_A2], params[_I_L], params[_I_COS_BETA], params[_I_SIN_BETA]
    g = 1.0
    for shoulder in (1.0, -1.0):
        r = rho * shoulder
        Px = r - params[_I_A1]
        Py = params[_I_D1] - Cz
        K = (Px * Px + Py * Py - params[_I_K_SUB]) / params[_I_K_DIV]
        alpha = Px * cb + Py * sb
        gamma = Py * cb - Px * sb
        F0 = (a2 * K + L) * (gamma * Q + r * alpha * z4z)
        F1 = a2 * (alpha * Q - r * gamma * z4z)
        g *= F0 * F0 - (1.0 - K * K) * F1 * F1
    return g


@_kernel
def _trig(a, b, t):
    """``sum_k a_k cos(k t) + b_k sin(k t)`` and its derivative, k = 0..10."""
    c1, s1 = math.cos(t), math.sin(t)
    ck, sk = 1.0, 0.0
    g, g1 = a[0], 0.0
    for k in range(1, _D + 1):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        g += a[k] * ck + b[k] * sk
        g1 += k * (b[k] * ck - a[k] * sk)
    return g, g1


@_kernel
def _trig_points(a, b, x, live, every, n, second, out0, out1, work):
    """
    Evaluate two of g's sums at x[i] for each i < n that is ``live`` (or each, with ``every``).

    Fills out0, out1 (n,) there with g and g', bit for bit :func:`_trig`'s values, or with
    ``second`` with g' and g'', bit for bit :func:`_trig2`'s: the same operations per point,
    with the harmonics of all points advanced together (independent chains instead of one
    serial recurrence per point). :param work: ndarray (4, >= n), scratch.
    """
    c1, s1, ck, sk = work[0], work[1], work[2], work[3]
    for i in range(n):
        if every or live[i]:
            c1[i], s1[i] = math.cos(x[i]), math.sin(x[i])
            ck[i], sk[i] = 1.0, 0.0
            out0[i], out1[i] = (0.0 if second else a[0]), 0.0
    for k in range(1, _D + 1):
        for i in range(n):
            if every or live[i]:
                c, s = ck[i] * c1[i] - sk[i] * s1[i], sk[i] * c1[i] + ck[i] * s1[i]
                ck[i], sk[i] = c, s
                if second:
                    out0[i] += k * (b[k] * c - a[k] * s)
                    out1[i] -= k * k * (a[k] * c + b[k] * s)
                else:
                    out0[i] += a[k] * c + b[k] * s
                    out1[i] += k * (b[k] * c - a[k] * s)


@_kernel
def _trig2(a, b, t):
    """Evaluate :func:`_trig` and the second derivative."""
    c1, s1 = math.cos(t), math.sin(t)
    ck, sk = 1.0, 0.0
    g, g1, g2 = a[0], 0.0, 0.0
    for k in range(1, _D + 1):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        g += a[k] * ck + b[k] * sk
        g1 += k * (b[k] * ck - a[k] * sk)
        g2 -= k * k * (a[k] * ck + b[k] * sk)
    return g, g1, g2


#: Order of the Taylor model of g in :func:`_taylor_bounds` (exact derivatives below it).
_TAYLOR = 8                 # written out there term by term


@_kernel
def _derivative_bounds(a, b, M):
    """Fill ``M`` (_TAYLOR + 1,): M[j] = sum_k k^j (|a_k| + |b_k|) bounds |g^(j)| everywhere."""
    for j in range(_TAYLOR + 1):
        M[j] = 0.0
    for k in range(_D + 1):
        c, p = abs(a[k]) + abs(b[k]), 1.0
        for j in range(_TAYLOR + 1):
            M[j] += p * c
            p *= k


@_kernel
def _taylor_bounds(a, b, M, t, h):
    """
    Bound g and g' from below over [t - h, t + h] by g's Taylor model at t (rigorous).

    g^(j)(t) exactly for j < _TAYLOR, each with a rounding slack of 1e-13 M[j], and the
    remainder from M[_TAYLOR] (:func:`_derivative_bounds`). Where g is flat compared with
    its spectrum (near-double roots, near-flat g), this is far sharper than the bounds from
    M[2], M[3] alone, and it decides intervals those would subdivide.

    :return: (lower bound of |g|, lower bound of |g'|); negative where none is proven.
    """
    c1, s1 = math.cos(t), math.sin(t)
    ck, sk = 1.0, 0.0
    # g^(j)(t), j = 0..7: harmonic k contributes k^j times u, v, -u, -v (j mod 4).
    d0, d1, d2, d3, d4, d5, d6, d7 = a[0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(1, _D + 1):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        u, v = a[k] * ck + b[k] * sk, b[k] * ck - a[k] * sk
        k2 = k * k
        k4 = k2 * k2
        d0 += u
        d1 += k * v
        d2 -= k2 * u
        d3 -= k2 * k * v
        d4 += k4 * u
        d5 += k4 * k * v
        d6 -= k4 * k2 * u
        d7 -= k4 * k2 * k * v
    # Sum over j of (|g^(j)| + slack) h^j / j! for g (j >= 1), h^(j-1) / (j-1)! for g' (j >= 2).
    h2, h3, h4 = h * h / 2.0, h * h * h / 6.0, h ** 4 / 24.0
    h5, h6, h7, h8 = h ** 5 / 120.0, h ** 6 / 720.0, h ** 7 / 5040.0, h ** 8 / 40320.0
    e = 1e-13
    t1, t2, t3 = abs(d1) + e * M[1], abs(d2) + e * M[2], abs(d3) + e * M[3]
    t4, t5, t6, t7 = abs(d4) + e * M[4], abs(d5) + e * M[5], abs(d6) + e * M[6], \
        abs(d7) + e * M[7]
    spread0 = t1 * h + t2 * h2 + t3 * h3 + t4 * h4 + t5 * h5 + t6 * h6 + t7 * h7 + M[8] * h8
    spread1 = t2 * h + t3 * h2 + t4 * h3 + t5 * h4 + t6 * h5 + t7 * h6 + M[8] * h7
    return abs(d0) - e * M[0] - spread0, abs(d1) - e * M[1] - spread1


@_kernel
def _trig_batch(a, b, cl, sl, oc, os_, work, g, g1, g2, derivatives):
    """
    Evaluate :func:`_trig` (with ``derivatives``, :func:`_trig2`) at m points t + offset_j.

    :param cl, sl: cos and sin of t. :param oc, os_: ndarray (m,), the offsets' cosines and
        sines (the points' own come by the addition formula). :param work: ndarray (4, >= m),
        scratch. Fills g, g1, g2 (m,). The harmonics advance for all points together:
        independent chains instead of one serial recurrence per point.
    """
    m = oc.shape[0]
    c1, s1, ck, sk = work[0], work[1], work[2], work[3]
    for j in range(m):
        c1[j] = ck[j] = cl * oc[j] - sl * os_[j]
        s1[j] = sk[j] = sl * oc[j] + cl * os_[j]
        g[j] = a[0] + a[1] * ck[j] + b[1] * sk[j]
        if derivatives:
            g1[j] = b[1] * ck[j] - a[1] * sk[j]
            g2[j] = -(a[1] * ck[j] + b[1] * sk[j])
    for k in range(2, _D + 1):
        for j in range(m):
            c, s = ck[j] * c1[j] - sk[j] * s1[j], sk[j] * c1[j] + ck[j] * s1[j]
            ck[j], sk[j] = c, s
            g[j] += a[k] * c + b[k] * s
            if derivatives:
                g1[j] += k * (b[k] * c - a[k] * s)
                g2[j] -= k * k * (a[k] * c + b[k] * s)


@_kernel
def _spectrum(params, P, a, b):
    """
    Fill ``a``, ``b`` (11,) with g's coefficients; return (ok, m2, noise).

    ``ok`` is False where g vanishes or is no clean degree-10 polynomial (its spectrum
    beyond degree 10 is more than rounding); m2 bounds |g''| and ``noise`` the rounding of
    g's values, as in ``offset_wrist._candidate_t6``.
    """
    samples = np.empty(_N)
    for j in range(_N):
        samples[j] = branch_product(params, P, _SAMPLE_T6[j])
    scale, tail, tail_sum = 0.0, 0.0, 0.0
    for k in range(_N // 2 + 1):
        re, im = 0.0, 0.0
        for j in range(_N):
            re += samples[j] * _DFT_COS[k, j]
            im -= samples[j] * _DFT_SIN[k, j]
        re *= 2.0 / _N
        im *= 2.0 / _N
        mag = math.hypot(re, im)
        scale = max(scale, mag)
        if k <= _D:
            a[k] = re
            b[k] = -im
        else:
            tail = max(tail, mag)
            tail_sum += mag
    if scale == 0.0 or tail > 1e-8 * scale:
        return False, 0.0, 0.0
    a[0] *= 0.5
    m2, total = 0.0, 0.0
    for k in range(_D + 1):
        m2 += k * k * (abs(a[k]) + abs(b[k]))
        total += abs(a[k]) + abs(b[k])
    return True, m2, 20.0 * tail_sum + 5e-15 * total


@_kernel
def _sort_spans(lo, hi, n):
    """Sort the first n spans (lo[i], hi[i]) by lo (insertion sort, stable)."""
    for i in range(1, n):
        x, y = lo[i], hi[i]
        j = i - 1
        while j >= 0 and lo[j] > x:
            lo[j + 1], hi[j + 1] = lo[j], hi[j]
            j -= 1
        lo[j + 1], hi[j + 1] = x, y


@_kernel
def _merge_spans(lo, hi, n, gap):
    """Merge the first n spans that overlap or lie within ``gap``; return the new count."""
    _sort_spans(lo, hi, n)
    if n == 0:
        return 0
    m = 0
    for i in range(1, n):
        if lo[i] > hi[m] + gap:
            m += 1
            lo[m], hi[m] = lo[i], hi[i]
        elif hi[i] > hi[m]:
            hi[m] = hi[i]
    return m + 1


@_kernel
def _push_flat(flat_lo, flat_hi, n, lo, hi):
    """Append span [lo, hi], joined to the last one when within 1e-3 rad; new count or -1."""
    if n > 0 and flat_lo[n - 1] <= lo <= flat_hi[n - 1] + 1e-3:
        flat_hi[n - 1] = max(flat_hi[n - 1], hi)
        return n
    if n == flat_lo.shape[0]:
        return -1
    flat_lo[n], flat_hi[n] = lo, hi
    return n + 1


@_kernel
def _on_axis(params, P, lo, hi):
    """
    Tell whether C stays within ``_AXIS_HANDOFF`` of axis 1 for all theta6 in [lo, hi].

    C moves at most a5 per radian of theta6, so |C_xy(lo)| + a5 (hi - lo) bounds it.
    """
    a5 = params[_I_A5]
    ct, st = math.cos(lo), math.sin(lo)
    cx = P[9] - a5 * (ct * P[0] - st * P[3])
    cy = P[10] - a5 * (ct * P[1] - st * P[4])
    return math.hypot(cx, cy) + a5 * (hi - lo) < ow._AXIS_HANDOFF


@_kernel
def _roots_of_g(params, P, a, b, m2, noise, near_axis, roots, flat_lo, flat_hi, counts):
    """
    Isolate and close the real roots of g in [0, 2 pi) (``offset_wrist._candidate_t6``).

    Fills ``roots`` and the flat stretches ``flat_lo``/``flat_hi`` (merged within 1e-3 rad),
    and ``counts`` = (roots, flats). With ``near_axis`` (the axis search runs), an undecided
    interval where C stays within ``_AXIS_HANDOFF`` of axis 1 is dropped, not subdivided:
    the axis search answers there, and a root or flat of g there would be discarded anyway.
    :return: False when a buffer would overflow.
    """
    # One allocation per kind of buffer (rows are views): an allocation costs about as much
    # as a hundred flops here.
    buf = np.empty((12, _CAP_INTERVALS))
    lo, hi, glo, ghi = buf[0], buf[1], buf[2], buf[3]          # this level's intervals
    nlo, nhi, nglo, nghi = buf[4], buf[5], buf[6], buf[7]      # the next level's
    # g' and g'' at each interval's midpoint, filled when it is made by a subdivision.
    mid1, mid2, nmid1, nmid2 = buf[8], buf[9], buf[10], buf[11]
    spans = np.empty((11, _CAP_SPANS))             # rows 7.. are _trig_points' scratch
    br_lo, br_hi, br_glo, br_ghi = spans[0], spans[1], spans[2], spans[3]
    unique = np.empty(_CAP_INTERVALS, dtype=np.bool_)
    # This level's candidates (intervals that may hold a root), then its undecided ones.
    ints = np.empty((2, _CAP_INTERVALS), dtype=np.int64)
    cand, kept = ints[0], ints[1]
    # g' and g'' at the grid's candidates' midpoints (level 0), and their scratch.
    grid_mid = np.empty((7, _GRID))
    small = np.empty((6, _SUBDIVIDE))
    work, inner, mid0 = small[:4], small[4, :_SUBDIVIDE - 1], small[5]
    # m3 bounds the third derivative of g, so |g''| <= |g''(mid)| + (w / 2) m3 over an
    # interval of width w: a local bound on |g''|, far below m2 away from g's sharpest bends.
    M = np.empty(_TAYLOR + 1)
    _derivative_bounds(a, b, M)
    m3 = M[3]
    # g on the grid a quarter turn at a time: at t + m pi / 2 each harmonic k is its value
    # at t turned by k m quarter turns, so per harmonic class k mod 4 two sums at t give g
    # at all four points (half the products of summing each point).
    quarter = _GRID // 4
    for i in range(quarter):
        A0 = A1 = A2 = A3 = B0 = B1 = B2 = B3 = 0.0
        for k in range(_D + 1):
            c, s = _GRID_COS[i, k], _GRID_SIN[i, k]
            x = a[k] * c + b[k] * s           # harmonic k at t
            y = b[k] * c - a[k] * s           # ... a quarter turn on
            r = k % 4
            if r == 0:
                A0 += x
                B0 += y
            elif r == 1:
                A1 += x
                B1 += y
            elif r == 2:
                A2 += x
                B2 += y
            else:
                A3 += x
                B3 += y
        glo[i] = A0 + A1 + A2 + A3
        glo[i + quarter] = A0 + B1 - A2 - B3
        glo[i + 2 * quarter] = A0 - A1 + A2 - A3
        glo[i + 3 * quarter] = A0 - B1 - A2 + B3
    for i in range(_GRID):
        ghi[i] = glo[i + 1] if i + 1 < _GRID else glo[0]
        lo[i], hi[i] = _GRID_T[i], _GRID_T[i + 1]
    n = _GRID
    nb = nf = 0
    width = 2.0 * math.pi / _GRID
    for level in range(_LEVELS):
        bound = width * width / 8.0 * m2 + noise
        nc = 0
        for i in range(n):
            if glo[i] * ghi[i] <= 0.0 or min(abs(glo[i]), abs(ghi[i])) <= bound:
                cand[nc] = i
                nc += 1
        if level == 0:
            for c in range(nc):
                grid_mid[0, c] = 0.5 * (lo[cand[c]] + hi[cand[c]])
            # (every point: the live argument, here cand, is not read)
            _trig_points(a, b, grid_mid[0], cand, True, nc, True, grid_mid[1], grid_mid[2],
                         grid_mid[3:])
        m = 0
        for c in range(nc):
            i = cand[c]
            change = glo[i] * ghi[i] <= 0.0
            maybe = True
            if abs(glo[i]) <= noise and abs(ghi[i]) <= noise:
                nf = _push_flat(flat_lo, flat_hi, nf, lo[i], hi[i])
                if nf < 0:
                    return False
            else:
                unique[i] = False
                # The same two tests with the local bound on |g''| (rigorous too).
                if level == 0:
                    g1, g2 = grid_mid[1, c], grid_mid[2, c]
                else:
                    g1, g2 = mid1[i], mid2[i]
                local = min(m2, abs(g2) + 0.5 * width * m3 + 1e-12 * m2)
                if change:
                    unique[i] = abs(g1) > 0.5 * width * local
                elif min(abs(glo[i]), abs(ghi[i])) > width * width / 8.0 * local + noise:
                    maybe = False
                if maybe and near_axis and not unique[i] and _on_axis(params, P, lo[i], hi[i]):
                    maybe = False
                if maybe and not unique[i]:
                    # The Taylor model at the midpoint, sharper where g is flat.
                    g_low, slope_low = _taylor_bounds(a, b, M, 0.5 * (lo[i] + hi[i]),
                                                      0.5 * width)
                    if change:
                        unique[i] = slope_low > 0.0
                    elif g_low > noise or slope_low > 0.0:
                        maybe = False
                if maybe:
                    kept[m] = i
                    m += 1
        if (level >= 2 and m > _MAX_UNDECIDED) or m * _SUBDIVIDE > _CAP_INTERVALS:
            # A crowd of undecided intervals (or more than the buffers hold): the branch
            # scan takes them, as flats.
            for t in range(m):
                nf = _push_flat(flat_lo, flat_hi, nf, lo[kept[t]], hi[kept[t]])
                if nf < 0:
                    return False
            break
        if m == 0:
            break
        rest = 0
        for t in range(m):
            i = kept[t]
            change = glo[i] * ghi[i] <= 0.0
            if unique[i] or (change and level == _LEVELS - 1):
                if nb == _CAP_SPANS:
                    return False
                br_lo[nb], br_hi[nb], br_glo[nb], br_ghi[nb] = lo[i], hi[i], glo[i], ghi[i]
                nb += 1
            elif level == _LEVELS - 1:
                nf = _push_flat(flat_lo, flat_hi, nf, lo[i], hi[i])
                if nf < 0:
                    return False
            else:
                if (rest + 1) * _SUBDIVIDE > _CAP_INTERVALS:
                    return False
                # 16 sub-intervals, end values kept and the inner ones evaluated.
                sub = width / _SUBDIVIDE
                base = rest * _SUBDIVIDE
                cl, sl = math.cos(lo[i]), math.sin(lo[i])
                _trig_batch(a, b, cl, sl, _SUB_COS[level], _SUB_SIN[level], work, inner,
                            inner, inner, False)
                _trig_batch(a, b, cl, sl, _MID_COS[level], _MID_SIN[level], work, mid0,
                            nmid1[base:base + _SUBDIVIDE], nmid2[base:base + _SUBDIVIDE], True)
                prev = glo[i]
                for j in range(_SUBDIVIDE):
                    nlo[base + j] = lo[i] + sub * j
                    nhi[base + j] = lo[i] + sub * (j + 1)
                    nglo[base + j] = prev
                    prev = ghi[i] if j == _SUBDIVIDE - 1 else inner[j]
                    nghi[base + j] = prev
                rest += 1
        if rest == 0 or level == _LEVELS - 1:
            break
        width /= _SUBDIVIDE
        n = rest * _SUBDIVIDE
        lo, nlo = nlo, lo
        hi, nhi = nhi, hi
        glo, nglo = nglo, glo
        ghi, nghi = nghi, ghi
        mid1, nmid1 = nmid1, mid1
        mid2, nmid2 = nmid2, mid2
    # Safeguarded Newton in every bracket, together (as offset_wrist: they stop together).
    x, gx, g1 = spans[4], spans[5], spans[6]
    for i in range(nb):
        denom = br_ghi[i] - br_glo[i]
        x[i] = br_lo[i] - br_glo[i] * (br_hi[i] - br_lo[i]) / (denom if denom != 0.0 else 1.0)
    # _G_NEWTON steps together; past those, each root still moving goes on alone
    # (``offset_wrist._G_NEWTON``).
    live = np.ones(max(nb, 1), dtype=np.bool_)
    for step in range(ow._G_NEWTON_MAX):
        settled = True
        _trig_points(a, b, x, live, step < ow._G_NEWTON, nb, False, gx, g1, spans[7:])
        for i in range(nb):
            if step >= ow._G_NEWTON and not live[i]:
                continue
            if not abs(gx[i]) <= noise:
                settled = False
            elif step >= ow._G_NEWTON:
                live[i] = False
        if settled:
            break
        for i in range(nb):
            if step >= ow._G_NEWTON and not live[i]:
                continue
            if gx[i] * br_glo[i] > 0.0:
                br_lo[i], br_glo[i] = x[i], gx[i]
            else:
                br_hi[i], br_ghi[i] = x[i], gx[i]
            nx = x[i] - gx[i] / (g1[i] if g1[i] != 0.0 else 1e-300)
            nx = nx if br_lo[i] < nx < br_hi[i] else 0.5 * (br_lo[i] + br_hi[i])
            if step >= ow._G_NEWTON - 1:
                live[i] = abs(nx - x[i]) > ow._G_NEWTON_SETTLED
            x[i] = nx
    for i in range(nb):
        roots[i] = x[i]
    counts[0] = nb
    counts[1] = _merge_spans(flat_lo, flat_hi, nf, 1e-3)
    return True


@_kernel
def _window_roots(a, b, m2, noise, lo, hi, roots):
    """
    Isolate and close the real roots of g in [lo, hi] by the rigorous tests of _roots_of_g.

    Intervals of the grid's width from ``lo`` on (the last one may end beyond ``hi``), each
    proven free of roots, or holding exactly one simple root (closed by bisection into
    ``roots``), or subdivided 16-fold, twice at most: the enumeration's widths, whose
    offset tables are made once (``_SUB_COS``, ``_MID_COS``). The proofs use endpoint values
    with bounds on g'' and, where those fail, g's Taylor model (:func:`_taylor_bounds`).
    :return: the number of roots, or -1 when some interval stays undecided (a flat stretch,
        a double root or a close pair) or ``roots`` is full.
    """
    M = np.empty(_TAYLOR + 1)
    _derivative_bounds(a, b, M)
    m3 = M[3]
    cap = 3 * _SUBDIVIDE + 1
    s_lo, s_hi, s_glo, s_ghi = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    s_d1, s_d2 = np.empty(cap), np.empty(cap)      # g', g'' at the midpoint
    s_depth = np.empty(cap, dtype=np.int64)
    work = np.empty((4, _SUBDIVIDE))
    inner = np.empty(_SUBDIVIDE - 1)
    mid0, mid1, mid2 = np.empty(_SUBDIVIDE), np.empty(_SUBDIVIDE), np.empty(_SUBDIVIDE)
    top = TWO_PI / _GRID
    n_top = max(1, int(math.ceil((hi - lo) / top)))
    # g at every interval's ends and g', g'' at its midpoint, all points together
    # (_trig_points: bit for bit _trig's and _trig2's values, one point at a time).
    ends = np.empty((9, n_top + 1))
    xs, g_end, mids, d1_mid, d2_mid = ends[0], ends[1], ends[2, :n_top], ends[3], ends[4]
    for i in range(n_top + 1):
        xs[i] = lo + top * i
    for i in range(n_top):
        mids[i] = 0.5 * (xs[i] + xs[i + 1])
    every = np.ones(1, dtype=np.bool_)            # (not read: every point is evaluated)
    # (g' at the ends is not needed: it goes to d1_mid, which the second pass overwrites.)
    _trig_points(a, b, xs, every, True, n_top + 1, False, g_end, d1_mid, ends[5:])
    _trig_points(a, b, mids, every, True, n_top, True, d1_mid, d2_mid, ends[5:])
    found = 0
    for i in range(n_top):
        s_lo[0], s_hi[0], s_glo[0], s_ghi[0], s_depth[0] = xs[i], xs[i + 1], g_end[i], \
            g_end[i + 1], 0
        s_d1[0], s_d2[0] = d1_mid[i], d2_mid[i]
        n = 1
        while n > 0:
            n -= 1
            x0, x1, g0, g1, depth = s_lo[n], s_hi[n], s_glo[n], s_ghi[n], s_depth[n]
            w = x1 - x0
            if abs(g0) <= noise and abs(g1) <= noise:
                return -1
            change = g0 * g1 <= 0.0
            if not change and min(abs(g0), abs(g1)) > w * w / 8.0 * m2 + noise:
                continue
            d1, d2 = s_d1[n], s_d2[n]
            local = min(m2, abs(d2) + 0.5 * w * m3 + 1e-12 * m2)
            monotone = change and abs(d1) > 0.5 * w * local
            if not monotone:
                if not change and min(abs(g0), abs(g1)) > w * w / 8.0 * local + noise:
                    continue
                # The Taylor model at the midpoint: it settles most of what is left
                # without subdividing (near-flat g, close pairs).
                g_low, slope_low = _taylor_bounds(a, b, M, 0.5 * (x0 + x1), 0.5 * w)
                if not change and (g_low > noise or slope_low > 0.0):
                    continue
                monotone = change and slope_low > 0.0
            if monotone:
                if found == roots.shape[0]:
                    return -1
                # g is monotone here: safeguarded Newton to g's noise (as _roots_of_g).
                x = x0 - g0 * (x1 - x0) / (g1 - g0) if g1 != g0 else 0.5 * (x0 + x1)
                for _ in range(8):
                    gx, dx = _trig(a, b, x)
                    if abs(gx) <= noise:
                        break
                    if (gx < 0.0) == (g0 < 0.0):
                        x0, g0 = x, gx
                    else:
                        x1 = x
                    nx = x - gx / (dx if dx != 0.0 else 1e-300)
                    x = nx if x0 < nx < x1 else 0.5 * (x0 + x1)
                roots[found] = x
                found += 1
                continue
            if depth == 2:
                return -1
            sub = _SUB_WIDTH[depth]
            d = depth + 1
            cl, sl = math.cos(x0), math.sin(x0)
            _trig_batch(a, b, cl, sl, _SUB_COS[depth], _SUB_SIN[depth], work, inner, inner,
                        inner, False)
            _trig_batch(a, b, cl, sl, _MID_COS[depth], _MID_SIN[depth], work, mid0, mid1, mid2,
                        True)
            prev = g0
            for j in range(_SUBDIVIDE):
                s_lo[n], s_hi[n], s_glo[n], s_depth[n] = x0 + sub * j, x0 + sub * (j + 1), \
                    prev, d
                prev = g1 if j == _SUBDIVIDE - 1 else inner[j]
                s_ghi[n] = prev
                s_d1[n], s_d2[n] = mid1[j], mid2[j]
                n += 1
    return found


@_kernel
def warm_checked(params, F, T, seed, q, out):
    """
    ``RobotModel.ik``'s warm path in one call: its input checks, then :func:`warm_nearest`.

    :param out: float64 (5,): ``warm_nearest``'s four values, then the answer's step from the
        seed (rad, the largest single-joint move).
    :return: ``kernels.INVALID_POSE`` (``T`` is not rigid: the caller asks
        ``transforms.rigid_problem`` why), ``INVALID_SEED`` (not finite), or the code of
        ``warm_nearest``.
    """
    if not is_rigid(T):
        return INVALID_POSE
    if not all_finite(seed):
        return INVALID_SEED
    code = warm_nearest(params, F, T, seed, q, out)
    if code != NO_RESULT:
        step = 0.0
        for j in range(6):
            step = max(step, abs(q[j] - seed[j]))
        out[4] = step
    return code


@_kernel
def warm_nearest(params, F, T, seed, q, out):
    """
    ``kernels.warm_solve``, completed where its cheap certificate fails: ``RobotModel._ik_local``.

    Then :func:`window_nearest` looks for the nearest solution among the roots of g within
    the warm answer's step of the seed's theta6. Where that does not settle it, the local
    solve runs on the seed's three other branches too (a seed near full stretch, a fold or
    the shoulder's dead line may sit across from its solution), and the window is searched
    again within the best step found (or ``WARM_RADIUS``): after each branch that brings the
    step within ``WARM_RADIUS``, so that the branches left need no solve once it answers.

    :return: ``kernels.NO_RESULT``, ``VERIFIED`` or ``CERTIFIED``, as ``warm_solve``; q and
        out filled as it fills them (iterations 0 for an answer of the window).
    """
    theta, P = np.empty(6), np.empty(12)
    code = _warm_solve(params, F, T, seed, q, out, theta, P)
    if code == CERTIFIED:
        return code
    q2, out2 = np.empty(6), np.empty(4)
    if code == VERIFIED and out[3] <= params[_I_WARM_RADIUS]:
        if _window_answer(params, P, T, seed, out[3], q, out, q2):
            return CERTIFIED
    best = out[3] if code == VERIFIED else math.inf
    sh0, el0 = arm_branch(params, params[_I_SIGN + 1] * seed[1] + params[_I_SHIFT + 1],
                          params[_I_SIGN + 2] * seed[2] + params[_I_SHIFT + 2])
    improved = False
    for k in range(1, 4):
        sh = -sh0 if k >= 2 else sh0
        el = -el0 if k % 2 == 1 else el0
        c2 = warm_branch(params, T, seed, q2, out2, theta, P, sh, el)
        if c2 != NO_RESULT and out2[3] < best:
            best = out2[3]
            for j in range(6):
                q[j] = q2[j]
            for j in range(4):
                out[j] = out2[j]
            code = c2
            improved = True
            if k < 3 and code == VERIFIED and best <= params[_I_WARM_RADIUS]:
                # The window within this step settles it now, usually: the branches left
                # need no solve then (the elbow's other side comes first, k = 1).
                if _window_answer(params, P, T, seed, best, q, out, q2):
                    return CERTIFIED
    if code == CERTIFIED or not improved and code == VERIFIED:
        return code
    if _window_answer(params, P, T, seed, min(best, params[_I_WARM_RADIUS]), q, out, q2):
        return CERTIFIED
    return code


@_kernel
def _window_answer(params, P, T, seed, radius, q, out, scratch):
    """
    Run :func:`window_nearest` within ``radius``; where it answers, its FK-verified answer.

    ``q`` and ``out`` (the best warm answer so far, or nothing when ``out[3]`` is inf) are
    overwritten with it. The window must find a solution at least as near as that one, to
    rounding: a check of its rows. :return: True when it answered.
    """
    step = window_nearest(params, P, T, seed, radius, scratch)
    best = out[3] if out[3] >= 0.0 else math.inf
    if not (step >= 0.0 and step <= min(best, radius) + 1e-9):
        return False
    pe, oe = fk_residual(params, scratch, T)
    if not (pe <= params[_I_TOL] and oe <= params[_I_TOL]):
        return False
    if pe + oe > REFINE_ABOVE:
        pe, oe, step = _refine_within_limits(params, P, T, scratch, seed, pe, oe, step)
    for j in range(6):
        q[j] = scratch[j]
    out[0], out[1], out[2], out[3] = 0.0, pe, oe, step
    return True


@_kernel
def window_nearest(params, P, T, seed, radius, q):
    """
    Find the solution nearest ``seed`` when one lies within ``radius`` (rad, every joint).

    The warm certificate of last resort, where ``kernels.locally_unique``'s cheap bounds fail
    (near full stretch or fold, mostly). A solution within ``radius`` of the seed has its
    theta6 within ``radius`` of the seed's, and every solution's theta6 is a root of g. The
    roots of g in that window, isolated by the enumeration's rigorous tests and given their
    branches as the enumeration does, therefore hold every such solution: the nearest of
    them, at the winding nearest the seed within the limits, is the answer.

    :param P: ndarray (12,), the flange pose floats. :param seed: ndarray (6,), the seed (rad).
    :param q: ndarray (6,), filled with the nearest solution when there is one.
    :return: its largest joint move from the seed (rad); inf when no solution lies within
        ``radius``; -1 where the window needs more than the enumeration's root isolation and
        polishing (an undecided interval, a root the enumeration would scan).
    """
    a, b = np.empty(_D + 1), np.empty(_D + 1)
    clean, m2, noise = _spectrum(params, P, a, b)
    if not clean:
        return -1.0
    centre = params[_I_SIGN + 5] * seed[5] + params[_I_SHIFT + 5]
    half = radius + CERT_SLACK
    roots = np.empty(8)
    nr = _window_roots(a, b, m2, noise, centre - half, centre + half, roots)
    if nr < 0:
        return -1.0
    theta = np.empty((4 * 8, 6))
    branch = np.empty((4 * 8, 2))
    unresolved = np.empty(_CAP_SPANS)
    counts = np.zeros(2, dtype=np.int64)
    if not _assign_and_polish(params, P, roots, nr, theta, branch, unresolved, counts):
        return -1.0
    if counts[1] > 0:
        return -1.0
    best = math.inf
    for i in range(counts[0]):
        d = 0.0
        for j in range(6):
            v = params[_I_SIGN + j] * (theta[i, j] - params[_I_SHIFT + j])
            v += TWO_PI * np.rint((seed[j] - v) / TWO_PI)    # the winding nearest the seed
            if not params[_I_LO + j] <= v <= params[_I_HI + j]:
                d = math.inf
                break
            theta[i, j] = v
            d = max(d, abs(v - seed[j]))
        if d <= half and d < best:
            best = d
            for j in range(6):
                q[j] = theta[i, j]
    return best


# --------------------------------------------------------------------------------------------
# Roots of g to solutions: branch assignment, polishing.
# --------------------------------------------------------------------------------------------

@_kernel
def _abs_branch_values(params, P, t6, out):
    """
    Fill out (6,) with |f_b(t6)| of the four branches and the elbow cosines of the shoulders.

    out[:4] as ``branch._abs_branch_values`` (inf out of reach); out[4:6] the elbow cosine K
    of the front and back shoulder (as :func:`_reach_cos`).
    """
    a5 = params[_I_A5]
    ct, st = math.cos(t6), math.sin(t6)
    x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
    Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
    rho = math.hypot(Cx, Cy)
    wx, wy, wz = P[6], P[7], P[8]
    z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
    if rho > 1e-300:
        c1, s1 = Cx / rho, Cy / rho
    else:
        c1, s1 = 1.0, 0.0
    radial = c1 * z4x + s1 * z4y
    Py = params[_I_D1] - Cz
    a2, L, cb, sb = params[_I_A2], params[_I_L], params[_I_COS_BETA], params[_I_SIN_BETA]
    k = 0
    for shoulder in (1.0, -1.0):
        Px = shoulder * rho - params[_I_A1]
        P2 = Px * Px + Py * Py
        K = (P2 - params[_I_K_SUB]) / params[_I_K_DIV]
        reachable = abs(K) <= _REACH
        root = math.sqrt(1.0 - K * K) if -1.0 < K < 1.0 else 0.0
        X = a2 * K + L
        out[5 if shoulder < 0.0 else 4] = K
        for elbow in (1.0, -1.0):
            if not reachable:
                out[k] = math.inf
            else:
                Y = a2 * elbow * root
                n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
                c23 = (n_cos * cb + n_sin * sb) / P2
                s23 = (n_sin * cb - n_cos * sb) / P2
                out[k] = abs(-shoulder * s23 * radial - c23 * z4z)
            k += 1


@_kernel
def _polish(params, P, t, sh, el):
    """
    Safeguarded secant on one f_b: ``offset_wrist._polish_scalar``.

    :return: (t, f, terms): ``kernels._branch_terms`` at the returned t as well.
    """
    terms = _branch_terms(params, P, t, sh, el)
    f = terms[0]
    if f == 0.0:
        return t, f, terms
    slope = (branch_value(params, P, t + _NEWTON_H, sh, el) - f) / _NEWTON_H
    for _ in range(4):
        if slope == 0.0 or f == 0.0:
            break
        step = min(max(-f / slope, -1e-2), 1e-2)
        trial = _branch_terms(params, P, t + step, sh, el)
        f_new = trial[0]
        if not abs(f_new) < abs(f):
            break
        slope = (f_new - f) / step
        t, f, terms = t + step, f_new, trial
    return t, f, terms


@_kernel
def _add_row(params, P, t6, sh, el, theta, branch, n):
    """Append the angles of root t6 of branch (sh, el) to the rows if it is one; new count."""
    if n == _CAP_RAW:
        return -1
    f, K = branch_angles(params, P, t6, sh, el, theta[n])
    if abs(K) <= _REACH and abs(f) < 1e-9:
        branch[n, 0], branch[n, 1] = sh, el
        return n + 1
    return n


@_kernel
def _assign_and_polish(params, P, roots, nr, theta, branch, unresolved, counts):
    """
    Give each root of g its branch and polish it: ``offset_wrist._assign_and_polish``.

    Fills rows ``theta``/``branch`` and ``unresolved`` (the t6 that would not polish);
    ``counts`` = (rows, unresolved). :return: False when a buffer would overflow.
    """
    af = np.empty(6)
    n = nu = 0
    for i in range(nr):
        t6 = roots[i]
        _abs_branch_values(params, P, t6, af)
        best = min(min(af[0], af[1]), min(af[2], af[3]))
        if best == math.inf:
            if nu == _CAP_SPANS:
                return False
            unresolved[nu] = t6
            nu += 1
            continue
        k_front, k_back = abs(af[4]), abs(af[5])
        if 1.0 < k_front < 1.0 + ow._BEYOND_REACH or 1.0 < k_back < 1.0 + ow._BEYOND_REACH:
            # One shoulder is just out of reach here: the root may be its two elbows meeting
            # beyond the reach boundary (scanned), whatever else vanishes.
            if nu == _CAP_SPANS:
                return False
            unresolved[nu] = t6
            nu += 1
        for k in range(4):
            a = af[k]
            if not (a < _SELECT_TOL and a <= 1e3 * best + 1e-9):
                continue
            sh = 1.0 if k < 2 else -1.0
            el = 1.0 if k % 2 == 0 else -1.0
            # Every candidate is polished to rounding: stopping at a fixed |f_b| would
            # leave ill-conditioned roots (theta5 near 0) 1e-10 rad apart between
            # two evaluation orders.
            ts, fr, terms = _polish(params, P, t6, sh, el)
            # Where Newton stalls (a corner at the reach boundary, a near-double root)
            # the scan around the root decides: a nearby bisected root can hide its
            # partner.
            if abs(fr) > _POLISH_ABOVE:
                if nu == _CAP_SPANS:
                    return False
                unresolved[nu] = t6          # the root of g, not where Newton gave up
                nu += 1
                continue
            if n == _CAP_RAW:
                return False
            f, K = terms_angles(params, terms, ts, theta[n])
            if abs(K) <= _REACH and abs(f) < 1e-9:
                branch[n, 0], branch[n, 1] = sh, el
                n += 1
                if abs(K) > 1.0 - ow._NEAR_REACH:
                    # Near full stretch or fold: the other elbow's root is a hair away
                    # (scanned around the root of g: Newton may have jumped the corner).
                    if nu == _CAP_SPANS:
                        return False
                    unresolved[nu] = t6
                    nu += 1
            elif abs(K) > _REACH:
                if nu == _CAP_SPANS:
                    return False
                unresolved[nu] = ts
                nu += 1
    counts[0], counts[1] = n, nu
    return True


# --------------------------------------------------------------------------------------------
# The branch scan of stretches where g is below its noise.
# --------------------------------------------------------------------------------------------

@_kernel
def _illinois(params, P, lo, hi, flo, fhi, axis, u, v, w_lo, w_hi, scratch, iterations):
    """
    Close one bracket [lo, hi] (values flo, fhi of opposite signs) by the Illinois method.

    ``offset_wrist._illinois``: regula falsi that halves a stale end's value. Of f_b of
    branch (u, v) = (shoulder, elbow) or, with ``axis``, of the axis search's row ``int(u)``
    over the theta6 window [w_lo, w_hi] (where that is undefined it counts as 0 for the
    bracket, and never as a root). :return: the last point tried.
    """
    side = 0
    x = 0.5 * (lo + hi)
    for _ in range(iterations):
        denom = fhi - flo
        x = (lo * fhi - hi * flo) / denom if denom != 0.0 else 0.5 * (lo + hi)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        if axis:
            fx = _axis_f(params, P, x, int(u), w_lo, w_hi, scratch)
        else:
            fx = branch_value(params, P, x, u, v)
        defined = math.isfinite(fx)
        if not defined:
            fx = 0.0
        lo, flo, hi, fhi, side = _illinois_step(lo, flo, hi, fhi, x, fx, fx * flo > 0.0, side)
        if (defined and abs(fx) <= _F_TOL) or hi - lo <= 4e-16 * max(1.0, abs(lo)):
            break
    return x


# The one-variable searches that share bisection and dip refinement, by kind, with their
# context ``ctx``: f_b over theta6 (ctx = shoulder, elbow), and f across a reach boundary
# over the elbow angle, the theta6 search's or the axis search's (ctx = t_b, direction,
# kappa, level, slope, shoulder or root, folded (1.0/0.0), window lo, hi).
_F_B, _PSI, _AXIS_PSI = 0, 1, 2


@_kernel
def _f_1d(params, P, x, kind, ctx, scratch):
    """Evaluate the search ``kind`` at x (the axis search's NaN reads 0)."""
    if kind == _F_B:
        return branch_value(params, P, x, ctx[0], ctx[1])
    folded = ctx[6] != 0.0
    if kind == _PSI:
        return _psi_f(params, P, x, ctx[0], ctx[1], ctx[2], ctx[3], ctx[4], ctx[5], folded)
    f = _axis_psi(params, P, x, ctx[0], ctx[1], ctx[2], ctx[3], ctx[4], ctx[5], folded, ctx[7],
                  ctx[8], False, scratch)[0]
    return f if math.isfinite(f) else 0.0


@_kernel
def _illinois_step(a, fa, b, fb, x, fx, to_a, side):
    """
    Move one end of the bracket (a, fa), (b, fb) to x (value fx): a when ``to_a``, else b.

    The Illinois modification: when the same end moves twice in a row (``side``: -1 after a
    moved, 1 after b, 0 at the start), the other end's value is halved.
    :return: (a, fa, b, fb, side).
    """
    if to_a:
        return x, fx, b, (0.5 * fb if side < 0 else fb), -1
    return a, (0.5 * fa if side > 0 else fa), x, fx, 1


@_kernel
def _falsi_guard(width, last, steps, bisect, limit):
    """
    Decide whether the next step of a safeguarded regula falsi bisects.

    It does after ``limit`` false-position steps (``steps`` so far) that have not halved the
    bracket since it was last halved (``last``: its width then).
    :return: (bisect next, steps, last) after a step that left the bracket ``width`` wide.
    """
    if bisect or width <= 0.5 * last:
        return False, 0, width
    return steps + 1 == limit, steps + 1, last


@_kernel
def _bisect_1d(params, P, a, b, kind, ctx, scratch):
    """
    Find a root of :func:`_f_1d` in [a, b], a sign change, to rounding (``_bisect_scalar``).

    Regula falsi with the Illinois modification (an end kept twice has its value halved),
    and a bisection step wherever the false position leaves the bracket, or two of its steps
    have not halved it: about 10 evaluations on a simple root where bisection takes 40-50,
    and at most about three times bisection's count on a multiple one, to the same width.
    ``a`` is returned where f(a) is 0, or where f(a) and f(b) have one sign (a sign change
    to rounding) and |f(a)| < |f(b)|; f(b) = 0 (for the axis search also an undefined end)
    is treated as the sign opposite to f(a), as bisection did.
    """
    fa = _f_1d(params, P, a, kind, ctx, scratch)
    if fa == 0.0:
        return a
    fb = _f_1d(params, P, b, kind, ctx, scratch)
    if fa * fb > 0.0 and abs(fa) < abs(fb):
        # The grid saw a sign change that these values do not (its middle point takes its
        # value from the mirror placement, psi -> -psi): one end is a root to rounding, the
        # one with the smaller |f|. b's case is the bisection's below.
        return a
    if not fa * fb < 0.0:
        fb = -fa                    # no sign change to rounding: converges to b, as bisection
    side = 0
    steps = 0                       # false-position steps since the bracket was last halved
    last = b - a
    bisect = False
    while b - a > 4e-16 * max(1.0, abs(a)):
        x = 0.5 * (a + b)
        if not bisect:
            denom = fb - fa
            if denom != 0.0:
                x = (a * fb - b * fa) / denom
            if not a < x < b:
                x = 0.5 * (a + b)
        if not a < x < b:
            break                   # adjacent floats
        fx = _f_1d(params, P, x, kind, ctx, scratch)
        if fx == 0.0:
            return x
        a, fa, b, fb, side = _illinois_step(a, fa, b, fb, x, fx, fx * fa > 0.0, side)
        bisect, steps, last = _falsi_guard(b - a, last, steps, bisect, 2)
    return 0.5 * (a + b)


@_kernel
def _dip_1d(params, P, a0, b0, kind, ctx, scratch, out):
    """
    Find the roots of :func:`_f_1d` at a dip of |f| in [a0, b0] (``offset_wrist._dip_roots``).

    Golden-section search for the extremum: past zero, both crossings are bisected; touching
    zero to rounding (``_TOUCH``), it is one double root. :return: their number (0, 1 or 2),
    written to ``out``.
    """
    sign = 1.0 if _f_1d(params, P, 0.5 * (a0 + b0), kind, ctx, scratch) >= 0.0 else -1.0
    a, b = a0, b0
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc = sign * _f_1d(params, P, c, kind, ctx, scratch)
    fd = sign * _f_1d(params, P, d, kind, ctx, scratch)
    while b - a > 1e-15 * max(1.0, abs(a)):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = sign * _f_1d(params, P, c, kind, ctx, scratch)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = sign * _f_1d(params, P, d, kind, ctx, scratch)
    xm = 0.5 * (a + b)
    fm = _f_1d(params, P, xm, kind, ctx, scratch)
    if sign * fm < 0.0:
        out[0] = _bisect_1d(params, P, a0, xm, kind, ctx, scratch)
        out[1] = _bisect_1d(params, P, xm, b0, kind, ctx, scratch)
        return 2
    if abs(fm) <= _TOUCH:
        out[0] = xm
        return 1
    return 0


@_kernel
def _refine_dip(params, P, lo, hi, sh, el, theta, branch, n):
    """Append the roots at a dip of |f_b| (``offset_wrist._refine_dip``); new count."""
    buf = np.empty(10)                            # ctx, the two roots, scratch (unused)
    buf[0], buf[1] = sh, el
    k = _dip_1d(params, P, lo, hi, _F_B, buf[:2], buf[4:], buf[2:4])
    for i in range(k):
        n = _add_row(params, P, buf[2 + i], sh, el, theta, branch, n)
        if n < 0:
            return n
    return n


@_kernel
def _reach_cos(params, P, t6, shoulder):
    """Return the elbow cosine K of one shoulder at t6 (|K| > 1: out of reach)."""
    a5 = params[_I_A5]
    ct, st = math.cos(t6), math.sin(t6)
    Cx = P[9] - a5 * (ct * P[0] - st * P[3])
    Cy = P[10] - a5 * (ct * P[1] - st * P[4])
    Cz = P[11] - a5 * (ct * P[2] - st * P[5])
    Px = shoulder * math.hypot(Cx, Cy) - params[_I_A1]
    Py = params[_I_D1] - Cz
    return (Px * Px + Py * Py - params[_I_K_SUB]) / params[_I_K_DIV]


@_kernel
def _reach_k(params, P, t, which, window, axis):
    """
    Return the elbow cosine K at t, of the theta6 search or (``axis``) of the axis search.

    The theta6 search's at theta6 = t for shoulder ``which``; the axis search's at
    theta1 = t for root ``which``, NaN outside its theta6 ``window`` (:func:`_window_test`).
    """
    if axis:
        return _axis_reach_in(params, P, math.cos(t), math.sin(t), which, window)
    return _reach_cos(params, P, t, which)


@_kernel
def _reach_edge(params, P, inside, outside, which, window, axis):
    """
    Return the reach boundary between ``inside`` and ``outside`` (NaN: K undefined there).

    The last point tried where |K| <= ``_REACH`` (:func:`_reach_k`), once |K| is within
    ``_K_ROUNDING`` of ``_REACH`` there (a few rounding steps) or the other end is on an
    adjacent float.

    The sign change of |K| - ``_REACH`` closed by regula falsi with the Illinois
    modification (an end kept twice has its value halved) and a bisection step wherever
    three false-position steps have not halved the bracket: 6-19 evaluations on the
    worst trap poses, where bisection to adjacent floats takes 45-50. Where the ends'
    values do not change sign, bisection throughout.
    """
    h_in = abs(_reach_k(params, P, inside, which, window, axis)) - _REACH
    h_out = abs(_reach_k(params, P, outside, which, window, axis)) - _REACH
    falsi = h_in <= 0.0 < h_out
    side = 0
    steps = 0
    last = abs(outside - inside)
    bisect = not falsi
    for _ in range(200):
        mid = 0.5 * (inside + outside)
        if mid == inside or mid == outside or (falsi and h_in >= -_K_ROUNDING):
            break                   # adjacent floats, or at the boundary to rounding
        x = mid
        if not bisect:
            x = (inside * h_out - outside * h_in) / (h_out - h_in)
            if not (x - inside) * (x - outside) < 0.0:
                x = mid
        hx = abs(_reach_k(params, P, x, which, window, axis)) - _REACH
        if hx != hx:
            return math.nan
        inside, h_in, outside, h_out, side = _illinois_step(inside, h_in, outside, h_out, x, hx,
                                                            hx <= 0.0, side)
        if falsi:
            bisect, steps, last = _falsi_guard(abs(outside - inside), last, steps, bisect, 3)
    return inside


@_kernel
def _phi_arm(params, P, t6, shoulder, phi):
    """
    Return what f_b at t6 with the elbow angle phi needs, whichever elbow's sign it takes.

    :return: (c1, s1, Px, Py, K, sigma, X, norm, z4x, z4y, z4z, x5x, x5y, x5z).
    """
    a5 = params[_I_A5]
    ct, st = math.cos(t6), math.sin(t6)
    x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
    Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
    rho = math.hypot(Cx, Cy)
    wx, wy, wz = P[6], P[7], P[8]
    z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
    if rho > 1e-300:
        c1, s1 = shoulder * Cx / rho, shoulder * Cy / rho
    else:
        c1, s1 = 1.0, 0.0
    Px = shoulder * rho - params[_I_A1]
    Py = params[_I_D1] - Cz
    K, sigma = math.cos(phi), math.sin(phi)
    X = params[_I_A2] * K + params[_I_L]
    norm = math.sqrt((Px * Px + Py * Py) * (params[_I_K_SUB] + params[_I_K_DIV] * K))
    return c1, s1, Px, Py, K, sigma, X, norm, z4x, z4y, z4z, x5x, x5y, x5z


@_kernel
def _phi_f(params, c1, s1, Px, Py, sigma, X, norm, z4x, z4y, z4z):
    """Return (f, c23, s23) of :func:`_phi_arm`'s arm with the elbow's sine ``sigma``."""
    Y = params[_I_A2] * sigma
    n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
    c23 = (n_cos * params[_I_COS_BETA] + n_sin * params[_I_SIN_BETA]) / norm
    s23 = (n_sin * params[_I_COS_BETA] - n_cos * params[_I_SIN_BETA]) / norm
    return -c1 * s23 * z4x - s1 * s23 * z4y - c23 * z4z, c23, s23


@_kernel
def _branch_phi_pair(params, P, t6, shoulder, phi):
    """Evaluate :func:`_branch_phi`'s f at elbow angle phi and at -phi (the other elbow)."""
    (c1, s1, Px, Py, K, sigma, X, norm, z4x, z4y, z4z, _, _,
     _) = _phi_arm(params, P, t6, shoulder, phi)
    f_plus = _phi_f(params, c1, s1, Px, Py, sigma, X, norm, z4x, z4y, z4z)[0]
    f_minus = _phi_f(params, c1, s1, Px, Py, -sigma, X, norm, z4x, z4y, z4z)[0]
    return f_plus, f_minus


@_kernel
def _branch_phi(params, P, t6, shoulder, phi, theta):
    """
    f_b at t6 with the elbow set by its signed angle phi (``branch._branch_scalar_phi``).

    Fills ``theta`` (6,) with the DH angles there. :return: f.
    """
    (c1, s1, Px, Py, K, sigma, X, norm, z4x, z4y, z4z, x5x, x5y,
     x5z) = _phi_arm(params, P, t6, shoulder, phi)
    f, c23, s23 = _phi_f(params, c1, s1, Px, Py, sigma, X, norm, z4x, z4y, z4z)
    theta3 = math.atan2(sigma, K) - params[_I_BETA]
    theta4 = math.atan2(z4x * c1 * c23 + z4y * s1 * c23 - z4z * s23, -(z4x * s1 - z4y * c1))
    c4, s4 = math.cos(theta4), math.sin(theta4)
    x4x, x4y, x4z = c4 * c1 * c23 + s4 * s1, c4 * s1 * c23 - s4 * c1, -c4 * s23
    theta[0] = math.atan2(s1, c1)
    theta[1] = math.atan2(s23, c23) - theta3
    theta[2] = theta3
    theta[3] = theta4
    theta[4] = math.atan2(-(x5x * c1 * s23 + x5y * s1 * s23 + x5z * c23),
                          x5x * x4x + x5y * x4y + x5z * x4z)
    theta[5] = t6
    return f


@_kernel
def _cos_sin_near(t_b, cb, sb, delta):
    """
    Return cos and sin of t_b + delta from ``cb``, ``sb`` (t_b's) by the addition formula.

    With Taylor series of delta's for |delta| < 0.05 (their first omitted terms are below
    3e-20); math.cos and math.sin beyond.
    """
    if not abs(delta) < 0.05:
        return math.cos(t_b + delta), math.sin(t_b + delta)
    d2 = delta * delta
    cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 * (1.0 / 40320.0))))
    sd = delta * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0
                                                                    - d2 / 362880.0))))
    return cb * cd - sb * sd, sb * cd + cb * sd


@_kernel
def _window_test(lo, hi):
    """
    Return the constants of the theta6 window test [lo, hi] as an ndarray (4,).

    They are 1.0 for the whole circle (else 0.0), the cosine and sine (c, s) of the window's
    centre and the cosine of its half width: theta6 (cosine ct, sine st) is inside when the
    first is 1.0 or ct c + st s is at least the last.
    """
    half = 0.5 * (hi - lo)
    centre = 0.5 * (lo + hi)
    out = np.empty(4)
    out[0] = 1.0 if half >= math.pi else 0.0
    out[1], out[2], out[3] = math.cos(centre), math.sin(centre), math.cos(half)
    return out


@_kernel
def _psi_t6(params, P, psi, t_b, direction, kappa, level, slope, shoulder):
    """theta6 where the elbow angle is exactly psi (``_scan_reach_boundary``'s ``t6_of``)."""
    delta = direction * psi * psi / (2.0 * kappa)
    target = level * math.cos(psi)
    if not abs(delta) < 1e-2:
        tv = t_b + delta
        for _ in range(ow._PSI_NEWTON):
            moved = tv - (_reach_cos(params, P, tv, shoulder) - target) / slope
            if moved == tv:
                break               # a fixed point: the remaining steps would not move it
            tv = moved
        return tv
    # theta6 starts within 1e-2 of t_b: its cosine and sine by the addition formula
    # (_cos_sin_near, exact to rounding however far the steps take it).
    cb, sb = math.cos(t_b), math.sin(t_b)
    a5 = params[_I_A5]
    for _ in range(ow._PSI_NEWTON):
        ct, st = _cos_sin_near(t_b, cb, sb, delta)
        Cx = P[9] - a5 * (ct * P[0] - st * P[3])
        Cy = P[10] - a5 * (ct * P[1] - st * P[4])
        Cz = P[11] - a5 * (ct * P[2] - st * P[5])
        Px = shoulder * math.sqrt(Cx * Cx + Cy * Cy) - params[_I_A1]
        Py = params[_I_D1] - Cz
        K = (Px * Px + Py * Py - params[_I_K_SUB]) / params[_I_K_DIV]
        moved = delta - (K - target) / slope
        if moved == delta:
            break                   # a fixed point: the remaining steps would not move it
        delta = moved
    return t_b + delta


@_kernel
def _psi_value(params, P, psi, t_b, direction, kappa, level, slope, shoulder, folded,
               theta):
    """Evaluate f along the elbow-angle parametrisation at psi (angles into ``theta``)."""
    tv = _psi_t6(params, P, psi, t_b, direction, kappa, level, slope, shoulder)
    return _branch_phi(params, P, tv, shoulder, math.pi - psi if folded else psi, theta)


@_kernel
def _psi_pair(params, P, psi, t_b, direction, kappa, level, slope, shoulder, folded):
    """:func:`_psi_f` at psi and at -psi: theta6 is even in psi, so it is placed once."""
    tv = _psi_t6(params, P, psi, t_b, direction, kappa, level, slope, shoulder)
    # Elbow angle psi (pi - psi folded); -psi is the other sign of its sine either way.
    return _branch_phi_pair(params, P, tv, shoulder, math.pi - psi if folded else psi)


@_kernel
def _psi_f(params, P, psi, t_b, direction, kappa, level, slope, shoulder, folded):
    """:func:`_psi_value`'s f alone."""
    tv = _psi_t6(params, P, psi, t_b, direction, kappa, level, slope, shoulder)
    return _branch_phi_pair(params, P, tv, shoulder, math.pi - psi if folded else psi)[0]


@_kernel
def _psi_coarse(j, m):
    """Tell whether point j of the symmetric psi grid of m points is a screening sample."""
    return j % _PSI_STRIDE == 0 or j == m // 2


@_kernel
def _psi_span(i, m):
    """Return (l, r): the screening samples either side of point i of the psi grid of m points."""
    half = m // 2
    left = (i // _PSI_STRIDE) * _PSI_STRIDE
    right = left + _PSI_STRIDE
    if left < half < i:
        left = half
    if i < half < right:
        right = half
    return left, right


@_kernel
def _psi_spans(fs, m, fill):
    """
    Mark in ``fill`` (m,) the points of the psi grid to evaluate after the screening samples.

    A span between neighbouring screening samples of ``fs`` is settled when its ends are
    finite, of one sign, and further from zero than ``_PSI_MARGIN`` times the largest step
    of that span and of its two neighbours (an undefined end: an infinite step), plus
    ``_DIP_DEPTH``: no sign change and no dip that the full grid would refine can then lie
    inside it, and its inner points are interpolated (:func:`_psi_interpolate`). The inner
    points of every other span are marked. :return: the number of points marked.
    """
    ends = np.empty(m, dtype=np.int64)            # the screening samples, in order
    nc = 0
    for j in range(m):
        fill[j] = False
        if _psi_coarse(j, m):
            ends[nc] = j
            nc += 1
    marked = 0
    for k in range(nc - 1):
        a, b = fs[ends[k]], fs[ends[k + 1]]
        jump = 0.0
        for s in range(max(k - 1, 0), min(k + 2, nc - 1)):
            x, y = fs[ends[s]], fs[ends[s + 1]]
            jump = max(jump, abs(y - x)) if math.isfinite(x) and math.isfinite(y) else math.inf
        if (math.isfinite(a) and math.isfinite(b) and a * b > 0.0
                and min(abs(a), abs(b)) > _PSI_MARGIN * jump + _DIP_DEPTH):
            continue
        for i in range(ends[k] + 1, ends[k + 1]):
            fill[i] = True
            marked += 1
    return marked


@_kernel
def _psi_interpolate(fs, m, fill):
    """Fill the points of ``fs`` left unevaluated (in a settled span, :func:`_psi_spans`)."""
    for i in range(m):
        if _psi_coarse(i, m) or fill[i] or fill[m - 1 - i]:
            continue                # a sample, or evaluated (itself or its mirror marked)
        left, right = _psi_span(i, m)
        fs[i] = fs[left] + (fs[right] - fs[left]) * ((i - left) / (right - left))


@_kernel
def _psi_roots(params, P, fs, psi_max, t_b, direction, kappa, level, slope, which, folded,
               axis, lo, hi, scratch, roots):
    """
    Find the roots across a reach boundary from f on the psi grid ``fs`` (m,), [-psi_max, psi_max].

    Sign changes are bisected, then dips of |f| are refined (``offset_wrist``'s grid). NaN
    values (axis search) take part in neither. :return: the number of roots in ``roots``.
    """
    m = fs.shape[0]
    step = 2.0 * psi_max / (m - 1)
    nr = 0
    buf = np.empty(11)                            # ctx, then the two roots of a dip
    ctx, two = buf[:9], buf[9:]
    ctx[0], ctx[1], ctx[2], ctx[3], ctx[4] = t_b, direction, kappa, level, slope
    ctx[5], ctx[6], ctx[7], ctx[8] = which, 1.0 if folded else 0.0, lo, hi
    kind = _AXIS_PSI if axis else _PSI
    for i in range(m - 1):
        a = -psi_max + i * step if i > 0 else -psi_max
        b = -psi_max + (i + 1) * step if i < m - 2 else psi_max
        if math.isfinite(fs[i]) and math.isfinite(fs[i + 1]) and fs[i] * fs[i + 1] <= 0.0:
            roots[nr] = _bisect_1d(params, P, a, b, kind, ctx, scratch)
            nr += 1
    for i in range(1, m - 1):
        left, mid, right = fs[i - 1], fs[i], fs[i + 1]
        if not (abs(mid) <= abs(left) and abs(mid) <= abs(right) and abs(mid) < _DIP_DEPTH
                and left * mid > 0.0 and right * mid > 0.0):
            continue
        a = -psi_max + (i - 1) * step if i > 1 else -psi_max
        b = -psi_max + (i + 1) * step if i < m - 2 else psi_max
        k = _dip_1d(params, P, a, b, kind, ctx, scratch, two)
        for j in range(k):
            if nr < roots.shape[0]:
                roots[nr] = two[j]
                nr += 1
    return nr


@_kernel
def _reach_boundary(params, P, t_lo, t_hi, inside_low, shoulder, h, theta, branch, n):
    """
    Append one shoulder's solutions near the reach boundary inside [t_lo, t_hi].

    ``offset_wrist._scan_reach_boundary``: the signed elbow angle psi is the variable.
    :return: the new row count, or HANDOFF when the rows would not fit.
    """
    if inside_low:
        inside, outside = t_lo, t_hi
    else:
        inside, outside = t_hi, t_lo
    t_b = _reach_edge(params, P, inside, outside, shoulder, _window_test(-math.pi, math.pi),
                      False)
    direction = -1.0 if inside_low else 1.0
    # kappa from the drop of |K| a probe inside, grown where K is all but tangent to 1
    # (``offset_wrist._boundary_slope``).
    probe = ow._PROBE
    while True:
        k_probe = min(max(_reach_cos(params, P, t_b + direction * probe, shoulder), -1.0), 1.0)
        if 1.0 - abs(k_probe) >= ow._PROBE_DROP or 10.0 * probe > abs(inside - t_b):
            break
        probe *= 10.0
    kappa = (1.0 - abs(k_probe)) / probe
    if not kappa > 0.0:
        return n
    folded = min(max(_reach_cos(params, P, t_b, shoulder), -1.0), 1.0) < 0.0
    psi_max = math.sqrt(2.0 * kappa * 4.0 * h)
    level = -1.0 if folded else 1.0
    slope = -level * direction * kappa
    m = ow._PSI_POINTS
    step = 2.0 * psi_max / (m - 1)
    # The grid is symmetric (psi_i = -psi_(m-1-i)), and theta6 is even in psi: both halves
    # come from one placement of theta6 each.
    # Screening samples first; the rest only in the spans they do not settle (_psi_spans).
    fs = np.empty(m)
    fill = np.empty(m, dtype=np.bool_)
    for sweep in range(2):
        for i in range(m // 2 + 1):
            if not (_psi_coarse(i, m) if sweep == 0 else fill[i] or fill[m - 1 - i]):
                continue
            psi = -psi_max + i * step if i > 0 else -psi_max
            f_mirror, f_here = _psi_pair(params, P, -psi, t_b, direction, kappa, level, slope,
                                         shoulder, folded)
            fs[i], fs[m - 1 - i] = f_here, f_mirror
        if sweep == 0 and _psi_spans(fs, m, fill) == 0:
            return n
    _psi_interpolate(fs, m, fill)
    roots = np.empty(m)
    scratch = np.empty(6)
    nr = _psi_roots(params, P, fs, psi_max, t_b, direction, kappa, level, slope, shoulder,
                    folded, False, 0.0, 0.0, scratch, roots)
    for i in range(nr):
        if n == _CAP_RAW:
            return HANDOFF
        _psi_value(params, P, roots[i], t_b, direction, kappa, level, slope, shoulder, folded,
                   theta[n])
        branch[n, 0] = shoulder
        branch[n, 1] = 1.0 if math.sin(theta[n, 2] + params[_I_BETA]) >= 0.0 else -1.0
        n += 1
    return n


@_kernel
def _scan_column(params, P, t6, f, ok, i):
    """
    Fill f[:, i] with f_b of the four branches at t6 and ok[:, i] with each shoulder's reach.

    ``kernels._branch_terms``' arithmetic, with what the branches share computed once.
    """
    a5 = params[_I_A5]
    ct, st = math.cos(t6), math.sin(t6)
    x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
    Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
    rho = math.hypot(Cx, Cy)
    wx, wy, wz = P[6], P[7], P[8]
    z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
    Py = params[_I_D1] - Cz
    for s in range(2):
        shoulder = 1.0 if s == 0 else -1.0
        if rho > 1e-300:
            c1, s1 = shoulder * Cx / rho, shoulder * Cy / rho
        else:
            c1, s1 = 1.0, 0.0
        Px = shoulder * rho - params[_I_A1]
        P2 = Px * Px + Py * Py
        K = (P2 - params[_I_K_SUB]) / params[_I_K_DIV]
        ok[s, i] = abs(K) <= _REACH
        root = math.sqrt(1.0 - K * K) if -1.0 < K < 1.0 else 0.0
        X = params[_I_A2] * K + params[_I_L]
        for e in range(2):
            Y = params[_I_A2] * (root if e == 0 else -root)
            n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
            c23 = (n_cos * params[_I_COS_BETA] + n_sin * params[_I_SIN_BETA]) / P2
            s23 = (n_sin * params[_I_COS_BETA] - n_cos * params[_I_SIN_BETA]) / P2
            f[2 * s + e, i] = -c1 * s23 * z4x - s1 * s23 * z4y - c23 * z4z


@_kernel
def _scan(params, P, a, b, npts, theta, branch, n):
    """
    Append the branch-level solutions in [a, b] (``offset_wrist._scan_interval``).

    :return: the new row count, or HANDOFF where the scan meets what it leaves to
        ``offset_wrist`` (a branch vanishing all along: a continuum).
    """
    f = np.empty((4, npts))
    ok = np.empty((2, npts), dtype=np.bool_)
    scratch = np.empty(6)
    step = (b - a) / (npts - 1)
    for i in range(npts):
        _scan_column(params, P, a + i * step if i < npts - 1 else b, f, ok, i)
    for k in range(4):
        everywhere = True
        for i in range(npts):
            if not abs(f[k, i]) < 1e-12:
                everywhere = False
                break
        if everywhere:
            return HANDOFF
    for k in range(4):
        sh = 1.0 if k < 2 else -1.0
        el = 1.0 if k % 2 == 0 else -1.0
        s = k // 2
        for i in range(npts - 1):
            if f[k, i] * f[k, i + 1] <= 0.0 and ok[s, i] and ok[s, i + 1]:
                tl = a + i * step
                th = a + (i + 1) * step if i + 1 < npts - 1 else b
                x = _illinois(params, P, tl, th, f[k, i], f[k, i + 1], False, sh, el, 0.0,
                              0.0, scratch, 80)
                n = _add_row(params, P, x, sh, el, theta, branch, n)
                if n < 0:
                    return HANDOFF
        for i in range(1, npts - 1):
            m = abs(f[k, i])
            if m <= abs(f[k, i - 1]) and m <= abs(f[k, i + 1]) and m < _DIP_DEPTH:
                tl = a + (i - 1) * step
                th = a + (i + 1) * step if i + 1 < npts - 1 else b
                n = _refine_dip(params, P, tl, th, sh, el, theta, branch, n)
                if n < 0:
                    return HANDOFF
    # Reach boundaries: f_b has a square-root corner there; the elbow angle resolves them.
    for s in range(2):
        for i in range(npts - 1):
            if ok[s, i] != ok[s, i + 1]:
                tl = a + i * step
                th = a + (i + 1) * step if i + 1 < npts - 1 else b
                n = _reach_boundary(params, P, tl, th, ok[s, i], 1.0 - 2.0 * s, step, theta,
                                    branch, n)
                if n < 0:
                    return HANDOFF
    return n


# --------------------------------------------------------------------------------------------
# The axis search: C on or near axis 1, searched over theta1 (``offset_wrist._scan_axis``).
# --------------------------------------------------------------------------------------------

_AXIS_T6 = ow._AXIS_T6
_AXIS_THETA1 = ow._AXIS_THETA1
_AXIS_C1, _AXIS_S1 = np.cos(_AXIS_THETA1), np.sin(_AXIS_THETA1)
_AXIS_FINE = ow._AXIS_FINE
_AXIS_ROOTS = (1.0, 1.0, -1.0, -1.0)
_AXIS_ELBOWS = (1.0, -1.0, 1.0, -1.0)


@_kernel
def _axis_distances(params, P, d2):
    """Fill d2 (1024,) with |C_xy|^2 (m^2), C's squared distance from axis 1, on ``_AXIS_T6``."""
    a5 = params[_I_A5]
    for i in range(_AXIS_T6.shape[0]):
        cx = P[9] - a5 * (_AXIS_COS[i] * P[0] - _AXIS_SIN[i] * P[3])
        cy = P[10] - a5 * (_AXIS_COS[i] * P[1] - _AXIS_SIN[i] * P[4])
        d2[i] = cx * cx + cy * cy


@_kernel
def _axis_windows(d2, near, lo_out, hi_out):
    """
    Fill the theta6 intervals where C passes within ``near`` (m) of axis 1.

    ``offset_wrist.axis_windows``, from :func:`_axis_distances`' d2. :return: their number
    (0: none), or HANDOFF if they do not fit.
    """
    m = _AXIS_T6.shape[0]
    near2 = near * near
    first = -1
    for i in range(m):
        if not d2[i] < near2:
            first = i
            break
    step = _AXIS_T6[1] - _AXIS_T6[0]
    if first < 0:
        lo_out[0], hi_out[0] = -math.pi, math.pi
        return 1
    n = 0
    start = -1
    for k in range(m + 1):
        inside = d2[(k + first) % m] < near2 if k < m else False
        if inside and start < 0:
            start = k
        elif not inside and start >= 0:
            if n == lo_out.shape[0]:
                return HANDOFF
            lo_out[n] = _AXIS_T6[first] + (start - 1) * step
            hi_out[n] = _AXIS_T6[first] + k * step          # (k - 1) + 1 steps
            n += 1
            start = -1
    return n


@_kernel
def _axis_ratio(params, P, theta1):
    """``D / (a5 hypot(A, B))`` and ``atan2(B, A)`` of the arm-plane condition at theta1."""
    c1, s1 = math.cos(theta1), math.sin(theta1)
    A = c1 * P[1] - s1 * P[0]
    B = c1 * P[4] - s1 * P[3]
    D = c1 * P[10] - s1 * P[9]
    R = params[_I_A5] * math.hypot(A, B)
    return (D / R if R > 0.0 else math.inf), math.atan2(B, A)


@_kernel
def _gap_terms(params, P):
    """
    Return (alpha, beta, gamma, scale) of h = D^2 - a5^2 (A^2 + B^2) along theta1.

    h(theta1) = alpha + beta cos(2 theta1) + gamma sin(2 theta1) is positive exactly where
    the plane of theta1 misses C's circle (|ratio| > 1, :func:`_axis_ratio`); ``scale``
    bounds the size of its terms, for the rounding of h.
    """
    a5sq = params[_I_A5] * params[_I_A5]
    ux, uy, vx, vy, cx, cy = P[0], P[1], P[3], P[4], P[9], P[10]
    alpha = 0.5 * (cx * cx + cy * cy) - 0.5 * a5sq * (ux * ux + uy * uy + vx * vx + vy * vy)
    beta = 0.5 * (cy * cy - cx * cx) - 0.5 * a5sq * (uy * uy - ux * ux + vy * vy - vx * vx)
    gamma = a5sq * (ux * uy + vx * vy) - cx * cy
    scale = cx * cx + cy * cy + a5sq * (ux * ux + uy * uy + vx * vx + vy * vy)
    return alpha, beta, gamma, scale


#: h below this times its scale, all along a stretch of theta1, rules out a tangency gap
#: there: |ratio| < 1 - 5e-13 (_may_gap), far beyond the rounding of a computed ratio.
_GAP_GUARD = 1e-12


@_kernel
def _may_gap(params, P, a, b):
    """
    Tell whether the plane of some theta1 in [a, b] may miss C's circle (False: provably not).

    h = alpha + rho cos(2 theta1 - psi) (:func:`_gap_terms`) is largest over [a, b] at an
    end or, where one lies inside, at a peak 2 theta1 = psi (mod 2 pi), with the value
    alpha + rho.
    """
    alpha, beta, gamma, scale = _gap_terms(params, P)
    rho = math.hypot(beta, gamma)
    guard = -_GAP_GUARD * scale
    if alpha + rho < guard:
        return False
    psi = math.atan2(gamma, beta)
    peak = 0.5 * psi + math.pi * math.ceil((2.0 * a - psi) / TWO_PI)
    if peak <= b:
        return True
    top = max(alpha + beta * math.cos(2.0 * a) + gamma * math.sin(2.0 * a),
              alpha + beta * math.cos(2.0 * b) + gamma * math.sin(2.0 * b))
    return not top < guard


@_kernel
def _axis_gap(params, P, inside, outside):
    """
    Find where |ratio| is largest between ``inside`` and ``outside`` (``offset_wrist._axis_gap``).

    Golden section, stopping at the first point of a tangency gap; none where
    :func:`_may_gap` rules a gap out. :return: (theta1, its ratio).
    """
    a, b = min(inside, outside), max(inside, outside)
    if not _may_gap(params, P, a, b):
        x = 0.5 * (a + b)
        return x, _axis_ratio(params, P, x)[0]
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    hc = abs(_axis_ratio(params, P, c)[0])
    hd = abs(_axis_ratio(params, P, d)[0])
    for _ in range(ow._AXIS_GAP_ITERATIONS):
        if hc > 1.0 or hd > 1.0:
            break
        if hc > hd:
            b, d, hd = d, c, hc
            c = b - _GOLDEN * (b - a)
            hc = abs(_axis_ratio(params, P, c)[0])
        else:
            a, c, hc = c, d, hd
            d = a + _GOLDEN * (b - a)
            hd = abs(_axis_ratio(params, P, d)[0])
    x = c if hc > hd else d
    return x, _axis_ratio(params, P, x)[0]


@_kernel
def _axis_tangency(params, P, inside, outside, ratio_out):
    """
    Close [inside, outside] to the tangency between them (``offset_wrist._axis_tangency``).

    ``inside`` is a theta1 whose plane cuts C's circle (|ratio| <= 1), ``outside`` one whose
    plane misses it (its ratio ``ratio_out``). Illinois on |ratio| - 1, which is smooth
    there. :return: the last theta1 found inside, within 1e-15 of the tangency in |ratio| or
    to rounding in theta1.
    """
    h_in = abs(_axis_ratio(params, P, inside)[0]) - 1.0
    h_out = abs(ratio_out) - 1.0
    side = 0
    for _ in range(ow._AXIS_ITERATIONS):
        denom = h_out - h_in
        x = ((inside * h_out - outside * h_in) / denom if denom != 0.0
             else 0.5 * (inside + outside))
        if not (x - inside) * (x - outside) < 0.0:
            x = 0.5 * (inside + outside)
        hx = abs(_axis_ratio(params, P, x)[0]) - 1.0
        inside, h_in, outside, h_out, side = _illinois_step(inside, h_in, outside, h_out, x,
                                                            hx, hx <= 0.0, side)
        if h_in >= -1e-15 or abs(outside - inside) <= 4e-16 * max(1.0, abs(inside)):
            break
    return inside


@_kernel
def _axis_t6(params, P, theta1, root, lo, hi):
    """
    Return theta6 putting C in the plane of theta1, by closed-form root ``root`` (+-1).

    ``offset_wrist._axis_t6``: NaN where the plane misses C's circle or theta6 leaves
    [lo, hi].
    """
    ratio, phase = _axis_ratio(params, P, theta1)
    if not abs(ratio) <= 1.0:
        return math.nan
    t6 = root * math.acos(ratio) - phase
    centre = 0.5 * (lo + hi)
    t6 = centre + (math.pi - (math.pi - (t6 - centre)) % TWO_PI)
    return t6 if lo <= t6 <= hi else math.nan


@_kernel
def _edge_candidate(params, P, e, inside, d):
    """
    Return the theta1 nearest ``inside`` whose plane holds C(e), and its distance from it.

    The plane holds C(e) at atan2(C_y(e), C_x(e)) and half a turn on; the distance is along
    direction ``d`` (+-1), from ``inside``.
    """
    a5 = params[_I_A5]
    ce, se = math.cos(e), math.sin(e)
    cx = P[9] - a5 * (ce * P[0] - se * P[3])
    cy = P[10] - a5 * (ce * P[1] - se * P[4])
    c = math.atan2(cy, cx)
    c += math.pi * round((inside - c) / math.pi)
    return c, (c - inside) * d


@_kernel
def _edge_settle(params, P, x, d, root, lo, hi):
    """
    Move theta1 ``x`` to the window's end, to rounding.

    Moves by the bisection's stop width (along ``d`` or back) to the last point inside the
    window whose neighbour along ``d`` is outside. :return: that point, or NaN if
    ``_EDGE_STEPS`` moves do not get there.
    """
    step = d * 4e-16 * max(1.0, abs(x))
    if math.isfinite(_axis_t6(params, P, x, root, lo, hi)):
        for _ in range(_EDGE_STEPS):
            y = x + step
            if not math.isfinite(_axis_t6(params, P, y, root, lo, hi)):
                return x
            x = y
    else:
        for _ in range(_EDGE_STEPS):
            x -= step
            if math.isfinite(_axis_t6(params, P, x, root, lo, hi)):
                return x
    return math.nan


@_kernel
def _axis_window_edge(params, P, inside, outside, root, lo, hi):
    """
    Close [inside, outside] to where theta6 leaves [lo, hi] (``offset_wrist._axis_window_edge``).

    ``inside``'s closed-form theta6 of root ``root`` lies in the window, ``outside``'s
    leaves it while its plane still cuts C's circle. Where it leaves, theta6 is an end e of
    the window and the plane holds C(e): theta1 is atan2(C_y(e), C_x(e)) or half a turn
    from it (:func:`_edge_candidate`). Such candidates between the two, nearer ``inside``
    first, are settled to rounding (:func:`_edge_settle`); where none settles (the other
    root's crossing, or C(e) on the axis), bisection to rounding, as the numpy path's twin
    does throughout (the two agree to a few stop widths). :return: the last theta1 found
    inside.
    """
    d = 1.0 if outside > inside else -1.0
    width = (outside - inside) * d
    x_lo, t_lo = _edge_candidate(params, P, lo, inside, d)
    x_hi, t_hi = _edge_candidate(params, P, hi, inside, d)
    if t_hi < t_lo:
        x_lo, t_lo, x_hi, t_hi = x_hi, t_hi, x_lo, t_lo
    if 0.0 <= t_lo <= width:
        x = _edge_settle(params, P, x_lo, d, root, lo, hi)
        if math.isfinite(x):
            return x
    if 0.0 <= t_hi <= width:
        x = _edge_settle(params, P, x_hi, d, root, lo, hi)
        if math.isfinite(x):
            return x
    for _ in range(ow._AXIS_ITERATIONS):
        mid = 0.5 * (inside + outside)
        if math.isfinite(_axis_t6(params, P, mid, root, lo, hi)):
            inside = mid
        else:
            outside = mid
        if abs(outside - inside) <= 4e-16 * max(1.0, abs(inside)):
            break
    return inside


@_kernel
def _axis_reach_before(params, P, start, end, root, lo, hi, h, theta, branch, n, window):
    """
    Append root ``root``'s solutions at a reach boundary between ``start`` and a row's end.

    ``offset_wrist._axis_reach_before``: the row ends at ``end`` inside a grid cell (a
    tangency or the window's end); where the arm reaches at ``start`` but not at ``end`` it
    stopped reaching in between, and no grid column sees that boundary. :return: the new
    row count, or HANDOFF.
    """
    k_s = _axis_reach_in(params, P, math.cos(start), math.sin(start), root, window)
    k_e = _axis_reach_in(params, P, math.cos(end), math.sin(end), root, window)
    if abs(k_s) <= _REACH and abs(k_e) > _REACH:         # both finite (NaN fails)
        return _axis_reach_boundary(params, P, start, end, root, lo, hi, h, theta, branch, n)
    return n


@_kernel
def _axis_gap_cells(params, P, cells):
    """
    Find the grid cells that hold a whole tangency gap (``offset_wrist._axis_gap_cells``).

    Both columns of such a cell have planes that cut C's circle, and a plane between misses
    it (C passes just off axis 1): no row is undefined at a column, so neither the ends'
    search nor a bracket need see it. Searched at each local maximum of |ratio| on the grid
    near 1 (:func:`_axis_gap` over the two cells beside it). :return: their number; fills
    ``cells`` with each one's first column.
    """
    G = _AXIS_THETA1.shape[0]
    if not _may_gap(params, P, -math.pi, math.pi):
        return 0
    a5 = params[_I_A5]
    r2 = np.empty(G)                    # ratio^2 at the columns (inf: no plane condition)
    for j in range(G):
        c1, s1 = _AXIS_C1[j], _AXIS_S1[j]
        A = c1 * P[1] - s1 * P[0]
        B = c1 * P[4] - s1 * P[3]
        D = c1 * P[10] - s1 * P[9]
        R2 = a5 * a5 * (A * A + B * B)
        r2[j] = D * D / R2 if R2 > 0.0 else math.inf
    near = (1.0 - ow._AXIS_GAP_NEAR) ** 2
    n = 0
    # The grid is periodic: its last column is its first (theta1 = +-pi), so column 0's
    # left neighbour is column G - 2, and a gap found left of -pi lies in the last cell.
    for j in range(G - 1):
        left = j - 1 if j > 0 else G - 2
        if not (near <= r2[j] <= 1.0 and r2[left] <= r2[j] and r2[j + 1] <= r2[j]):
            continue
        start = _AXIS_THETA1[j - 1] if j > 0 else 2.0 * _AXIS_THETA1[0] - _AXIS_THETA1[1]
        x, ratio = _axis_gap(params, P, start, _AXIS_THETA1[j + 1])
        if abs(ratio) > 1.0 and n < cells.shape[0]:
            cells[n] = left if x < _AXIS_THETA1[j] else j
            n += 1
    return n


@_kernel
def _axis_point(params, P, theta1, root, elbow, lo, hi, angles, theta, use_phi=False,
                phi=0.0):
    """
    Evaluate f along the axis search at theta1 (``offset_wrist._axis_values``).

    With ``use_phi`` the elbow is set by its signed angle ``phi`` instead of by K (as
    ``branch._branch_terms`` does with phi; ``elbow`` is then ignored).

    :return: (f, t6, radial sign): f is NaN where undefined (the plane misses C's circle,
        theta6 leaves [lo, hi], or the arm cannot reach). With ``angles``, fills ``theta``
        (6,) and the sign of C's radial coordinate in the plane is meaningful.
    """
    t6 = _axis_t6(params, P, theta1, root, lo, hi)
    if not math.isfinite(t6):
        return math.nan, math.nan, 0.0
    a5 = params[_I_A5]
    ct, st = math.cos(t6), math.sin(t6)
    x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
    Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
    wx, wy, wz = P[6], P[7], P[8]
    z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
    c1, s1 = math.cos(theta1), math.sin(theta1)
    r = c1 * Cx + s1 * Cy
    Px = r - params[_I_A1]
    Py = params[_I_D1] - Cz
    P2 = Px * Px + Py * Py
    if use_phi:
        K, sigma = math.cos(phi), math.sin(phi)
        P2 = math.sqrt(P2 * (params[_I_K_SUB] + params[_I_K_DIV] * K))
    else:
        K = (P2 - params[_I_K_SUB]) / params[_I_K_DIV]
        if not abs(K) <= _REACH:
            return math.nan, t6, 0.0
        sigma = elbow * math.sqrt(max(1.0 - K * K, 0.0))
    X = params[_I_A2] * K + params[_I_L]
    Y = params[_I_A2] * sigma
    n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
    c23n = n_cos * params[_I_COS_BETA] + n_sin * params[_I_SIN_BETA]
    s23n = n_sin * params[_I_COS_BETA] - n_cos * params[_I_SIN_BETA]
    f = -(c23n * z4z + s23n * (c1 * z4x + s1 * z4y)) / P2
    if not angles:
        return f, t6, 0.0
    c23, s23 = c23n / P2, s23n / P2
    theta3 = math.atan2(sigma, K) - params[_I_BETA]
    theta4 = math.atan2(c23 * (c1 * z4x + s1 * z4y) - s23 * z4z, -(s1 * z4x - c1 * z4y))
    c4, s4 = math.cos(theta4), math.sin(theta4)
    x5_x3 = c23 * (c1 * x5x + s1 * x5y) - s23 * x5z
    x5_y3 = s1 * x5x - c1 * x5y
    x5_z3 = -s23 * (c1 * x5x + s1 * x5y) - c23 * x5z
    theta[0] = math.atan2(s1, c1)
    theta[1] = math.atan2(s23, c23) - theta3
    theta[2] = theta3
    theta[3] = theta4
    theta[4] = math.atan2(x5_z3, c4 * x5_x3 + s4 * x5_y3)
    theta[5] = t6
    return f, t6, (1.0 if r >= 0.0 else -1.0)


@_kernel
def _axis_f(params, P, theta1, row, lo, hi, scratch):
    """Evaluate f of axis-search row ``row`` (a root and an elbow) at theta1 (NaN: none)."""
    return _axis_point(params, P, theta1, _AXIS_ROOTS[row], _AXIS_ELBOWS[row], lo, hi, False,
                       scratch)[0]


@_kernel
def _axis_grid(params, P, lo, hi, f):
    """
    Fill f[w] (4, G) with the four axis-search rows on the whole grid ``_AXIS_THETA1``.

    One f[w] for each theta6 window [lo[w], hi[w]] (``lo``, ``hi`` (W,), f (W, 4, G)): the
    windows share every value but the window test, so each column is computed once.

    :func:`_axis_f`'s values, with what the rows share computed once and fewer
    transcendentals. theta1's cosine and sine come from a table. Each closed-form root's
    cosine and sine come from the ratio and phase of the plane condition, and the window
    test [lo, hi] is on the cosine of theta6's distance from the window's centre. Columns j
    and j + G // 2 (theta1 half a turn apart) are one plane: they share the two values of
    theta6 (with the roots swapped), C and z4, and differ in the sign of the radial
    coordinate. (They agree with :func:`_axis_f` to rounding, which can differ at a window's
    ends; brackets are closed on :func:`_axis_f`.)
    """
    G = _AXIS_THETA1.shape[0]
    half_turn = (G - 1) // 2
    a5 = params[_I_A5]
    a1, d1, a2, L = params[_I_A1], params[_I_D1], params[_I_A2], params[_I_L]
    k_sub, k_div = params[_I_K_SUB], params[_I_K_DIV]
    cb, sb = params[_I_COS_BETA], params[_I_SIN_BETA]
    wx, wy, wz = P[6], P[7], P[8]
    nw = lo.shape[0]
    window = np.empty((nw, 4))            # each window's test (_window_test)
    for w in range(nw):
        window[w] = _window_test(lo[w], hi[w])
    inside = np.empty(nw)                 # 1.0 where the column's theta6 is in the window
    for j in range(half_turn + 1):
        c1, s1 = _AXIS_C1[j], _AXIS_S1[j]
        A = c1 * P[1] - s1 * P[0]
        B = c1 * P[4] - s1 * P[3]
        D = c1 * P[10] - s1 * P[9]
        h = math.hypot(A, B)
        R = a5 * h
        ratio = D / R if R > 0.0 else math.inf
        if not abs(ratio) <= 1.0:
            for w in range(nw):
                for row in range(4):
                    f[w, row, j] = f[w, row, j + half_turn] = math.nan
            continue
        cos_phase, sin_phase = A / h, B / h
        sin_alpha = math.sqrt(max(1.0 - ratio * ratio, 0.0))
        for k in range(2):
            root = 1.0 if k == 0 else -1.0
            # cos and sin of root * acos(ratio) - atan2(B, A).
            ct = ratio * cos_phase + root * sin_alpha * sin_phase
            st = root * sin_alpha * cos_phase - ratio * sin_phase
            # Half a turn on, this theta6 is the other root's.
            other = 2 * (1 - k)
            any_inside = False
            for w in range(nw):
                ok = window[w, 0] != 0.0 or ct * window[w, 1] + st * window[w, 2] >= window[w, 3]
                inside[w] = 1.0 if ok else 0.0
                any_inside = any_inside or ok
                if not ok:
                    f[w, 2 * k, j] = f[w, 2 * k + 1, j] = math.nan
                    f[w, other, j + half_turn] = f[w, other + 1, j + half_turn] = math.nan
            if not any_inside:
                continue
            x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
            Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
            z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
            r = c1 * Cx + s1 * Cy
            radial = c1 * z4x + s1 * z4y
            Py = d1 - Cz
            for side in range(2):
                sign = 1.0 if side == 0 else -1.0
                row = 2 * k if side == 0 else other
                col = j if side == 0 else j + half_turn
                Px = sign * r - a1
                P2 = Px * Px + Py * Py
                K = (P2 - k_sub) / k_div
                f_up = f_down = math.nan              # the two elbows
                if abs(K) <= _REACH:
                    root_k = math.sqrt(max(1.0 - K * K, 0.0))
                    X = a2 * K + L
                    scale = -1.0 / P2
                    for e in range(2):
                        Y = a2 * (root_k if e == 0 else -root_k)
                        n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
                        c23n = n_cos * cb + n_sin * sb
                        s23n = n_sin * cb - n_cos * sb
                        value = (c23n * z4z + s23n * sign * radial) * scale
                        if e == 0:
                            f_up = value
                        else:
                            f_down = value
                for w in range(nw):
                    if inside[w] != 0.0:
                        f[w, row, col], f[w, row + 1, col] = f_up, f_down


@_kernel
def _axis_plane_root(params, P, c1, s1, root):
    """
    Return cos, sin of the closed-form theta6 of root ``root`` in the plane of theta1.

    ``c1``, ``s1``: theta1's cosine and sine. theta6's come from the plane condition's ratio
    and phase (as in ``_axis_grid``), not from theta6; they are NaN where the plane misses
    C's circle.
    """
    A = c1 * P[1] - s1 * P[0]
    B = c1 * P[4] - s1 * P[3]
    D = c1 * P[10] - s1 * P[9]
    h = math.hypot(A, B)
    if not params[_I_A5] * h > 0.0:
        return math.nan, math.nan
    ratio = D / (params[_I_A5] * h)
    if not abs(ratio) <= 1.0:
        return math.nan, math.nan
    sin_alpha = math.sqrt(1.0 - ratio * ratio)
    return (ratio * A + root * sin_alpha * B) / h, (root * sin_alpha * A - ratio * B) / h


@_kernel
def _axis_k(params, P, c1, s1, ct, st):
    """Return the elbow cosine K at theta1 (cosine, sine c1, s1) and theta6 (ct, st)."""
    a5 = params[_I_A5]
    Cx = P[9] - a5 * (ct * P[0] - st * P[3])
    Cy = P[10] - a5 * (ct * P[1] - st * P[4])
    Cz = P[11] - a5 * (ct * P[2] - st * P[5])
    Px = c1 * Cx + s1 * Cy - params[_I_A1]
    Py = params[_I_D1] - Cz
    return (Px * Px + Py * Py - params[_I_K_SUB]) / params[_I_K_DIV]


@_kernel
def _axis_reach_near(params, P, c1, s1, root):
    """Return the elbow cosine K of axis-search root ``root`` at theta1's c1, s1 (NaN: none)."""
    ct, st = _axis_plane_root(params, P, c1, s1, root)
    if not math.isfinite(ct):
        return math.nan
    return _axis_k(params, P, c1, s1, ct, st)


@_kernel
def _axis_reach_in(params, P, c1, s1, root, window):
    """:func:`_axis_reach_near`'s K, NaN where theta6 is outside ``window`` (_window_test)."""
    ct, st = _axis_plane_root(params, P, c1, s1, root)
    if not math.isfinite(ct):
        return math.nan
    if window[0] == 0.0 and ct * window[1] + st * window[2] < window[3]:
        return math.nan
    return _axis_k(params, P, c1, s1, ct, st)


@_kernel
def _axis_phi_pair(params, P, c1, s1, root, window, phi):
    """
    Return :func:`_axis_point`'s f at theta1 with elbow angles phi and -phi (NaN: none).

    ``c1``, ``s1``: theta1's cosine and sine; ``window`` (4,): the theta6 window's
    :func:`_window_test` constants. One evaluation for both: theta6 and C do not depend on
    the elbow, and the two angles share K and differ in the sign of its sine. theta6's cosine
    and sine come from the plane condition (as in :func:`_axis_grid`, window test included).
    """
    ct, st = _axis_plane_root(params, P, c1, s1, root)
    if not math.isfinite(ct):
        return math.nan, math.nan
    a5 = params[_I_A5]
    if window[0] == 0.0 and ct * window[1] + st * window[2] < window[3]:
        return math.nan, math.nan
    x5x, x5y, x5z = ct * P[0] - st * P[3], ct * P[1] - st * P[4], ct * P[2] - st * P[5]
    Cx, Cy, Cz = P[9] - a5 * x5x, P[10] - a5 * x5y, P[11] - a5 * x5z
    wx, wy, wz = P[6], P[7], P[8]
    z4x, z4y, z4z = x5y * wz - x5z * wy, x5z * wx - x5x * wz, x5x * wy - x5y * wx
    Px = c1 * Cx + s1 * Cy - params[_I_A1]
    Py = params[_I_D1] - Cz
    K, sigma = math.cos(phi), math.sin(phi)
    P2 = math.sqrt((Px * Px + Py * Py) * (params[_I_K_SUB] + params[_I_K_DIV] * K))
    X = params[_I_A2] * K + params[_I_L]
    radial = c1 * z4x + s1 * z4y
    Y = params[_I_A2] * sigma
    cb, sb = params[_I_COS_BETA], params[_I_SIN_BETA]
    u_cos, u_sin = Px * X - Py * Y, Px * Y + Py * X          # elbow angle +phi
    d_cos, d_sin = Px * X + Py * Y, Py * X - Px * Y          # elbow angle -phi
    f_up = -((u_cos * cb + u_sin * sb) * z4z + (u_sin * cb - u_cos * sb) * radial) / P2
    f_down = -((d_cos * cb + d_sin * sb) * z4z + (d_sin * cb - d_cos * sb) * radial) / P2
    return f_up, f_down


@_kernel
def _axis_theta1(params, P, psi, t_b, direction, kappa, level, slope, root):
    """
    Place theta1 where the axis search's elbow angle is exactly psi (even in psi).

    :return: (theta1, its cosine, its sine); NaN where there is none.
    """
    delta = direction * psi * psi / (2.0 * kappa)
    target = level * math.cos(psi)
    cb, sb = math.cos(t_b), math.sin(t_b)
    for _ in range(ow._PSI_NEWTON):
        c1, s1 = _cos_sin_near(t_b, cb, sb, delta)
        k = _axis_reach_near(params, P, c1, s1, root)
        if not math.isfinite(k):
            return math.nan, math.nan, math.nan
        moved = delta - (k - target) / slope
        if moved == delta:
            return t_b + delta, c1, s1  # a fixed point: further steps would not move it
        delta = moved
    c1, s1 = _cos_sin_near(t_b, cb, sb, delta)
    return t_b + delta, c1, s1


@_kernel
def _axis_psi(params, P, psi, t_b, direction, kappa, level, slope, root, folded, lo, hi,
              angles, theta):
    """Evaluate the axis search at elbow angle psi (theta1 placed so K = cos psi): (f, radial)."""
    x = _axis_theta1(params, P, psi, t_b, direction, kappa, level, slope, root)[0]
    if not math.isfinite(x):
        return math.nan, 0.0
    f, _, radial = _axis_point(params, P, x, root, 1.0, lo, hi, angles, theta, True,
                               math.pi - psi if folded else psi)
    return f, radial


@_kernel
def _axis_reach_boundary(params, P, t_in, t_out, root, lo, hi, h, theta, branch, n):
    """
    Append one axis-search root's solutions near the reach boundary between t_in and t_out.

    ``offset_wrist._axis_reach_boundary``: over the signed elbow angle psi, theta1 placed so
    that K(theta1) = cos(psi). :return: the new row count, or HANDOFF.
    """
    window = _window_test(lo, hi)
    t_b = _reach_edge(params, P, t_in, t_out, root, window, True)
    if not math.isfinite(t_b):
        return n
    direction = 1.0 if t_in > t_out else -1.0
    k_b = _reach_k(params, P, t_b, root, window, True)
    # kappa from the drop of |K| a probe inside, grown where K is all but tangent to 1
    # (``offset_wrist._boundary_slope``).
    probe = ow._PROBE
    while True:
        k_probe = _reach_k(params, P, t_b + direction * probe, root, window, True)
        if not (math.isfinite(k_probe) and math.isfinite(k_b)):
            return n
        if (1.0 - min(abs(k_probe), 1.0) >= ow._PROBE_DROP
                or 10.0 * probe > abs(t_in - t_b)):
            break
        probe *= 10.0
    kappa = (1.0 - min(abs(k_probe), 1.0)) / probe
    if not kappa > 0.0:
        return n
    folded = k_b < 0.0
    level = -1.0 if folded else 1.0
    slope = -level * direction * kappa
    psi_max = math.sqrt(2.0 * kappa * 4.0 * h)
    m = ow._PSI_POINTS
    step = 2.0 * psi_max / (m - 1)
    scratch = np.empty(6)
    # theta1 is even in psi: one placement serves the grid point and its mirror.
    # Screening samples first; the rest only in the spans they do not settle (_psi_spans).
    fs = np.empty(m)
    fill = np.empty(m, dtype=np.bool_)
    for sweep in range(2):
        for i in range(m // 2 + 1):
            if not (_psi_coarse(i, m) if sweep == 0 else fill[i] or fill[m - 1 - i]):
                continue
            psi = -psi_max + i * step if i > 0 else -psi_max
            x, c1, s1 = _axis_theta1(params, P, psi, t_b, direction, kappa, level, slope,
                                     root)
            if not math.isfinite(x):
                fs[i] = fs[m - 1 - i] = math.nan
                continue
            fs[i], fs[m - 1 - i] = _axis_phi_pair(params, P, c1, s1, root, window,
                                                  math.pi - psi if folded else psi)
        if sweep == 0 and _psi_spans(fs, m, fill) == 0:
            return n
    _psi_interpolate(fs, m, fill)
    roots = np.empty(m)
    nr = _psi_roots(params, P, fs, psi_max, t_b, direction, kappa, level, slope, root, folded,
                    True, lo, hi, scratch, roots)
    for i in range(nr):
        if n == _CAP_RAW:
            return HANDOFF
        fr, radial = _axis_psi(params, P, roots[i], t_b, direction, kappa, level, slope, root,
                               folded, lo, hi, True, theta[n])
        if math.isfinite(fr) and abs(fr) < 1e-9:
            branch[n, 0] = radial
            branch[n, 1] = 1.0 if math.sin(theta[n, 2] + params[_I_BETA]) >= 0.0 else -1.0
            n += 1
    return n


@_kernel
def _push_bracket(brackets, rows, nb, row, x0, f0, x1, f1):
    """
    Append the bracket of row ``row`` between x0 and x1 (values f0, f1), ends in order.

    ``brackets`` (4, cap) holds each bracket's a, b, f(a), f(b), ``rows`` (cap,) its row.
    :return: the new count, or -1 when they are full.
    """
    if nb == rows.shape[0]:
        return -1
    rows[nb] = row
    if x0 <= x1:
        brackets[0, nb], brackets[1, nb], brackets[2, nb], brackets[3, nb] = x0, x1, f0, f1
    else:
        brackets[0, nb], brackets[1, nb], brackets[2, nb], brackets[3, nb] = x1, x0, f1, f0
    return nb + 1


@_kernel
def _scan_axis(params, P, lo, hi, f, theta, branch, n):
    """
    Append the solutions whose C lies near axis 1, for theta6 in [lo, hi].

    Searched over theta1 (``offset_wrist._scan_axis``), from f (4, G), the window's
    :func:`_axis_grid`. :return: the new row count, or HANDOFF.
    """
    G = _AXIS_THETA1.shape[0]
    scratch = np.empty(6)
    cap = 512
    b_row = np.empty(cap, dtype=np.int64)
    brackets = np.empty((4, cap))         # each bracket's a, b, f(a), f(b)
    b_a, b_b, b_fa, b_fb = brackets[0], brackets[1], brackets[2], brackets[3]
    nb = 0
    fine = np.empty(_AXIS_FINE.shape[0])
    # The columns where rows 0 and 2 (one per closed-form root) change between defined and
    # undefined, in order: the reach boundaries are searched there after the brackets.
    ends = np.empty((2, G), dtype=np.int64)
    n_ends = np.zeros(2, dtype=np.int64)
    turns = np.empty(G, dtype=np.int64)
    h = _AXIS_THETA1[1] - _AXIS_THETA1[0]
    window = _window_test(lo, hi)
    for row in range(4):
        # Each test starts with a comparison that NaN fails: an undefined column costs one.
        for j in range(G - 1):
            fa, fb = f[row, j], f[row, j + 1]
            if fa * fb <= 0.0 and math.isfinite(fa) and math.isfinite(fb):
                nb = _push_bracket(brackets, b_row, nb, row, _AXIS_THETA1[j], fa,
                                   _AXIS_THETA1[j + 1], fb)
                if nb < 0:
                    return HANDOFF
        # A local minimum of |f| without a sign change may hide a close pair: resample.
        # (Periodic: column 0's left neighbour is column G - 2, the last column is the
        # first.)
        for j in range(G - 1):
            fm = f[row, j]
            if not abs(fm) < ow._AXIS_DIP:
                continue                # NaN included
            fl = f[row, j - 1] if j > 0 else f[row, G - 2]
            left = abs(fl) if math.isfinite(fl) else math.inf
            right = abs(f[row, j + 1]) if math.isfinite(f[row, j + 1]) else math.inf
            # A neighbour may be undefined: the dip can sit next to a row's end.
            if not (abs(fm) <= left and abs(fm) <= right
                    and (left == math.inf or fl * fm > 0.0)
                    and (right == math.inf or f[row, j + 1] * fm > 0.0)):
                continue
            for k in range(fine.shape[0]):
                fine[k] = _axis_f(params, P, _AXIS_THETA1[j] + _AXIS_FINE[k], row, lo, hi,
                                  scratch)
            for k in range(fine.shape[0] - 1):
                if (math.isfinite(fine[k]) and math.isfinite(fine[k + 1])
                        and fine[k] * fine[k + 1] <= 0.0):
                    x = _AXIS_THETA1[j]
                    nb = _push_bracket(brackets, b_row, nb, row, x + _AXIS_FINE[k], fine[k],
                                       x + _AXIS_FINE[k + 1], fine[k + 1])
                    if nb < 0:
                        return HANDOFF
        # Where the plane stops cutting C's circle the two closed-form roots meet: close
        # each such end to the tangency and bracket the stretch up to it. (The ends are found
        # by a tight pass first: few columns are ends.)
        nt = 0
        fin_k = math.isfinite(f[row, 0])
        for j in range(G - 1):
            fin_j, fin_k = fin_k, math.isfinite(f[row, j + 1])
            if fin_j != fin_k:
                turns[nt] = j
                nt += 1
        for t in range(nt):
            j = turns[t]
            fin_j = math.isfinite(f[row, j])
            if row % 2 == 0:
                ends[row // 2, n_ends[row // 2]] = j
                n_ends[row // 2] += 1
            start = _AXIS_THETA1[j] if fin_j else _AXIS_THETA1[j + 1]
            outside = _AXIS_THETA1[j + 1] if fin_j else _AXIS_THETA1[j]
            f_in = f[row, j] if fin_j else f[row, j + 1]
            ratio_out = _axis_ratio(params, P, outside)[0]
            root = _AXIS_ROOTS[row]
            if (not abs(ratio_out) > 1.0
                    and not math.isfinite(_axis_t6(params, P, outside, root, lo, hi))):
                # The far end's plane cuts C's circle with its theta6 outside the window
                # (theta6 turns fast near a tangency): bracket the stretch up to the
                # window's end.
                edge = _axis_window_edge(params, P, start, outside, root, lo, hi)
                if row % 2 == 0:
                    n = _axis_reach_before(params, P, start, edge, root, lo, hi, h, theta,
                                           branch, n, window)
                    if n < 0:
                        return HANDOFF
                f_edge = _axis_f(params, P, edge, row, lo, hi, scratch)
                if math.isfinite(f_edge) and f_in * f_edge <= 0.0:
                    nb = _push_bracket(brackets, b_row, nb, row, start, f_in, edge, f_edge)
                    if nb < 0:
                        return HANDOFF
            if not abs(ratio_out) > 1.0:
                # The far end may be undefined for another reason (out of reach) with a
                # tangency gap between (C near axis 1 at full stretch): look for it.
                outside, ratio_out = _axis_gap(params, P, start, outside)
                if not abs(ratio_out) > 1.0:
                    continue
            inside = _axis_tangency(params, P, start, outside, ratio_out)
            f_end = _axis_f(params, P, inside, row, lo, hi, scratch)
            if math.isfinite(f_end) and f_in * f_end <= 0.0:
                nb = _push_bracket(brackets, b_row, nb, row, start, f_in, inside, f_end)
                if nb < 0:
                    return HANDOFF
            # The other root goes on from the tangency, back toward start (its row with the
            # same elbow: partner). Where its theta6 leaves the window before start, no
            # column sees that sliver of its row: bracket it from the window's end to the
            # tangency.
            partner = (row + 2) % 4
            if (not math.isfinite(f[partner, j if fin_j else j + 1])
                    and not math.isfinite(_axis_t6(params, P, start, -root, lo, hi))
                    and math.isfinite(_axis_t6(params, P, inside, -root, lo, hi))):
                edge = _axis_window_edge(params, P, inside, start, -root, lo, hi)
                f_t = _axis_f(params, P, inside, partner, lo, hi, scratch)
                f_e = _axis_f(params, P, edge, partner, lo, hi, scratch)
                if math.isfinite(f_t) and math.isfinite(f_e) and f_t * f_e <= 0.0:
                    nb = _push_bracket(brackets, b_row, nb, partner, edge, f_e, inside, f_t)
                    if nb < 0:
                        return HANDOFF
            if row % 2 == 0:
                n = _axis_reach_before(params, P, start, inside, root, lo, hi, h, theta,
                                       branch, n, window)
                if n < 0:
                    return HANDOFF
                # The other root goes on from the tangency and may leave the reach before
                # the next grid column (C near axis 1 near full stretch): no column sees
                # it defined, so its reach boundary is searched from here.
                other = -_AXIS_ROOTS[row]
                k_t = _axis_reach_in(params, P, math.cos(inside), math.sin(inside), other,
                                     window)
                k_s = _axis_reach_in(params, P, math.cos(start), math.sin(start), other,
                                     window)
                if abs(k_t) <= _REACH and abs(k_s) > _REACH:     # both finite (NaN fails)
                    n = _axis_reach_boundary(params, P, inside, start, other, lo, hi, h,
                                             theta, branch, n)
                    if n < 0:
                        return HANDOFF
    # Where the arm stops reaching (|K| = 1, full stretch or fold) a root's two elbows meet:
    # searched over the elbow angle (f is NaN beyond; the theta6 search does the same).
    for k in range(2):
        root = _AXIS_ROOTS[2 * k]
        for e in range(n_ends[k]):
            j = ends[k, e]
            k_j = _axis_reach_in(params, P, _AXIS_C1[j], _AXIS_S1[j], root, window)
            k_k = _axis_reach_in(params, P, _AXIS_C1[j + 1], _AXIS_S1[j + 1], root, window)
            if not (math.isfinite(k_j) and math.isfinite(k_k)):
                continue
            if (abs(k_j) <= _REACH) == (abs(k_k) <= _REACH):
                continue
            if abs(k_j) <= _REACH:
                t_in, t_out = _AXIS_THETA1[j], _AXIS_THETA1[j + 1]
            else:
                t_in, t_out = _AXIS_THETA1[j + 1], _AXIS_THETA1[j]
            n = _axis_reach_boundary(params, P, t_in, t_out, root, lo, hi, h, theta, branch, n)
            if n < 0:
                return HANDOFF
    for i in range(nb):
        row = b_row[i]
        m = _axis_close(params, P, b_a[i], b_b[i], b_fa[i], b_fb[i], row, lo, hi, scratch,
                        theta, branch, n)
        if m == n:
            # A bracket that does not close may straddle a tangency gap inside its cell: the
            # plane stops cutting C's circle and cuts it again before the next column (C near
            # axis 1 with theta5 near 0), and f is undefined between.
            m = _axis_split(params, P, b_a[i], b_b[i], b_fa[i], b_fb[i], row, lo, hi, scratch,
                            theta, branch, n)
        if m < 0:
            return HANDOFF
        n = m
    # A cell that holds a whole tangency gap (C just off axis 1, theta5 near 0 or pi) can
    # hold roots on either side of the gap with no sign change between its columns, where
    # f is steep: each side of the gap is bracketed on its own (_axis_split).
    cells = np.empty(8, dtype=np.int64)
    for c in range(_axis_gap_cells(params, P, cells)):
        j = cells[c]
        for row in range(4):
            fa, fb = f[row, j], f[row, j + 1]
            if not fa * fb > 0.0:               # a bracket already, or undefined (NaN)
                continue
            n = _axis_split(params, P, _AXIS_THETA1[j], _AXIS_THETA1[j + 1], fa, fb, row,
                            lo, hi, scratch, theta, branch, n)
            if n < 0:
                return HANDOFF
    return n


@_kernel
def _axis_close(params, P, a, b, fa, fb, row, lo, hi, scratch, theta, branch, n):
    """
    Close one bracket [a, b] of axis-search row ``row`` and append its root if it is one.

    :return: the new row count (n where the closed point is no root), or HANDOFF.
    """
    x = _illinois(params, P, a, b, fa, fb, True, float(row), 0.0, lo, hi, scratch,
                  ow._AXIS_ITERATIONS)
    if n == _CAP_RAW:
        return HANDOFF
    fx, t6, radial = _axis_point(params, P, x, _AXIS_ROOTS[row], _AXIS_ELBOWS[row], lo, hi,
                                 True, theta[n])
    if not math.isfinite(fx):
        return n
    if not abs(fx) < 1e-9:
        # Where f is steep to rounding in theta1 (a root next to a tangency near full
        # stretch) the closed point's value is the rounding of f there: a sign change
        # within the bracket's last width is a root all the same (its row is FK-verified).
        if not abs(fx) < ow._AXIS_ROUNDED:
            return n
        step = ow._AXIS_ROUNDING_WIDTH * max(1.0, abs(x)) / ow._AXIS_ROUNDING_STEPS
        changes = False
        for k in range(1, ow._AXIS_ROUNDING_STEPS + 1):
            for sign in (-1.0, 1.0):
                if _axis_f(params, P, x + sign * k * step, row, lo, hi, scratch) * fx <= 0.0:
                    changes = True                          # NaN fails
            if changes:
                break
        if not changes:
            return n
    branch[n, 0], branch[n, 1] = radial, _AXIS_ELBOWS[row]
    return n + 1


@_kernel
def _axis_split(params, P, a, b, fa, fb, row, lo, hi, scratch, theta, branch, n):
    """
    Split a bracket of row ``row`` at a tangency gap inside it (``offset_wrist._axis_split``).

    Where |ratio| exceeds 1 somewhere in [a, b] (:func:`_axis_gap`), each end is closed to
    the gap's edge on its side (:func:`_axis_tangency`), and each side whose values change
    sign is closed as a bracket of its own. :return: the new row count, or HANDOFF.
    """
    x_gap, ratio_gap = _axis_gap(params, P, a, b)
    if not abs(ratio_gap) > 1.0:
        return n
    for side in range(2):
        start, f_start = (a, fa) if side == 0 else (b, fb)
        edge = _axis_tangency(params, P, start, x_gap, ratio_gap)
        f_edge = _axis_f(params, P, edge, row, lo, hi, scratch)
        if not (math.isfinite(f_edge) and f_start * f_edge <= 0.0):
            continue
        if start <= edge:
            n = _axis_close(params, P, start, edge, f_start, f_edge, row, lo, hi, scratch,
                            theta, branch, n)
        else:
            n = _axis_close(params, P, edge, start, f_edge, f_start, row, lo, hi, scratch,
                            theta, branch, n)
        if n < 0:
            return n
    return n


@_kernel
def _subtract_spans(lo, hi, n, holes_lo, holes_hi, m):
    """Remove the holes (mod 2 pi) from the first n spans in place; return the new count."""
    cap = lo.shape[0]
    out_lo, out_hi = np.empty(cap), np.empty(cap)
    for h in range(m):
        for k in (-1.0, 0.0, 1.0, 2.0):
            a_h, b_h = holes_lo[h] + k * TWO_PI, holes_hi[h] + k * TWO_PI
            c = 0
            for i in range(n):
                a, b = lo[i], hi[i]
                if b <= a_h or a >= b_h:
                    pieces = ((a, b, True), (0.0, 0.0, False))
                else:
                    pieces = ((a, a_h, a < a_h), (b_h, b, b > b_h))
                for x, y, keep in pieces:
                    if keep:
                        if c == cap:
                            return -1
                        out_lo[c], out_hi[c] = x, y
                        c += 1
            n = c
            for i in range(n):
                lo[i], hi[i] = out_lo[i], out_hi[i]
    return n


# --------------------------------------------------------------------------------------------
# One pose: every solution, verified and deduplicated.
# --------------------------------------------------------------------------------------------

@_kernel
def _may_near_axis(params, P):
    """Tell whether C may pass within ``_AXIS_NEAR`` of axis 1 (False: provably not)."""
    a5 = params[_I_A5]
    # |C_xy(t6) - c0_xy| <= a5 sqrt(|u_xy|^2 + |v_xy|^2): no grid point can be near when
    # c0 is further than that from the axis.
    swing = a5 * math.sqrt(P[0] * P[0] + P[1] * P[1] + P[3] * P[3] + P[4] * P[4])
    return math.hypot(P[9], P[10]) - swing <= 1.001 * _AXIS_NEAR


@_kernel
def solve_all(params, P, theta, branch):
    """
    Every DH solution of a flange pose before verification: ``offset_wrist.solve_all``.

    :param P: ndarray (12,), the flange pose floats. :param theta: ndarray (_CAP_RAW, 6) and
        ``branch`` (_CAP_RAW, 2), filled with the rows.
    :return: the number of rows, or HANDOFF.
    """
    c0z = P[11] - params[_I_D1]
    reach = params[_I_A1] + params[_I_A2] + params[_I_L] + params[_I_A5] + 1e-9
    if math.sqrt(P[9] * P[9] + P[10] * P[10] + c0z * c0z) > reach:
        return 0
    if params[_I_SPHERICAL] != 0.0:
        return HANDOFF
    buf = np.empty((6, 2 * _CAP_SPANS))           # one allocation; the rows are views
    axis_lo, axis_hi = buf[0, :_CAP_SPANS], buf[0, _CAP_SPANS:]
    n_axis = 0
    if _may_near_axis(params, P):
        d2 = np.empty(_AXIS_T6.shape[0])
        _axis_distances(params, P, d2)
        n_axis = _axis_windows(d2, _AXIS_NEAR, axis_lo, axis_hi)
        if n_axis < 0:
            return HANDOFF
    a, b = buf[1, :_D + 1], buf[1, _D + 1:2 * _D + 2]
    clean, m2, noise = _spectrum(params, P, a, b)
    if not clean:
        return HANDOFF
    roots, unresolved = buf[2, :_CAP_SPANS], buf[2, _CAP_SPANS:]
    lo, hi = buf[3], buf[4]
    counts = np.zeros(2, dtype=np.int64)
    if not _roots_of_g(params, P, a, b, m2, noise, n_axis > 0, roots, lo, hi, counts):
        return HANDOFF
    nf = counts[1]
    if not _assign_and_polish(params, P, roots, counts[0], theta, branch, unresolved, counts):
        return HANDOFF
    n, nu = counts[0], counts[1]
    # The flat stretches, widened, and windows around the unpolished roots: scanned.
    for i in range(nf):
        w = max(1e-7, hi[i] - lo[i])
        lo[i], hi[i] = lo[i] - w, hi[i] + w
    if n_axis > 0:
        # Where C passes within _AXIS_SKIP of axis 1 the axis search covers the flats.
        skip_lo, skip_hi = buf[5, :_CAP_SPANS], buf[5, _CAP_SPANS:]
        n_skip = _axis_windows(d2, ow._AXIS_SKIP, skip_lo, skip_hi)
        if n_skip < 0:
            return HANDOFF
        nf = _subtract_spans(lo, hi, nf, skip_lo, skip_hi, n_skip)
        if nf < 0 or nf + nu > lo.shape[0]:
            return HANDOFF
    for i in range(nu):
        lo[nf + i] = unresolved[i] - ow._UNRESOLVED_HALF
        hi[nf + i] = unresolved[i] + ow._UNRESOLVED_HALF
    nw = nf + nu
    if nw > 1:
        nw = _merge_spans(lo, hi, nw, 0.0)
    for i in range(nw):
        npts = max(64, min(4096, int((hi[i] - lo[i]) / _SCAN_STEP)))
        n = _scan(params, P, lo[i], hi[i], npts, theta, branch, n)
        if n < 0:
            return HANDOFF
    if n_axis > 0:
        # Near axis 1 the theta1 search replaces the theta6 search's rows.
        a5 = params[_I_A5]
        kept = 0
        for i in range(n):
            ct, st = math.cos(theta[i, 5]), math.sin(theta[i, 5])
            cx = P[9] - a5 * (ct * P[0] - st * P[3])
            cy = P[10] - a5 * (ct * P[1] - st * P[4])
            if math.hypot(cx, cy) >= ow._AXIS_HANDOFF:
                for j in range(6):
                    theta[kept, j] = theta[i, j]
                branch[kept, 0], branch[kept, 1] = branch[i, 0], branch[i, 1]
                kept += 1
        n = kept
        for i in range(n_axis):
            axis_lo[i] -= ow._AXIS_MARGIN
            axis_hi[i] += ow._AXIS_MARGIN
        f = np.empty((n_axis, 4, _AXIS_THETA1.shape[0]))
        _axis_grid(params, P, axis_lo[:n_axis], axis_hi[:n_axis], f)
        for i in range(n_axis):
            n = _scan_axis(params, P, axis_lo[i], axis_hi[i], f[i], theta, branch, n)
            if n < 0:
                return HANDOFF
    return n


@_kernel
def verified_solutions(params, F, T, Q, branch, pe, oe, merge_tol, merge_radius, merge_noise):
    """
    All distinct solutions of tool pose T, FK-verified: ``RobotModel._verified_solutions``.

    :param F: ndarray (4, 4), the flange pose of T. :param Q: ndarray (_CAP_RAW, 6), filled
        with the joint values (rad, wrapped to (-pi, pi]), most accurate first; ``branch``
        (_CAP_RAW, 2) with their (shoulder, elbow) signs and ``pe``, ``oe`` (_CAP_RAW,) with
        their FK residuals (m, rad).
    :return: the number of solutions, or HANDOFF.
    """
    small = np.empty(24)                          # one allocation; P, q and mid are views
    P, q, mid = small[:12], small[12:18], small[18:]
    flange_floats(params, F, P)
    theta = np.empty((_CAP_RAW, 6))
    raw_branch = np.empty((_CAP_RAW, 2))
    n = solve_all(params, P, theta, raw_branch)
    if n < 0:
        return n
    n = stretch_axis_rows(params, P, T, theta, raw_branch, n)
    if n == 0:
        return 0
    tol = params[_I_TOL]
    per_row = np.empty((3, n))
    res, vpe, voe = per_row[0], per_row[1], per_row[2]
    order = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        for j in range(6):
            q[j] = _wrap(params[_I_SIGN + j] * (theta[i, j] - params[_I_SHIFT + j]))
        p_err, o_err = fk_residual(params, q, T)
        if REFINE_ABOVE < p_err + o_err <= REFINE_BELOW:
            # Solved only loosely (an ill-conditioned reduction): to rounding in q.
            p_err, o_err = refine(params, P, T, q, p_err, o_err, REFINE_MOVE)
            for j in range(6):
                q[j] = _wrap(q[j])
        if p_err <= tol and o_err <= tol:
            for j in range(6):
                theta[m, j] = q[j]
            raw_branch[m, 0], raw_branch[m, 1] = raw_branch[i, 0], raw_branch[i, 1]
            vpe[m], voe[m] = p_err, o_err
            res[m] = p_err + o_err
            m += 1
    # Most accurate first (stable), then a row goes when a kept row is the same solution.
    for i in range(m):
        order[i] = i
    for i in range(1, m):
        k = order[i]
        j = i - 1
        while j >= 0 and res[order[j]] > res[k]:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = k
    kept = 0
    far = 2.0 * max(merge_tol, merge_radius)
    for a in range(m):
        ia = order[a]
        duplicate = False
        for c in range(kept):
            d = 0.0
            for j in range(6):
                x = theta[ia, j] - Q[c, j]
                if far < abs(x) < TWO_PI - far:
                    # Both rows are wrapped, so this joint alone is further apart than
                    # merge_tol and merge_radius: neither test below can hold.
                    d = math.inf
                    break
                d = max(d, abs(_wrap(x)))
            if d <= merge_tol:
                duplicate = True
                break
            if d <= merge_radius:
                # One solution when the midpoint is a solution too, to rounding: straight,
                # or taken back onto a curve of solutions (kernels.one_curve).
                for j in range(6):
                    mid[j] = Q[c, j] + 0.5 * _wrap(theta[ia, j] - Q[c, j])
                pm, om = fk_residual(params, mid, T)
                bound = 2.0 * max(res[ia], pe[c] + oe[c]) + merge_noise
                if pm + om <= bound or one_curve(params, P, T, Q[c], theta[ia], d, bound):
                    duplicate = True
                    break
        if not duplicate:
            for j in range(6):
                Q[kept, j] = theta[ia, j]
            branch[kept, 0], branch[kept, 1] = raw_branch[ia, 0], raw_branch[ia, 1]
            pe[kept], oe[kept] = vpe[ia], voe[ia]
            kept += 1
    return kept


@_kernel
def _windings(params, q, Q_out, n):
    """
    Append every 2 pi representative of ``q`` within the limits (``RobotModel``'s order).

    :return: the new row count, or FULL when ``Q_out`` cannot hold them.
    """
    options = np.empty((6, 5))
    ints = np.zeros((2, 6), dtype=np.int64)       # one allocation: counts and digits
    counts, digits = ints[0], ints[1]
    total = 1
    for j in range(6):
        lo, hi = params[_I_LO + j], params[_I_HI + j]
        for w in _WINDINGS:
            v = q[j] + w * TWO_PI
            if lo <= v <= hi:
                options[j, counts[j]] = v
                counts[j] += 1
        total *= counts[j]
    if total == 0:
        return n
    if n + total > Q_out.shape[0]:
        return FULL
    for _ in range(total):
        for j in range(6):
            Q_out[n, j] = options[j, digits[j]]
        n += 1
        j = 5
        while j >= 0:          # the last joint turns fastest
            digits[j] += 1
            if digits[j] < counts[j]:
                break
            digits[j] = 0
            j -= 1
    return n


@_kernel
def _order_by_distance(Q, start, stop, ref, wrapped):
    """Sort rows start..stop-1 of Q by their largest joint distance from ``ref`` (stable)."""
    m = stop - start
    if m < 2:
        return
    buf = np.empty(m + 6)                         # one allocation: the distances and a row
    dist, row = buf[:m], buf[m:]
    for i in range(m):
        d = 0.0
        for j in range(6):
            x = Q[start + i, j] - ref[j]
            d = max(d, abs(_wrap(x) if wrapped else x))
        dist[i] = d
    for i in range(1, m):
        key = dist[i]
        for j in range(6):
            row[j] = Q[start + i, j]
        k = i - 1
        while k >= 0 and dist[k] > key:
            dist[k + 1] = dist[k]
            for j in range(6):
                Q[start + k + 1, j] = Q[start + k, j]
            k -= 1
        dist[k + 1] = key
        for j in range(6):
            Q[start + k + 1, j] = row[j]


@_kernel
def _ik_all_one(params, F, T, ref, within_limits, Q_out, n, work, branch, pe, oe,
                merge_tol, merge_radius, merge_noise):
    """``RobotModel.ik_all`` of one pose, appended to Q_out at n: new count, HANDOFF or FULL."""
    k = verified_solutions(params, F, T, work, branch, pe, oe, merge_tol, merge_radius,
                           merge_noise)
    if k < 0:
        return k
    start = n
    for i in range(k):
        if within_limits:
            n = _windings(params, work[i], Q_out, n)
            if n < 0:
                return n
        else:
            if n == Q_out.shape[0]:
                return FULL
            for j in range(6):
                Q_out[n, j] = work[i, j]
            n += 1
    _order_by_distance(Q_out, start, n, ref, not within_limits)
    return n


@_kernel
def ik_all_batch(params, Fs, Ts, start, ref, within_limits, Q_out, index, n, counts,
                 merge_tol, merge_radius, merge_noise):
    """
    ``RobotModel.ik_all`` of poses start.. of Ts (N, 4, 4), appended to Q_out (M, 6) from row n.

    ``ik_all`` and ``ik_all_many`` both call it (the first with a batch of one): one entry
    point less for a process to load. ``index`` (M,) receives each row's pose index and
    ``counts`` (N,) each pose's row count: 0 for a pose that is not rigid, HANDOFF for one the
    caller must solve itself.

    :return: (next pose, rows): the next pose is N when done, else the pose that did not fit.
    """
    work = np.empty((_CAP_RAW, 6))
    branch = np.empty((_CAP_RAW, 2))
    pe, oe = np.empty(_CAP_RAW), np.empty(_CAP_RAW)
    for i in range(start, Ts.shape[0]):
        if not is_rigid(Ts[i]):
            counts[i] = 0
            continue
        m = _ik_all_one(params, Fs[i], Ts[i], ref, within_limits, Q_out, n, work, branch, pe,
                        oe, merge_tol, merge_radius, merge_noise)
        if m == FULL:
            return i, n
        if m == HANDOFF:
            counts[i] = HANDOFF
            continue
        for r in range(n, m):
            index[r] = i
        counts[i] = m - n
        n = m
    return Ts.shape[0], n


@_kernel
def windings_within_limits(params, Q, Q_out):
    """
    Every 2 pi representative within the limits of each row of Q (``RobotModel``'s order).

    :return: the number of rows written to Q_out, or FULL.
    """
    n = 0
    for i in range(Q.shape[0]):
        n = _windings(params, Q[i], Q_out, n)
        if n < 0:
            return n
    return n


@_kernel
def nearest(params, F, T, ref, extra, has_extra, q_out, info, merge_tol, merge_radius,
            merge_noise):
    """
    Find the solution nearest ``ref``: the enumeration part of cold ``RobotModel.ik``.

    Every verified solution, plus ``extra`` (6,) when ``has_extra`` (a verified warm answer
    competing with them), in every winding within the limits; the nearest to ``ref`` by its
    largest joint move (the first such row, as numpy's argmin).

    :param q_out: ndarray (6,), filled with the nearest (rad) when one is within limits.
    :param info: ndarray (7,), filled with (rows within limits, position error (m),
        orientation error (rad) of q_out, solutions enumerated, and q_out's shoulder and
        elbow signs and the sign of its sin(theta5), as ``RobotModel.branch_of``).
    :return: the number of solutions with ``extra`` (before windings), or HANDOFF.
    """
    Q = np.empty((_CAP_RAW + 1, 6))
    branch = np.empty((_CAP_RAW, 2))
    pe, oe = np.empty(_CAP_RAW), np.empty(_CAP_RAW)
    k = verified_solutions(params, F, T, Q, branch, pe, oe, merge_tol, merge_radius,
                           merge_noise)
    if k < 0:
        return k
    rows = k
    if has_extra:
        for j in range(6):
            Q[k, j] = extra[j]
        rows += 1
    Qw = np.empty((8 * rows + 8, 6))
    m = windings_within_limits(params, Q[:rows], Qw)
    while m == FULL:
        Qw = np.empty((4 * Qw.shape[0], 6))
        m = windings_within_limits(params, Q[:rows], Qw)
    info[0], info[3] = m, k
    if m == 0:
        return rows
    best, best_d = 0, math.inf
    for i in range(m):
        d = 0.0
        for j in range(6):
            d = max(d, abs(Qw[i, j] - ref[j]))
        if d < best_d:
            best, best_d = i, d
    for j in range(6):
        q_out[j] = Qw[best, j]
    info[1], info[2] = fk_residual(params, q_out, T)
    info[4], info[5] = arm_branch(params, params[_I_SIGN + 1] * q_out[1] + params[_I_SHIFT + 1],
                                  params[_I_SIGN + 2] * q_out[2] + params[_I_SHIFT + 2])
    info[6] = 1.0 if math.sin(params[_I_SIGN + 4] * q_out[4] + params[_I_SHIFT + 4]) >= 0.0 \
        else -1.0
    return rows
