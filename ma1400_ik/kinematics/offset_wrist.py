"""
The default ('robust') IK for a 6R arm with an offset wrist (a5 != 0), in DH angles.

Geometry family (the MA1400's): alpha = (-90, 0, -90, 90, -90, 0) deg, a4 = d2 = d3 = d5 =
a6 = 0. Everything here works on the flange pose ``T_base_flange`` whose columns are
``u, v, w, p`` (x, y, z axes and origin of frame 6), and returns DH angles ``theta`` (rad).

The one-variable formulation
----------------------------
For a trial ``t6`` the wrist centre C (origin of frame 4) fixes theta1..3 up to four arm
branches, and the pose is reached exactly iff the branch function ``f_b(t6) = z3 . (x5 x w)``
vanishes; ``branch`` holds f_b in all its forms. theta4 and theta5 then follow from z4 and x5
seen in frame 3, and theta6 = t6.

This module is the numpy/Python enumeration: the reference the compiled one
(``enumeration``) is tested against, and the path for the poses that one hands off.

Every solution at once
----------------------
Clearing the denominators of f_b (``r |P|^2``, see ``_branch_terms``) and multiplying over the
four branches removes every square root: ``g(t6) = prod_b F_b(t6)`` is a trigonometric
polynomial of degree 10 in t6. Sampling g at 32 points and an FFT give its coefficients
exactly (to rounding); the real roots of g are the unit-circle roots of a degree-20
polynomial in ``z = exp(i t6)``. Each is assigned to the branch whose f_b vanishes, polished
by safeguarded Newton steps on f_b and returned. Close pairs of roots are isolated by
rigorous interval tests on g.

Where that formulation is singular
----------------------------------
- C on or near axis 1: theta1 = atan2(C_y, C_x) turns by pi within the pass (instantly on the
  axis), so the two shoulders swap there. Where C passes within ``_AXIS_NEAR`` of the axis
  the search runs over theta1 instead (``_scan_axis``): the arm plane is fixed, theta6
  follows in closed form from C lying in it, and the coplanarity condition fixes theta1.
- The elbow at full stretch or fold (|K| = 1): f_b has a square-root corner and the elbows
  meet. Roots there, and roots of g that polish beyond the reach, are searched with the
  signed elbow angle as the variable (``_scan_reach_boundary``).
- Fold points (f_b tangent to zero): a dip of |f_b| without a sign change is refined to its
  extremum (``_refine_dip``): two roots past zero, one double root touching it, none else.
- A continuum (flange axis on axis 1): ``CONTINUUM_SAMPLES`` members per branch, evenly
  spaced in theta6.
The caller verifies every row by FK and merges rows that are one (double) root.
"""

import math

import numpy as np

from .branch import (_abs_branch_values, _as_floats, _branch_scalar_phi, _branch_terms,
                     _F_TOL, _NEWTON_H, _reach_cos, branch_eval, branch_product,
                     branch_scalar, BRANCHES, pose_vectors)


_N_SAMPLES = 32          # FFT length; g has degree 10, so 11..21 hold only rounding noise
_POLY_DEGREE = 10
_CIRCLE_TOL = 1e-2       # |log|z|| below this makes a root a candidate (verification decides)
_SELECT_TOL = 5e-2       # |f_b| below this at a candidate: polish that branch
_POLISH_ABOVE = 1e-12    # candidates with a larger |f_b| are polished
_SHOULDERS = np.array([b[0] for b in BRANCHES], dtype=float)[:, None]
_ELBOWS = np.array([b[1] for b in BRANCHES], dtype=float)[:, None]
_GRID = 512              # grid for isolating the real roots of g
_SAMPLE_T6 = 2.0 * np.pi * np.arange(_N_SAMPLES) / _N_SAMPLES
_K = np.arange(_POLY_DEGREE + 1, dtype=float)
_K2 = _K * _K
_GRID_T = 2.0 * np.pi * np.arange(_GRID + 1) / _GRID
_GRID_COS = np.cos(np.multiply.outer(_GRID_T[:-1], _K))
_GRID_SIN = np.sin(np.multiply.outer(_GRID_T[:-1], _K))
_SUBDIVIDE = 16
_LEVELS = 5              # subdivision levels before an interval counts as undecided
# cos and sin of k * j * w_L for the subdivision points j = 0..16 of level L (widths
# w_L = 2 pi / 512 / 16^(L + 1)): g at lo + j w_L then costs two small matrix products.
_SUB_WIDTHS = 2.0 * np.pi / _GRID / _SUBDIVIDE ** np.arange(1, _LEVELS)
_SUB_ANGLES = [np.multiply.outer(np.arange(_SUBDIVIDE + 1) * w, _K) for w in _SUB_WIDTHS]
_SUB_COS = [np.cos(a).T for a in _SUB_ANGLES]
_SUB_SIN = [np.sin(a).T for a in _SUB_ANGLES]
#: Members returned per branch for a continuum of solutions (see _scan_interval).
CONTINUUM_SAMPLES = 24
#: theta6 of the members of a continuum: evenly spaced, 2 pi / 24 apart (those in reach).
_CONTINUUM_T6 = 2.0 * np.pi * np.arange(CONTINUUM_SAMPLES) / CONTINUUM_SAMPLES - np.pi
_MAX_UNDECIDED = 48      # more undecided intervals than this go to the branch scan
_SCAN_STEP = 1e-4        # grid step of the branch scan (rad)
_SUB_STEPS = np.arange(_SUBDIVIDE + 1, dtype=float)
# Half-width (rad) of the window scanned around a root that would not polish: a near-double
# root of g (two elbows meeting near the reach) is only resolved to ~sqrt(noise), up to a
# few 1e-4 rad.
_UNRESOLVED_HALF = 1e-3
# 1 - |K| below this (elbow within ~1.4e-3 rad of full stretch or fold): a polished root is
# also scanned around, for the other elbow's root next to it.
_NEAR_REACH = 1e-6
# |K| - 1 below this at a root of g (a shoulder just out of reach): the root is scanned for
# that shoulder's two elbows meeting beyond the boundary.
_BEYOND_REACH = 1e-4
# The axis search (C on or near axis 1): passes of C closer than _AXIS_NEAR (m) to the axis
# are searched over theta1; theta6-search roots closer than _AXIS_HANDOFF are left to it.
_AXIS_NEAR = 3e-3
_AXIS_HANDOFF = 1e-3
_AXIS_SKIP = 3e-3        # m: flat stretches of g this close to the axis are not scanned
_AXIS_MARGIN = 0.1       # rad of theta6 searched over theta1 beyond each side of a pass
_AXIS_T6 = 2.0 * np.pi * np.arange(1024) / 1024 - np.pi
_AXIS_COS, _AXIS_SIN = np.cos(_AXIS_T6), np.sin(_AXIS_T6)
_AXIS_THETA1 = np.linspace(-np.pi, np.pi, 1441)
_AXIS_DIP = 1e-2         # a local minimum of |f| below this on the theta1 grid is resampled
_AXIS_FINE = np.linspace(-1.0, 1.0, 129) * (_AXIS_THETA1[1] - _AXIS_THETA1[0])
_AXIS_ITERATIONS = 60
#: An axis-search bracket closed to rounding is a root where f still reaches this (|f|) but
#: changes sign across the bracket's last width (see ``_axis_close``).
_AXIS_ROUNDED = 1e-6
#: ... sampled at this many points on each side of the closed point, over the width (times
#: max(1, |theta1|)) at which the Illinois method stops.
_AXIS_ROUNDING_STEPS = 8
_AXIS_ROUNDING_WIDTH = 4e-16
#: A local maximum of |ratio| on the theta1 grid within this of 1 is searched for a whole
#: tangency gap inside the cells beside it (``_axis_gap_cells``).
_AXIS_GAP_NEAR = 0.1
# Golden-section steps looking for a tangency gap inside a grid cell whose far end is
# undefined for another reason (out of reach): _axis_gap.
_AXIS_GAP_ITERATIONS = 48
#: Safeguarded Newton steps closing the roots of g in their brackets: this many ...
_G_NEWTON = 4
#: ... and up to this many for a root whose last step still moved it by more than
#: ``_G_NEWTON_SETTLED`` (rad): near a corner at the reach boundary, where the safeguard
#: halves the bracket, four can leave a root of g 1e-3 rad short, and a root that will not
#: polish is scanned only ``_UNRESOLVED_HALF`` around it.
_G_NEWTON_MAX = 16
_G_NEWTON_SETTLED = 1e-5
#: The slope of K at a reach boundary is read this far inside it (rad) ...
_PROBE = 1e-6
#: ... or, where |K| has dropped by less than this there (K all but tangent to 1: C near
#: axis 1 at full stretch, where theta1 barely moves the arm), ten times as far, up to the
#: grid point known inside (``_boundary_slope``).
_PROBE_DROP = 1e-10
_PSI_NEWTON = 4          # chord-Newton steps placing theta6 at an exact elbow angle
_PSI_POINTS = 101        # grid of the signed elbow angle across a reach boundary
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_TOUCH = 1e-14           # |f_b| at the extremum of a dip below which it is a double root
_DIP_DEPTH = 1e-6        # a local minimum of |f_b| on a scan grid below this is refined
_AXIS_ROOTS = np.array([[1.0], [1.0], [-1.0], [-1.0]])
_AXIS_ELBOWS = np.array([[1.0], [-1.0], [1.0], [-1.0]])


def _candidate_t6(geom, pose):
    """
    Real roots of the branch product g in [0, 2 pi), or None when g is degenerate.

    :return: (t6, flat): roots, shape (n,), and intervals, shape (m, 2), where g is below its
        rounding noise and the branches must be scanned one by one.

    g is a trigonometric polynomial of degree 10 (checked on every call: its spectrum beyond
    degree 10 must be rounding noise), so ``M2 = sum k^2 (|a_k| + |b_k|)`` bounds |g''|
    everywhere. That gives two rigorous interval tests, applied on a 512-point grid and then
    to 16-fold subdivisions of whatever is still undecided:

    - no sign change and both end values above ``w^2 / 8 M2``: no root (g stays within that
      distance of its chord);
    - a sign change and ``|g'(mid)| > w / 2 M2``: g is monotone, so exactly one root.

    Close pairs of roots, clusters where several branches vanish together and tangencies are
    therefore found, not stepped over. Unique brackets are closed by safeguarded Newton.
    """
    spectrum = np.fft.rfft(branch_product(geom, pose, _SAMPLE_T6)) * (2.0 / _N_SAMPLES)
    d = _POLY_DEGREE
    scale = float(np.max(np.abs(spectrum)))
    if scale == 0.0 or float(np.max(np.abs(spectrum[d + 1:]))) > 1e-8 * scale:
        return None, None
    # g(t) = sum_k a_k cos(k t) + b_k sin(k t), k = 0..10.
    a_k = spectrum[:d + 1].real.copy()
    a_k[0] *= 0.5
    b_k = -spectrum[:d + 1].imag
    m2 = float(_K2 @ (np.abs(a_k) + np.abs(b_k)))
    # Rounding noise of g's values, measured on this pose: the spectrum beyond degree 10 is
    # pure rounding, so its size (with a wide margin) bounds the error of every value of g.
    total = float(np.sum(np.abs(a_k)) + np.sum(np.abs(b_k)))
    # The floor covers the evaluation's own rounding, about 2 (d + 1) eps sum |c_k|.
    noise = 20.0 * float(np.sum(np.abs(spectrum[d + 1:]))) + 5e-15 * total
    gw = _GRID_COS @ a_k + _GRID_SIN @ b_k
    gw = np.append(gw, gw[0])
    lo, hi, glo, ghi = _GRID_T[:-1], _GRID_T[1:], gw[:-1], gw[1:]
    width = 2.0 * np.pi / _GRID
    brackets = []
    flats = []
    for level in range(_LEVELS):
        change = glo * ghi <= 0.0
        maybe_root = change | (np.minimum(np.abs(glo), np.abs(ghi)) <= width * width / 8.0 * m2
                               + noise)
        # Where g is below its rounding noise at both ends its sign says nothing: hand the
        # interval to the branch-level scan instead of subdividing noise.
        flat = maybe_root & (np.abs(glo) <= noise) & (np.abs(ghi) <= noise)
        if np.any(flat):
            flats.append(np.stack([lo[flat], hi[flat]], axis=-1))
        idx = np.flatnonzero(maybe_root & ~flat)
        if level >= 2 and idx.size > _MAX_UNDECIDED:
            # A crowd of undecided intervals (a high-order zero of g, where several branches
            # vanish together): cheaper to scan the branches there than to keep subdividing.
            flats.append(np.stack([lo[idx], hi[idx]], axis=-1))
            break
        lo, hi, glo, ghi, change = lo[idx], hi[idx], glo[idx], ghi[idx], change[idx]
        if lo.size == 0:
            break
        if np.any(change):
            mid = 0.5 * (lo + hi)
            g1 = _trig_eval(a_k, b_k, mid, derivatives=1)[1]
            unique = change & (np.abs(g1) > 0.5 * width * m2)
        else:
            unique = change
        brackets.append((lo[unique], hi[unique], glo[unique], ghi[unique]))
        rest = ~unique
        lo, hi, glo, ghi, change = lo[rest], hi[rest], glo[rest], ghi[rest], change[rest]
        if lo.size == 0:
            break
        if level == _LEVELS - 1:
            brackets.append((lo[change], hi[change], glo[change], ghi[change]))
            flats.append(np.stack([lo[~change], hi[~change]], axis=-1))
            break
        width /= _SUBDIVIDE
        pts = lo[:, None] + width * _SUB_STEPS[None, :]
        # g(lo + y) = sum_k (a_k cos k lo + b_k sin k lo) cos k y
        #                 + (b_k cos k lo - a_k sin k lo) sin k y.
        angle = np.multiply.outer(lo, _K)
        cl, sl = np.cos(angle), np.sin(angle)
        vals = (cl * a_k + sl * b_k) @ _SUB_COS[level] + (cl * b_k - sl * a_k) @ _SUB_SIN[level]
        vals[:, 0], vals[:, -1] = glo, ghi
        lo, hi = pts[:, :-1].ravel(), pts[:, 1:].ravel()
        glo, ghi = vals[:, :-1].ravel(), vals[:, 1:].ravel()
    flat = _merge_intervals(np.concatenate(flats)) if flats else np.zeros((0, 2))
    if not brackets:
        return np.zeros(0), flat
    lo = np.concatenate([br[0] for br in brackets])
    hi = np.concatenate([br[1] for br in brackets])
    glo = np.concatenate([br[2] for br in brackets])
    ghi = np.concatenate([br[3] for br in brackets])
    # Safeguarded Newton inside each bracket [lo, hi] with g(lo) g(hi) <= 0.
    denom = np.where(ghi != glo, ghi - glo, 1.0)
    x = lo - glo * (hi - lo) / denom
    # All brackets take _G_NEWTON steps together; past those, only the roots whose last step
    # still moved them by more than _G_NEWTON_SETTLED go on (each stops on its own).
    live = np.ones(x.shape, dtype=bool)
    for step in range(_G_NEWTON_MAX):
        gx, g1 = _trig_eval(a_k, b_k, x, derivatives=1)
        if step < _G_NEWTON:
            if np.all(np.abs(gx) <= noise):
                break
        else:
            live &= ~(np.abs(gx) <= noise)
            if not live.any():
                break
        same = gx * glo > 0.0
        new_lo, new_glo = np.where(same, x, lo), np.where(same, gx, glo)
        new_hi, new_ghi = np.where(same, hi, x), np.where(same, ghi, gx)
        nx = x - gx / np.where(g1 != 0.0, g1, 1e-300)
        nx = np.where((nx > new_lo) & (nx < new_hi), nx, 0.5 * (new_lo + new_hi))
        lo, glo = np.where(live, new_lo, lo), np.where(live, new_glo, glo)
        hi, ghi = np.where(live, new_hi, hi), np.where(live, new_ghi, ghi)
        moved = np.abs(nx - x)
        x = np.where(live, nx, x)
        if step >= _G_NEWTON - 1:
            live &= moved > _G_NEWTON_SETTLED
            if not live.any():
                break
    return x, flat


def _merge_intervals(iv, gap=1e-3):
    """Merge (n, 2) intervals that overlap or lie within ``gap`` of each other."""
    iv = iv[np.argsort(iv[:, 0])]
    reach = np.maximum.accumulate(iv[:, 1])
    starts = np.concatenate([[True], iv[1:, 0] > reach[:-1] + gap])
    group = np.cumsum(starts) - 1
    lo = iv[starts, 0]
    hi = np.zeros(lo.size)
    np.maximum.at(hi, group, iv[:, 1])
    return np.stack([lo, hi], axis=-1)


def _scan_interval(geom, pose, a, b, n=256):
    """
    Branch-level solutions in [a, b], for stretches where g is too small to resolve.

    :return: (theta, branch): shapes (k, 6) and (k, 2), unverified.
    """
    t = np.linspace(a, b, n)
    f, theta_grid, ok = branch_eval(geom, pose, t[None, :], _SHOULDERS, _ELBOWS)
    thetas, branches = [], []
    # A branch with f_b = 0 all along is a continuum of solutions (the pose is symmetric
    # about axis 1): return evenly spaced members instead of bisecting every grid cell.
    # A branch that is tiny over a short window is not a continuum (a flat near-double
    # root is): f_b is analytic, so it must vanish all around the circle as well.
    flat_rows = np.all(np.abs(f) < 1e-12, axis=1)
    for row in np.flatnonzero(flat_rows):
        s, e = _SHOULDERS[row, 0], _ELBOWS[row, 0]
        fc, th_c, ok_c = branch_eval(geom, pose, _CONTINUUM_T6, s, e)
        if not (np.count_nonzero(ok_c) >= 4 and np.all(np.abs(fc[ok_c]) < 1e-12)):
            flat_rows[row] = False
            continue
        thetas.extend(th_c[ok_c])
        branches.extend([[s, e]] * int(np.count_nonzero(ok_c)))
    f = np.where(flat_rows[:, None], 1.0, f)
    # Outside the reach f_b is continued with the elbow root clipped to 0; roots there are
    # dropped later by the reachability check.
    fl, fr = f[:, :-1], f[:, 1:]
    afm = np.abs(f[:, 1:-1])
    # Sign changes, and local minima of |f| that nearly touch zero (tangencies).
    # Sign changes with an end out of reach are the reach boundary's (searched below).
    bi, ti = np.nonzero((fl * fr <= 0.0) & ok[:, :-1] & ok[:, 1:])
    mi, mt = np.nonzero((afm <= np.abs(f[:, :-2])) & (afm <= np.abs(f[:, 2:]))
                        & (afm < _DIP_DEPTH))
    ts, ss, es = _bisect_all(geom, pose, t[ti], t[ti + 1], fl[bi, ti],
                             _SHOULDERS[bi, 0], _ELBOWS[bi, 0])
    P = _as_floats(pose) if mi.size else None
    for bb, tt in zip(mi, mt + 1):
        s, e = _SHOULDERS[bb, 0], _ELBOWS[bb, 0]
        for root in _refine_dip(geom, P, float(t[tt - 1]), float(t[tt + 1]), s, e):
            ts = np.append(ts, root)
            ss = np.append(ss, s)
            es = np.append(es, e)
    if ts.size:
        fs, th, okr = branch_eval(geom, pose, ts, ss, es)
        keep = okr & (np.abs(fs) < 1e-9)
        thetas.extend(th[keep])
        branches.extend(np.stack([ss, es], axis=-1)[keep])
    # Reach boundaries: f_b has a square-root corner there, and its roots crowd within h^2
    # of it; search them with the elbow angle as the variable.
    for row in (0, 2):
        for i in np.flatnonzero(ok[row, :-1] != ok[row, 1:]):
            found = _scan_reach_boundary(geom, pose, t[i], t[i + 1], bool(ok[row, i]),
                                         _SHOULDERS[row, 0], t[1] - t[0])
            for theta, e in found:
                thetas.append(theta)
                branches.append([_SHOULDERS[row, 0], e])
    return np.array(thetas).reshape(-1, 6), np.array(branches).reshape(-1, 2)


def _refine_dip(geom, P, lo, hi, s, e):
    """
    Find the roots of f_b in [lo, hi] around a local minimum of |f_b| (no sign change).

    :return: list of t6 (rad), from :func:`_dip_roots`.
    """
    return _dip_roots(lambda x: branch_scalar(geom, P, x, s, e), lo, hi)


def _dip_roots(fb, lo, hi):
    """
    Find the roots of fb in [lo, hi] around a local minimum of |fb| without a sign change.

    The extremum of fb is found by golden-section search: past zero, the two crossings are
    bisected (a close pair near a fold); touching zero to rounding (``_TOUCH``), it is one
    double root; otherwise there is none (a near-miss is not a solution, however small).

    :return: list of the roots.
    """
    sign = 1.0 if fb(0.5 * (lo + hi)) >= 0.0 else -1.0
    a, b = lo, hi
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = sign * fb(c), sign * fb(d)
    while b - a > 1e-15 * max(1.0, abs(a)):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = sign * fb(c)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = sign * fb(d)
    xm = 0.5 * (a + b)
    fm = fb(xm)
    if sign * fm < 0.0:
        return [_bisect_scalar(fb, lo, xm), _bisect_scalar(fb, xm, hi)]
    if abs(fm) <= _TOUCH:
        return [xm]
    return []


def _grid_dips(values):
    """
    Find the local minima of a grid's |f| below ``_DIP_DEPTH`` without a sign change.

    :param values: ndarray (n,), f on the grid (NaN: undefined). :return: ndarray of i in
        [1, n - 2]; the dip lies within grid points i - 1 and i + 1.
    """
    f = np.asarray(values)
    left, mid, right = f[:-2], f[1:-1], f[2:]
    with np.errstate(invalid='ignore'):
        dip = ((np.abs(mid) <= np.abs(left)) & (np.abs(mid) <= np.abs(right))
               & (np.abs(mid) < _DIP_DEPTH) & (left * mid > 0.0) & (right * mid > 0.0))
    return np.flatnonzero(dip) + 1


def _bisect_scalar(fb, lo, hi):
    """Find a root of fb in [lo, hi] (fb(lo) fb(hi) <= 0) by bisection to rounding."""
    flo = fb(lo)
    while hi - lo > 4e-16 * max(1.0, abs(lo)):
        mid = 0.5 * (lo + hi)
        fm = fb(mid)
        if fm == 0.0:
            return mid
        if fm * flo > 0.0:
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _bisect_all(geom, pose, lo, hi, flo, shoulder, elbow, iterations=80):
    """
    Close many brackets [lo, hi] of f_b at once (f_b(lo) = flo) by the Illinois method.

    Regula falsi that halves a stale end's value, so it never stalls; bisection where the
    secant point leaves the bracket.

    :return: (t, shoulder, elbow).
    """
    if lo.size == 0:
        return lo, shoulder, elbow
    fhi = branch_eval(geom, pose, hi, shoulder, elbow, angles=False)
    x = _illinois(lambda t: branch_eval(geom, pose, t, shoulder, elbow, angles=False),
                  lo, hi, flo, fhi, iterations)
    return x, shoulder, elbow


def _illinois(evaluate, lo, hi, flo, fhi, iterations):
    """
    Close many brackets [lo, hi] of one function at once by the Illinois method.

    :param evaluate: callable(ndarray t) -> ndarray of the function's values. Where one is
        not finite (undefined) it counts as 0 for the bracket, and never as a root.
    :param flo, fhi: its values at ``lo`` and ``hi`` (opposite signs).
    :return: ndarray, the last points tried (the roots to ``_F_TOL`` or to rounding).
    """
    side = np.zeros(lo.shape)
    x = 0.5 * (lo + hi)
    for _ in range(iterations):
        denom = fhi - flo
        x = np.where(denom != 0.0, (lo * fhi - hi * flo) / np.where(denom != 0.0, denom, 1.0),
                     0.5 * (lo + hi))
        x = np.where((x > lo) & (x < hi), x, 0.5 * (lo + hi))
        fx = evaluate(x)
        defined = np.isfinite(fx)
        fx = np.where(defined, fx, 0.0)
        same = fx * flo > 0.0
        lo, flo = np.where(same, x, lo), np.where(same, fx, flo)
        hi, fhi = np.where(same, hi, x), np.where(same, fhi, fx)
        fhi = np.where(same & (side > 0), 0.5 * fhi, fhi)
        flo = np.where(~same & (side < 0), 0.5 * flo, flo)
        side = np.where(same, 1.0, -1.0)
        if np.all((defined & (np.abs(fx) <= _F_TOL))
                  | (hi - lo <= 4e-16 * np.maximum(1.0, np.abs(lo)))):
            break
    return x


def _boundary_slope(reach_k, t_b, direction, room):
    """
    Return kappa = |dK/dt| at the reach boundary ``t_b``, read ``direction`` into the reach.

    ``reach_k(t)`` is K at t (None where undefined). Read from the drop of |K| at ``_PROBE``
    inside, the probe growing tenfold while that drop is below ``_PROBE_DROP`` and the probe
    stays within ``room`` (rad) of t_b. :return: kappa (0 or NaN: no slope read).
    """
    probe = _PROBE
    while True:
        k = reach_k(t_b + direction * probe)
        if k is None or not math.isfinite(k):
            return math.nan
        drop = 1.0 - min(abs(k), 1.0)
        if drop >= _PROBE_DROP or 10.0 * probe > room:
            return drop / probe
        probe *= 10.0


def _scan_reach_boundary(geom, pose, t_lo, t_hi, inside_low, shoulder, h, n=_PSI_POINTS):
    """
    Solutions of one shoulder near the reach boundary inside [t_lo, t_hi].

    Parametrised by the signed elbow angle psi (elbow up for psi > 0): t6 = t_b + dir
    psi^2 / (2 kappa) to first order, with t_b the boundary and kappa = |dK/dt6| there, then
    corrected so that K(t6) = cos(psi) exactly (the configuration must be consistent to
    rounding, not to the quadratic model). Both elbows form one smooth function of psi, and
    psi is resolved far below what acos(K(t6)) allows.

    :return: list of (theta (6,), elbow sign).
    """
    P = _as_floats(pose)

    def reach_k(x):
        K = _reach_cos(geom, P, x, shoulder)
        return abs(K) <= 1.0 + 1e-12, min(max(K, -1.0), 1.0)

    inside, outside = (t_lo, t_hi) if inside_low else (t_hi, t_lo)
    for _ in range(60):
        mid = 0.5 * (inside + outside)
        if reach_k(mid)[0]:
            inside = mid
        else:
            outside = mid
    t_b = inside
    direction = -1.0 if inside_low else 1.0          # from t_b into the reach
    kappa = _boundary_slope(lambda x: reach_k(x)[1], t_b, direction,
                            abs((t_lo if inside_low else t_hi) - t_b))
    if not kappa > 0.0:
        return []
    # K = +1 is full stretch (phi = 0); K = -1 is the folded elbow (phi = pi).
    folded = reach_k(t_b)[1] < 0.0
    psi_max = math.sqrt(2.0 * kappa * 4.0 * h)
    sv = np.linspace(-psi_max, psi_max, n)

    # theta6 where the elbow angle is exactly psi: K(t6) = level cos(psi), from the
    # quadratic guess by chord-Newton steps with the boundary's slope dK/dt6.
    level = -1.0 if folded else 1.0
    slope = -level * direction * kappa

    def t6_of(psi):
        tv = t_b + direction * psi * psi / (2.0 * kappa)
        target = level * np.cos(psi)
        for _ in range(_PSI_NEWTON):
            tv = tv - (_branch_terms(geom, pose, tv, shoulder, 1.0)[3] - target) / slope
        return tv

    def t6_scalar(psi):
        tv = t_b + direction * psi * psi / (2.0 * kappa)
        target = level * math.cos(psi)
        for _ in range(_PSI_NEWTON):
            tv -= (_reach_cos(geom, P, tv, shoulder) - target) / slope
        return tv

    def F(psi, angles=False):
        psi = np.asarray(psi, dtype=float)
        phi = np.pi - psi if folded else psi
        return branch_eval(geom, pose, t6_of(psi), shoulder, 1.0, angles=angles, phi=phi)

    def F_scalar(psi):
        return _branch_scalar_phi(geom, P, t6_scalar(psi), shoulder,
                                  math.pi - psi if folded else psi)

    Fv = F(sv)
    roots = [_bisect_scalar(F_scalar, float(sv[i]), float(sv[i + 1]))
             for i in np.flatnonzero(Fv[:-1] * Fv[1:] <= 0.0)]
    for i in _grid_dips(Fv):
        roots += _dip_roots(F_scalar, float(sv[i - 1]), float(sv[i + 1]))
    found = []
    for psi in roots:
        theta = F(psi, angles=True)[1]
        elbow = 1.0 if math.sin(float(theta[2]) + geom.beta) >= 0.0 else -1.0
        found.append((theta, elbow))
    return found


def axis_windows(geom, pose, near=_AXIS_NEAR):
    """
    Find the theta6 intervals where C (origin of frame 4) passes within ``near`` of axis 1.

    |C(t6) - C(t6')| <= a5 |t6 - t6'|, so a grid value below ``near`` less half a grid
    step of a5 cannot miss a pass below ``_AXIS_HANDOFF``. Each interval is a run of such
    grid points widened by one step, so its ends lie at least ``_AXIS_HANDOFF`` from the axis.

    :return: list of (lo, hi) (rad), lo < hi, possibly outside [-pi, pi).
    """
    u, v, w, c0 = pose
    t = _AXIS_T6
    cx = c0[0] - geom.a5 * (_AXIS_COS * u[0] - _AXIS_SIN * v[0])
    cy = c0[1] - geom.a5 * (_AXIS_COS * u[1] - _AXIS_SIN * v[1])
    near = np.hypot(cx, cy) < near
    if not near.any():
        return []
    step = t[1] - t[0]
    if near.all():
        return [(-np.pi, np.pi)]
    # Runs of True on the circle: start each run after a False.
    first = int(np.argmin(near))            # a False: rotate so the circle starts there
    idx = (np.arange(near.size) + first) % near.size
    runs, start = [], None
    for k, i in enumerate(idx.tolist()):
        if near[i] and start is None:
            start = k
        elif not near[i] and start is not None:
            runs.append((start, k - 1))
            start = None
    if start is not None:
        runs.append((start, near.size - 1))
    return [(t[first] + (a - 1) * step, t[first] + (b + 1) * step) for a, b in runs]


def _axis_ratio(geom, pose, theta1):
    """
    ``D / (a5 hypot(A, B))`` and ``atan2(B, A)`` of the arm-plane condition at theta1.

    |ratio| > 1: the plane misses the circle of C; |ratio| = 1: it touches it, and the two
    closed-form roots meet.
    """
    u, v, w, c0 = pose
    c1, s1 = np.cos(theta1), np.sin(theta1)
    A = c1 * u[1] - s1 * u[0]
    B = c1 * v[1] - s1 * v[0]
    D = c1 * c0[1] - s1 * c0[0]
    R = geom.a5 * np.hypot(A, B)
    ratio = np.where(R > 0.0, D / np.where(R > 0.0, R, 1.0), np.inf)
    return ratio, np.arctan2(B, A)


def _axis_t6(geom, pose, theta1, root, lo, hi):
    """
    theta6 putting C in the arm plane at theta1: ``a5 (A cos t6 - B sin t6) = D``.

    :param root: +-1, which of the two closed-form roots. :return: t6 (NaN outside [lo, hi]
        or where the plane misses the circle of C).
    """
    ratio, phase = _axis_ratio(geom, pose, theta1)
    ratio = np.where(np.abs(ratio) <= 1.0, ratio, np.nan)
    t6 = root * np.arccos(ratio) - phase
    centre = 0.5 * (lo + hi)
    t6 = centre + (np.pi - np.mod(np.pi - (t6 - centre), 2.0 * np.pi))
    return np.where((t6 >= lo) & (t6 <= hi), t6, np.nan)


def _axis_values(geom, pose, theta1, root, elbow, lo, hi):
    """Evaluate f along the axis search (NaN where undefined); also the theta6 it used."""
    t6 = _axis_t6(geom, pose, theta1, root, lo, hi)
    tv = np.where(np.isfinite(t6), t6, lo)
    terms = _branch_terms(geom, pose, tv, 1.0, elbow, theta1=theta1)
    K, P2, c23n, s23n, z4 = terms[3], terms[5], terms[6], terms[7], terms[9]
    c1, s1 = np.cos(theta1), np.sin(theta1)
    f = -(c23n * z4[2] + s23n * (c1 * z4[0] + s1 * z4[1])) / P2
    return np.where(np.isfinite(t6) & (np.abs(K) <= 1.0 + 1e-12), f, np.nan), t6


def _axis_reach_boundary(geom, pose, t_in, t_out, root, lo, hi, h, n=_PSI_POINTS):
    """
    Solutions of one axis-search root near a reach boundary between theta1 t_in and t_out.

    ``_scan_reach_boundary`` with theta1 for theta6: the signed elbow angle psi is the
    variable, theta1 = t_b + dir psi^2 / (2 kappa) corrected so that K(theta1) = cos(psi)
    exactly, and both elbows form one smooth function of psi (at t_in the arm reaches, at
    t_out it does not; theta6 follows from theta1 in closed form, ``_axis_t6``).

    :return: list of (theta (6,), branch (2,)).
    """
    def reach_k(x):
        t6 = _axis_t6(geom, pose, np.array([x]), root, lo, hi)
        if not np.isfinite(t6[0]):
            return None
        return float(_branch_terms(geom, pose, t6, 1.0, 1.0, theta1=np.array([x]))[3][0])

    inside, outside = t_in, t_out
    for _ in range(60):
        mid = 0.5 * (inside + outside)
        k = reach_k(mid)
        if k is None:
            return []
        if abs(k) <= 1.0 + 1e-12:
            inside = mid
        else:
            outside = mid
    t_b = inside
    direction = 1.0 if t_in > t_out else -1.0          # from t_b into the reach
    k_b = reach_k(t_b)
    if k_b is None:
        return []
    kappa = _boundary_slope(reach_k, t_b, direction, abs(t_in - t_b))
    if not kappa > 0.0:
        return []
    folded = k_b < 0.0
    level = -1.0 if folded else 1.0
    slope = -level * direction * kappa
    psi_max = math.sqrt(2.0 * kappa * 4.0 * h)

    def theta1_of(psi):
        x = t_b + direction * psi * psi / (2.0 * kappa)
        target = level * math.cos(psi)
        for _ in range(_PSI_NEWTON):
            k = reach_k(x)
            if k is None:
                return None
            x -= (k - target) / slope
        return x

    def F(psi, angles=False):
        x = theta1_of(psi)
        if x is None:
            return (math.nan, None) if angles else math.nan
        t6 = _axis_t6(geom, pose, np.array([x]), root, lo, hi)
        if not np.isfinite(t6[0]):
            return (math.nan, None) if angles else math.nan
        phi = math.pi - psi if folded else psi
        out = branch_eval(geom, pose, t6, 1.0, 1.0, angles=angles, phi=np.array([phi]),
                          theta1=np.array([x]))
        if not angles:
            return float(out[0])
        r = _branch_terms(geom, pose, t6, 1.0, 1.0, phi=np.array([phi]),
                          theta1=np.array([x]))[2]
        return float(out[0][0]), (out[1][0], 1.0 if r[0] >= 0.0 else -1.0)

    sv = np.linspace(-psi_max, psi_max, n)
    Fv = np.array([F(float(x)) for x in sv])

    def F_finite(x):
        return np.nan_to_num(F(x))

    roots = [_bisect_scalar(F_finite, float(sv[i]), float(sv[i + 1]))
             for i in np.flatnonzero(np.isfinite(Fv[:-1]) & np.isfinite(Fv[1:])
                                     & (Fv[:-1] * Fv[1:] <= 0.0))]
    for i in _grid_dips(Fv):
        roots += _dip_roots(F_finite, float(sv[i - 1]), float(sv[i + 1]))
    found = []
    for psi in roots:
        # A bisection can close on a psi where the search is undefined (F_finite reads NaN as
        # 0): no angles there, and no solution.
        f, angles = F(psi, angles=True)
        if angles is not None and math.isfinite(f) and abs(f) < 1e-9:
            theta, radial = angles
            elbow = 1.0 if math.sin(float(theta[2]) + geom.beta) >= 0.0 else -1.0
            found.append((theta, np.array([radial, elbow])))
    return found


def _axis_gap(geom, pose, inside, outside):
    """
    Find where |ratio| is largest between ``inside`` and ``outside`` (arrays of theta1).

    A row of the axis search can end inside a grid cell at a tangency (|ratio| = 1) whose
    gap closes again before the cell's far end, where the arm is out of reach instead (C
    near axis 1 at full stretch). Golden section on |ratio|, stopping once every entry has
    found a point of the gap. :return: (theta1, ratio there), arrays.
    """
    a, b = np.minimum(inside, outside), np.maximum(inside, outside)
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    hc = np.abs(_axis_ratio(geom, pose, c)[0])
    hd = np.abs(_axis_ratio(geom, pose, d)[0])
    for _ in range(_AXIS_GAP_ITERATIONS):
        if np.all((hc > 1.0) | (hd > 1.0)):
            break
        left = hc > hd
        a, b = np.where(left, a, c), np.where(left, d, b)
        c_new = np.where(left, b - _GOLDEN * (b - a), d)
        d_new = np.where(left, c, a + _GOLDEN * (b - a))
        h_new = np.abs(_axis_ratio(geom, pose, np.where(left, c_new, d_new))[0])
        hc, hd = np.where(left, h_new, hd), np.where(left, hc, h_new)
        c, d = c_new, d_new
    x = np.where(hc > hd, c, d)
    return x, _axis_ratio(geom, pose, x)[0]


def _scan_axis(geom, pose, lo, hi):
    """
    Solutions whose C lies within ``_AXIS_NEAR`` of axis 1, for theta6 in [lo, hi].

    There theta1 = atan2(C_y, C_x) turns fast (by pi within the pass, instantly on the axis),
    so the search runs over theta1 instead: the arm plane is fixed, theta6 follows in closed
    form from C lying in it (two roots), and C's signed radial coordinate picks the
    shoulder. On the axis itself every theta1 places C, and the coplanarity condition alone
    fixes theta1, as it should. Sign changes on a theta1 grid are closed by the Illinois
    method, all at once.

    :return: (theta, branch): shapes (k, 6) and (k, 2), unverified.
    """
    grid = _AXIS_THETA1
    roots, elbows = _AXIS_ROOTS, _AXIS_ELBOWS
    f, _ = _axis_values(geom, pose, grid[None, :], roots, elbows, lo, hi)
    fin = np.isfinite(f)
    row, col = np.nonzero(fin[:, :-1] & fin[:, 1:] & (f[:, :-1] * f[:, 1:] <= 0.0))
    a, b = grid[col], grid[col + 1]
    fa, fb = f[row, col], f[row, col + 1]
    # A local minimum of |f| without a sign change may hide a close pair (near theta5 = pi
    # three roots can crowd within a few grid steps): resample its two cells finely.
    # The grid is periodic (its last column is its first, theta1 = +-pi): the minimum may
    # sit at column 0, whose left neighbour is column G - 2.
    af = np.where(fin, np.abs(f), np.inf)
    left = np.roll(f[:, :-1], 1, axis=1)              # column j's left neighbour, j < G - 1
    al, fin_l = np.roll(af[:, :-1], 1, axis=1), np.roll(fin[:, :-1], 1, axis=1)
    dr, dc = np.nonzero((af[:, :-1] <= al) & (af[:, :-1] <= af[:, 1:])
                        & (af[:, :-1] < _AXIS_DIP)
                        & (~fin_l | (left * f[:, :-1] > 0.0))
                        & (~fin[:, 1:] | (f[:, 1:] * f[:, :-1] > 0.0)))
    if dr.size:
        fine = grid[dc][:, None] + _AXIS_FINE[None, :]
        ff = _axis_values(geom, pose, fine, roots[dr], elbows[dr], lo, hi)[0]
        ffin = np.isfinite(ff)
        k, j = np.nonzero(ffin[:, :-1] & ffin[:, 1:] & (ff[:, :-1] * ff[:, 1:] <= 0.0))
        row = np.concatenate([row, dr[k]])
        a = np.concatenate([a, fine[k, j]])
        b = np.concatenate([b, fine[k, j + 1]])
        fa = np.concatenate([fa, ff[k, j]])
        fb = np.concatenate([fb, ff[k, j + 1]])
    # Where the plane stops cutting the circle the two roots meet (|ratio| = 1): the curve
    # goes on along the other root. Close each such end to the tangency and bracket the
    # stretch between the last grid point and it.
    extra = []
    tr, tc = np.nonzero(fin[:, :-1] != fin[:, 1:])
    if tr.size:
        inside = np.where(fin[tr, tc], grid[tc], grid[tc + 1])
        outside = np.where(fin[tr, tc], grid[tc + 1], grid[tc])
        ratio_out = _axis_ratio(geom, pose, outside)[0]
        gap = ~(np.abs(ratio_out) > 1.0)
        # The far end's plane may cut C's circle with its theta6 outside the window (theta6
        # turns fast near a tangency): bracket the stretch up to the window's end.
        t6_out = _axis_t6(geom, pose, outside, roots[tr, 0], lo, hi)
        cut = np.flatnonzero(gap & ~np.isfinite(t6_out))
        h = float(grid[1] - grid[0])
        if cut.size:
            r_cut = tr[cut]
            edge = _axis_window_edge(geom, pose, inside[cut], outside[cut], roots[r_cut, 0],
                                     lo, hi)
            for i in np.flatnonzero(r_cut % 2 == 0):
                extra += _axis_reach_before(geom, pose, float(inside[cut][i]), float(edge[i]),
                                            roots[r_cut[i], 0], lo, hi, h)
            f_edge = _axis_values(geom, pose, edge, roots[r_cut, 0], elbows[r_cut, 0], lo,
                                  hi)[0]
            f_start = np.where(fin[r_cut, tc[cut]], f[r_cut, tc[cut]], f[r_cut, tc[cut] + 1])
            w = np.isfinite(f_edge) & (f_start * np.nan_to_num(f_edge) <= 0.0)
            if np.any(w):
                start, end = inside[cut][w], edge[w]
                row = np.concatenate([row, r_cut[w]])
                a = np.concatenate([a, np.minimum(start, end)])
                b = np.concatenate([b, np.maximum(start, end)])
                fs, fe = f_start[w], f_edge[w]
                fa = np.concatenate([fa, np.where(start <= end, fs, fe)])
                fb = np.concatenate([fb, np.where(start <= end, fe, fs)])
        if np.any(gap):
            # The far end may be undefined for another reason with a tangency gap between.
            x, ratio_gap = _axis_gap(geom, pose, inside[gap], outside[gap])
            found = np.abs(ratio_gap) > 1.0
            outside[np.flatnonzero(gap)[found]] = x[found]
            ratio_out[np.flatnonzero(gap)[found]] = ratio_gap[found]
        tangent = np.abs(ratio_out) > 1.0
        tr, inside, outside = tr[tangent], inside[tangent], outside[tangent]
        f_in = np.where(fin[tr, tc[tangent]], f[tr, tc[tangent]], f[tr, tc[tangent] + 1])
        inside = _axis_tangency(geom, pose, inside, outside, ratio_out[tangent])
        f_end = _axis_values(geom, pose, inside, roots[tr, 0], elbows[tr, 0], lo, hi)[0]
        # The other root goes on from the tangency, back toward start. Where its theta6
        # leaves the window before start, no column sees that sliver of its row: bracket it
        # from the window's end to the tangency.
        start_col = np.where(fin[tr, tc[tangent]], tc[tangent], tc[tangent] + 1)
        for i in np.flatnonzero(~np.isfinite(f[(tr + 2) % 4, start_col])):
            other, r = (tr[i] + 2) % 4, -roots[tr[i], 0]
            t_in, t_out = inside[i:i + 1], grid[start_col[i]:start_col[i] + 1]
            if (np.isfinite(_axis_t6(geom, pose, t_out, r, lo, hi)[0])
                    or not np.isfinite(_axis_t6(geom, pose, t_in, r, lo, hi)[0])):
                continue
            edge = _axis_window_edge(geom, pose, t_in, t_out, np.array([r]), lo, hi)
            f_t = _axis_values(geom, pose, t_in, r, elbows[other, 0], lo, hi)[0][0]
            f_e = _axis_values(geom, pose, edge, r, elbows[other, 0], lo, hi)[0][0]
            if np.isfinite(f_t) and np.isfinite(f_e) and f_t * f_e <= 0.0:
                row = np.append(row, other)
                a = np.append(a, min(edge[0], t_in[0]))
                b = np.append(b, max(edge[0], t_in[0]))
                fa = np.append(fa, f_e if edge[0] <= t_in[0] else f_t)
                fb = np.append(fb, f_t if edge[0] <= t_in[0] else f_e)
        # The other root goes on from the tangency and may leave the reach before the next
        # grid column (C near axis 1 near full stretch): no column sees it defined, so its
        # reach boundary is searched from here.
        start_all = np.where(fin[tr, tc[tangent]], grid[tc[tangent]], grid[tc[tangent] + 1])
        for i in np.flatnonzero(tr % 2 == 0):
            extra += _axis_reach_before(geom, pose, float(start_all[i]), float(inside[i]),
                                        roots[tr[i], 0], lo, hi, h)
            other = -roots[tr[i], 0]
            k_t = _axis_reach(geom, pose, np.array([inside[i]]), other, lo, hi)[0]
            k_s = _axis_reach(geom, pose, np.array([start_all[i]]), other, lo, hi)[0]
            if abs(k_t) <= 1.0 + 1e-12 and abs(k_s) > 1.0 + 1e-12:
                extra += _axis_reach_boundary(geom, pose, float(inside[i]), float(start_all[i]),
                                              other, lo, hi, h)
        ends = np.isfinite(f_end) & (f_in * np.nan_to_num(f_end) <= 0.0)
        if np.any(ends):
            start = np.where(fin[tr, tc[tangent]], grid[tc[tangent]],
                             grid[tc[tangent] + 1])[ends]
            end = inside[ends]
            row = np.concatenate([row, tr[ends]])
            a = np.concatenate([a, np.minimum(start, end)])
            b = np.concatenate([b, np.maximum(start, end)])
            fs, fe = f_in[ends], f_end[ends]
            fa = np.concatenate([fa, np.where(start <= end, fs, fe)])
            fb = np.concatenate([fb, np.where(start <= end, fe, fs)])
    # Where the arm stops reaching (|K| = 1, full stretch or fold) the two elbows of a root
    # meet: searched over the elbow angle, as the theta6 search does.
    h = float(grid[1] - grid[0])
    for k in range(0, 4, 2):
        K = _axis_reach(geom, pose, grid, roots[k, 0], lo, hi)
        inside = np.abs(K) <= 1.0 + 1e-12
        defined = np.isfinite(K)
        for j in np.flatnonzero(defined[:-1] & defined[1:] & (inside[:-1] != inside[1:])):
            t_in, t_out = (grid[j], grid[j + 1]) if inside[j] else (grid[j + 1], grid[j])
            extra += _axis_reach_boundary(geom, pose, float(t_in), float(t_out),
                                          roots[k, 0], lo, hi, h)
    # A cell that holds a whole tangency gap (C just off axis 1, theta5 near 0 or pi) can
    # hold roots on either side of the gap with no sign change between its columns, where
    # f is steep: each side of the gap is bracketed on its own (_axis_split).
    cells = _axis_gap_cells(geom, pose)
    gr, gc = np.nonzero(f[:, cells] * f[:, cells + 1] > 0.0)            # NaN fails
    gc = cells[gc]
    gap = _axis_split(geom, pose, grid[gc], grid[gc + 1], f[gr, gc], f[gr, gc + 1], gr, lo,
                      hi) if gr.size else None
    if gap is not None and gap[0].size == 0:
        gap = None
    if row.size == 0 and gap is None:
        if not extra:
            return np.zeros((0, 6)), np.zeros((0, 2))
        return np.array([e[0] for e in extra]), np.array([e[1] for e in extra])
    x, t6, elbow, good = _axis_close(geom, pose, a, b, fa, fb, row, lo, hi)
    if not good.all():
        # A bracket that does not close may straddle a tangency gap inside its cell (the
        # plane stops cutting C's circle and cuts it again before the next column: C near
        # axis 1 with theta5 near 0): split it at the gap.
        bad = ~good
        split = _axis_split(geom, pose, a[bad], b[bad], fa[bad], fb[bad], row[bad], lo, hi)
        if split[0].size:
            x2, t62, elbow2, good2 = _axis_close(geom, pose, *split, lo, hi)
            x, t6 = np.concatenate([x, x2]), np.concatenate([t6, t62])
            elbow, good = np.concatenate([elbow, elbow2]), np.concatenate([good, good2])
    if gap is not None:
        x2, t62, elbow2, good2 = _axis_close(geom, pose, *gap, lo, hi)
        x, t6 = np.concatenate([x, x2]), np.concatenate([t6, t62])
        elbow, good = np.concatenate([elbow, elbow2]), np.concatenate([good, good2])
    if not good.any() and not extra:
        return np.zeros((0, 6)), np.zeros((0, 2))
    x, t6, elbow = x[good], t6[good], elbow[good]
    _, theta, _ = branch_eval(geom, pose, t6, 1.0, elbow, theta1=x)
    r = _branch_terms(geom, pose, t6, 1.0, elbow, theta1=x)[2]
    branch = np.stack([np.where(r >= 0.0, 1.0, -1.0), elbow], axis=-1)
    if extra:
        theta = np.concatenate([theta.reshape(-1, 6), [e[0] for e in extra]])
        branch = np.concatenate([branch.reshape(-1, 2), [e[1] for e in extra]])
    return theta, branch


def _axis_close(geom, pose, a, b, fa, fb, row, lo, hi):
    """
    Close brackets [a, b] of axis-search rows ``row`` (arrays) by the Illinois method.

    :return: (theta1, t6, elbow, good): the closed points, their theta6 and elbow signs, and
        which of them are roots (|f| < 1e-9).
    """
    root, elbow = _AXIS_ROOTS[row, 0], _AXIS_ELBOWS[row, 0]

    x = _illinois(lambda t: _axis_values(geom, pose, t, root, elbow, lo, hi)[0], a, b, fa, fb,
                  _AXIS_ITERATIONS)
    f, t6 = _axis_values(geom, pose, x, root, elbow, lo, hi)
    f = np.nan_to_num(f, nan=1.0)
    # Where f is steep to rounding in theta1 (a root next to a tangency near full stretch)
    # the closed point's value is the rounding of f there: a sign change within the
    # bracket's last width is a root all the same (its row is FK-verified).
    step = _AXIS_ROUNDING_WIDTH * np.maximum(1.0, np.abs(x)) / _AXIS_ROUNDING_STEPS
    changes = np.zeros(x.shape, dtype=bool)
    for k in range(1, _AXIS_ROUNDING_STEPS + 1):
        for sign in (-1.0, 1.0):
            fk = _axis_values(geom, pose, x + sign * k * step, root, elbow, lo, hi)[0]
            changes |= fk * f <= 0.0                                   # NaN: no change
    good = (np.abs(f) < 1e-9) | ((np.abs(f) < _AXIS_ROUNDED) & changes)
    return x, t6, elbow, good


def _axis_tangency(geom, pose, inside, outside, ratio_out):
    """
    Close each [inside, outside] (arrays of theta1) to the tangency between them.

    ``inside``'s plane cuts C's circle (|ratio| <= 1) and ``outside``'s misses it (ratio
    ``ratio_out``). Illinois on |ratio| - 1, which is smooth there. :return: the last theta1
    found inside each, within 1e-15 of the tangency in |ratio| or to rounding in theta1.
    """
    h_in = np.abs(_axis_ratio(geom, pose, inside)[0]) - 1.0
    h_out = np.abs(ratio_out) - 1.0
    side = np.zeros(inside.shape)
    for _ in range(_AXIS_ITERATIONS):
        denom = h_out - h_in
        x = np.where(denom != 0.0, (inside * h_out - outside * h_in)
                     / np.where(denom != 0.0, denom, 1.0), 0.5 * (inside + outside))
        between = (x - inside) * (x - outside) < 0.0
        x = np.where(between, x, 0.5 * (inside + outside))
        hx = np.abs(_axis_ratio(geom, pose, x)[0]) - 1.0
        cut = hx <= 0.0
        inside, h_in = np.where(cut, x, inside), np.where(cut, hx, h_in)
        outside, h_out = np.where(cut, outside, x), np.where(cut, h_out, hx)
        h_out = np.where(cut & (side > 0), 0.5 * h_out, h_out)
        h_in = np.where(~cut & (side < 0), 0.5 * h_in, h_in)
        side = np.where(cut, 1.0, -1.0)
        if np.all((h_in >= -1e-15)
                  | (np.abs(outside - inside) <= 4e-16 * np.maximum(1.0, np.abs(inside)))):
            break
    return inside


def _axis_window_edge(geom, pose, inside, outside, root, lo, hi):
    """
    Close each [inside, outside] (arrays of theta1) to where theta6 leaves [lo, hi].

    ``inside``'s closed-form theta6 of root ``root`` (array of +-1) lies in the window,
    ``outside``'s leaves it while its plane still cuts C's circle. Near a tangency theta6
    turns fast with theta1, and it can cross the window's end inside one grid cell.
    Bisection to rounding. :return: the last theta1 found inside each.
    """
    for _ in range(_AXIS_ITERATIONS):
        mid = 0.5 * (inside + outside)
        ok = np.isfinite(_axis_t6(geom, pose, mid, root, lo, hi))
        inside, outside = np.where(ok, mid, inside), np.where(ok, outside, mid)
        if np.all(np.abs(outside - inside) <= 4e-16 * np.maximum(1.0, np.abs(inside))):
            break
    return inside


def _axis_reach_before(geom, pose, start, end, root, lo, hi, h):
    """
    Solutions of root ``root`` at a reach boundary between ``start`` and a row's end.

    The row ends at theta1 ``end`` inside a grid cell (a tangency or the window's end).
    Where the arm reaches at ``start`` but not at ``end`` (C near axis 1 near full
    stretch), it stopped reaching in between, and no grid column sees that boundary.
    :return: list of (theta (6,), branch (2,)).
    """
    k_s = _axis_reach(geom, pose, np.array([start]), root, lo, hi)[0]
    k_e = _axis_reach(geom, pose, np.array([end]), root, lo, hi)[0]
    if abs(k_s) <= 1.0 + 1e-12 and abs(k_e) > 1.0 + 1e-12:        # NaN fails
        return _axis_reach_boundary(geom, pose, start, end, root, lo, hi, h)
    return []


def _axis_gap_cells(geom, pose):
    """
    Return the first columns (int array) of the grid cells that hold a whole tangency gap.

    Both columns of such a cell have planes that cut C's circle, and a plane between misses
    it (C passes just off axis 1): no row is undefined at a column, so neither the ends'
    search nor a bracket need see it. Searched at each local maximum of |ratio| on the grid
    within ``_AXIS_GAP_NEAR`` of 1 (``_axis_gap`` over the two cells beside it).
    """
    grid = _AXIS_THETA1
    G = grid.shape[0]
    r = np.abs(_axis_ratio(geom, pose, grid)[0])
    # The grid is periodic (its last column is its first, theta1 = +-pi): column 0's left
    # neighbour is column G - 2, and a gap found left of -pi lies in the last cell.
    rl = np.roll(r[:-1], 1)
    j = np.flatnonzero((r[:-1] >= 1.0 - _AXIS_GAP_NEAR) & (r[:-1] <= 1.0)
                       & (rl <= r[:-1]) & (r[1:] <= r[:-1]))
    if j.size == 0:
        return j
    start = np.where(j > 0, grid[j - 1], 2.0 * grid[0] - grid[1])
    x, ratio = _axis_gap(geom, pose, start, grid[j + 1])
    found = np.abs(ratio) > 1.0
    return np.where(x < grid[j], (j - 1) % (G - 1), j)[found]


def _axis_split(geom, pose, a, b, fa, fb, row, lo, hi):
    """
    Split brackets of the axis search at a tangency gap inside them (arrays).

    Where |ratio| exceeds 1 somewhere in [a, b] (:func:`_axis_gap`), each end is closed to
    the gap's edge on its side (:func:`_axis_tangency`); each side whose values change sign
    is a bracket of its own. :return: (a, b, fa, fb, row) of those brackets.
    """
    x_gap, ratio_gap = _axis_gap(geom, pose, a, b)
    found = np.abs(ratio_gap) > 1.0
    if not found.any():
        return a[:0], b[:0], fa[:0], fb[:0], row[:0]
    out = [[] for _ in range(5)]
    for start, f_start in ((a, fa), (b, fb)):
        s, fs, r = start[found], f_start[found], row[found]
        edge = _axis_tangency(geom, pose, s, x_gap[found], ratio_gap[found])
        f_edge = _axis_values(geom, pose, edge, _AXIS_ROOTS[r, 0], _AXIS_ELBOWS[r, 0], lo,
                              hi)[0]
        keep = np.isfinite(f_edge) & (fs * np.nan_to_num(f_edge) <= 0.0)
        first = s[keep] <= edge[keep]
        for k, v in enumerate((np.where(first, s[keep], edge[keep]),
                               np.where(first, edge[keep], s[keep]),
                               np.where(first, fs[keep], f_edge[keep]),
                               np.where(first, f_edge[keep], fs[keep]), r[keep])):
            out[k].append(v)
    return tuple(np.concatenate(v) for v in out)


def _axis_reach(geom, pose, theta1, root, lo, hi):
    """Return the elbow cosine K along one axis-search root at theta1 (NaN: t6 undefined)."""
    t6 = _axis_t6(geom, pose, theta1, root, lo, hi)
    tv = np.where(np.isfinite(t6), t6, lo)
    K = _branch_terms(geom, pose, tv, 1.0, 1.0, theta1=theta1)[3]
    return np.where(np.isfinite(t6), K, np.nan)


def _subtract_intervals(windows, holes):
    """Return the parts of the intervals ``windows`` outside every hole (holes mod 2 pi)."""
    shifted = [(lo + k * 2.0 * np.pi, hi + k * 2.0 * np.pi) for lo, hi in holes
               for k in (-1, 0, 1, 2)]
    for lo, hi in shifted:
        out = []
        for a, b in windows:
            if b <= lo or a >= hi:
                out.append((a, b))
                continue
            if a < lo:
                out.append((a, lo))
            if b > hi:
                out.append((hi, b))
        windows = out
    return windows


def _centre_distance(geom, pose, t6):
    """|C_xy| (m), the distance of C from axis 1, at each theta6 of t6 (ndarray)."""
    u, v, w, c0 = pose
    ct, st = np.cos(t6), np.sin(t6)
    return np.hypot(c0[0] - geom.a5 * (ct * u[0] - st * v[0]),
                    c0[1] - geom.a5 * (ct * u[1] - st * v[1]))


def _trig_eval(a_k, b_k, t, derivatives=0):
    """Evaluate g = sum a_k cos kt + b_k sin kt and its first ``derivatives`` derivatives."""
    angle = np.multiply.outer(t, _K)
    cs, sn = np.cos(angle), np.sin(angle)
    out = [cs @ a_k + sn @ b_k]
    if derivatives >= 1:
        out.append(cs @ (_K * b_k) - sn @ (_K * a_k))
    if derivatives >= 2:
        out.append(-(cs @ (_K2 * a_k) + sn @ (_K2 * b_k)))
    return out


def solve_all(geom, T_base_flange):
    """
    Every DH solution of the flange pose (before joint limits and FK verification).

    :param T_base_flange: ndarray, shape (4, 4), a rigid pose (m).
    :return: (theta, branch): ndarrays of shape (k, 6) (rad) and (k, 2) (shoulder, elbow
        signs). May contain duplicates and near-solutions; the caller verifies and dedupes.
    """
    pose = pose_vectors(T_base_flange, geom)
    # C lies within a5 of c0, and the arm reaches at most a2 + L from a shoulder point that
    # is a1 from (0, 0, d1): anything further is out of reach (and would only overflow).
    c0 = pose[3]
    if math.hypot(c0[0], c0[1], c0[2] - geom.d1) > geom.a1 + geom.a2 + geom.L + geom.a5 + 1e-9:
        return np.zeros((0, 6)), np.zeros((0, 2))
    if geom.spherical:
        return _solve_spherical(geom, pose)
    t, flat = _candidate_t6(geom, pose)
    if t is None:
        # g vanishes identically or is not a clean degree-10 polynomial: scan every branch.
        flat = np.array([[0.0, 2.0 * np.pi]])
        t = np.zeros(0)
    axis = axis_windows(geom, pose)
    theta, branch, unresolved = _assign_and_polish(geom, pose, t)
    # Roots that would not polish (a square-root corner at the reach boundary) are searched
    # again around their position, like the stretches where g is below its noise.
    flats = [(a - max(1e-7, b - a), b + max(1e-7, b - a)) for a, b in flat]
    # Where C passes within _AXIS_SKIP of axis 1 the theta1 search below covers the flat
    # stretches' scans. The windows of unpolished roots are always scanned: the reach
    # boundary (full stretch or fold) is the theta6 search's to resolve.
    if axis:
        flats = _subtract_intervals(flats, axis_windows(geom, pose, _AXIS_SKIP))
    windows = flats + [(x - _UNRESOLVED_HALF, x + _UNRESOLVED_HALF) for x in unresolved]
    if len(windows) > 1:
        windows = [tuple(iv) for iv in _merge_intervals(np.array(windows), gap=0.0)]
    for a, b in windows:
        th, br = _scan_interval(geom, pose, a, b, n=max(64, min(4096, int((b - a) / _SCAN_STEP))))
        theta = np.concatenate([theta, th])
        branch = np.concatenate([branch, br])
    if axis:
        # Where C passes close to axis 1 the theta1 search replaces the theta6 search.
        keep = _centre_distance(geom, pose, theta[:, 5]) >= _AXIS_HANDOFF
        theta, branch = theta[keep], branch[keep]
        for lo, hi in axis:
            # Searched a margin beyond the pass: at the ends of its theta6 range the theta1
            # grid thins out, and there the theta6 search's own scans were not run.
            th, br = _scan_axis(geom, pose, lo - _AXIS_MARGIN, hi + _AXIS_MARGIN)
            theta = np.concatenate([theta, th])
            branch = np.concatenate([branch, br])
    return theta, branch


def _assign_and_polish(geom, pose, t):
    """
    Give each root of g the branch whose f_b vanishes there, and polish it on f_b.

    Plain Python per root (a handful of roots, each a few scalar evaluations): cheaper here
    than numpy's per-call overhead.

    :return: (theta, branch, unresolved): solutions (k, 6), their (shoulder, elbow) signs
        (k, 2), and the t6 values whose f_b would not polish below ``_POLISH_ABOVE``.
    """
    P = _as_floats(pose)
    thetas, branches, unresolved = [], [], []
    for t6 in t.tolist():
        af = _abs_branch_values(geom, P, t6)
        # The branch that vanishes at a root of g; a second one only where both nearly
        # vanish (the two elbows meeting at the reach boundary).
        best = min(af)
        if best == math.inf:
            # Polished beyond the reach boundary (every branch out of reach): the root
            # belongs to the two elbows meeting there; the boundary scan resolves it.
            unresolved.append(t6)
            continue
        if math.inf in af and any(1.0 < abs(_reach_cos(geom, P, t6, s)) < 1.0 + _BEYOND_REACH
                                  for s in (1.0, -1.0)):
            # One shoulder is just out of reach here: the root may be its two elbows meeting
            # beyond the reach boundary (scanned), whatever else vanishes.
            unresolved.append(t6)
        for (sh, el), a in zip(BRANCHES, af):
            if not (a < _SELECT_TOL and a <= 1e3 * best + 1e-9):
                continue
            # Every candidate is polished to rounding: stopping at a fixed |f_b| would
            # leave ill-conditioned roots (theta5 near 0) 1e-10 rad apart between
            # two evaluation orders.
            ts, fr = _polish_scalar(geom, P, t6, sh, el)
            if abs(fr) > _POLISH_ABOVE:
                # Left to the scan around it: a root that will not polish sits at a
                # corner or a near-double root, where a near-solution is no answer.
                # Around the root of g, not where Newton gave up (up to 0.04 away).
                unresolved.append(t6)
                continue
            f, theta, K = branch_scalar(geom, P, ts, sh, el, angles=True)
            if abs(K) <= 1.0 + 1e-12 and abs(f) < 1e-9:
                thetas.append(theta)
                branches.append((float(sh), float(el)))
                if abs(K) > 1.0 - _NEAR_REACH:
                    # Near full stretch or fold the other elbow's root is a hair away (a
                    # near-double root of g): the scan's elbow-angle search resolves both,
                    # around the root of g (Newton may have jumped the square-root corner).
                    unresolved.append(t6)
            elif abs(K) > 1.0 + 1e-12:
                unresolved.append(ts)
    return (np.array(thetas, dtype=float).reshape(-1, 6),
            np.array(branches, dtype=float).reshape(-1, 2), np.array(unresolved))


def _polish_scalar(geom, P, t, sh, el, iterations=4):
    """
    Polish a root of one f_b by a safeguarded secant method.

    A forward-difference slope first, then the secant of the last two points; steps within
    1e-2 rad, each one lowering |f_b|.
    """
    f = branch_scalar(geom, P, t, sh, el)
    if f == 0.0:
        return t, f
    slope = (branch_scalar(geom, P, t + _NEWTON_H, sh, el) - f) / _NEWTON_H
    for _ in range(iterations):
        if slope == 0.0 or f == 0.0:
            break
        step = min(max(-f / slope, -1e-2), 1e-2)
        f_new = branch_scalar(geom, P, t + step, sh, el)
        if not abs(f_new) < abs(f):
            break
        slope = (f_new - f) / step
        t, f = t + step, f_new
    return t, f


def _solve_spherical(geom, pose):
    """Solve a5 = 0 in closed form: the wrist centre fixes the arm; two flips per arm."""
    u, v, w, c0 = pose
    thetas, branches = [], []
    for s, e in BRANCHES:
        # With a5 = 0, C does not depend on t6: evaluate the arm once at t6 = 0.
        _, th, ok = branch_eval(geom, pose, np.zeros(1), s, e)
        if not ok[0]:
            continue
        th1, th2, th3 = th[0, :3]
        c1, s1 = math.cos(th1), math.sin(th1)
        c23, s23 = math.cos(th2 + th3), math.sin(th2 + th3)
        x3 = np.array([c1 * c23, s1 * c23, -s23])
        y3 = np.array([s1, -c1, 0.0])
        z3 = np.array([-c1 * s23, -s1 * s23, -c23])
        # w = -s5 x4 + c5 z3 with x4 = c4 x3 + s4 y3; u . z3 = s5 c6, v . z3 = -s5 s6.
        c5 = float(np.clip(z3 @ w, -1.0, 1.0))
        for flip in (1.0, -1.0):
            s5 = flip * math.sqrt(max(0.0, 1.0 - c5 * c5))
            if abs(s5) < 1e-12:
                # Wrist singular (axes 4 and 6 aligned): only theta4 + theta6 is fixed, so
                # report the member with theta4 = 0.
                th4, th5 = 0.0, (0.0 if c5 > 0.0 else math.pi)
                x5 = math.cos(th5) * x3 + math.sin(th5) * z3
                th6 = math.atan2(u @ y3, u @ x5)      # y5 = -z4 = y3 when theta4 = 0
                thetas.append([th1, th2, th3, th4, th5, th6])
                branches.append([s, e])
                break
            th4 = math.atan2(-(y3 @ w) / s5, -(x3 @ w) / s5)
            th5 = math.atan2(s5, c5)
            th6 = math.atan2(-(v @ z3) / s5, (u @ z3) / s5)
            thetas.append([th1, th2, th3, th4, th5, th6])
            branches.append([s, e])
    return np.array(thetas).reshape(-1, 6), np.array(branches, dtype=float).reshape(-1, 2)
