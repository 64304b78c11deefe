"""
Compiled kernels of the warm path and of the ``ik_path`` chain (numba, from this source).

The kernels: one branch's f_b and its slope, the warm local solve, the angles of a root, the
FK residual and the joint-space refinement of a loosely solved row, the rigid-pose check,
the warm certificate and the pose-by-pose chain.

Each kernel is a plain loop over floats and flat float64 arrays, compiled by numba
(``@njit(cache=True)``) when numba is installed. With ``MA1400_IK_NO_JIT=1`` in the
environment (or without numba) the very same functions run as plain Python, for debugging;
``py_func(kernel)`` gives the plain Python function of a compiled kernel, so a test can
compare the two in one process.

The kernels read the robot from one float64 array, ``params`` (shape (N_PARAMS,)), built by
:func:`pack_model` from a ``RobotModel``; the indices are the ``_I_*`` constants below.
Names as in ``model`` and ``offset_wrist``: ``q`` joint values (rad), ``theta`` DH angles
(rad), ``T`` a tool pose in the base frame, shape (4, 4), metres, ``P`` the 12 floats
(u, v, w, c0) of a flange pose (``branch.pose_floats``).

Compilation is cached on disk, in :data:`CACHE_DIR`: a directory named by a hash of this
package's source (:func:`source_key`) under ``$NUMBA_CACHE_DIR`` when the user sets it, else
under the package's ``__pycache__`` when the package directory is writable, else under
``$XDG_CACHE_HOME/ma1400_ik/numba`` (default ``~/.cache/ma1400_ik/numba``). numba checks a
cached kernel against its own file only, not against the files of the kernels it calls; the
hash makes any change of the source a fresh cache. ``python -m ma1400_ik.kinematics
--compile`` fills the cache ahead (``./run.sh setup`` runs it).
"""

import contextlib
import hashlib
import math
import os
import sys
import time
import warnings

import numpy as np

from .branch import _F_TOL, _NEWTON_H
from .transforms import RIGID_TOLERANCE

#: False when the kernels run as plain Python (MA1400_IK_NO_JIT=1, or numba missing).
JIT = os.environ.get('MA1400_IK_NO_JIT', '') in ('', '0')
#: RobotModel uses the kernels when True (compiled, or as plain Python with
#: MA1400_IK_NO_JIT=1); False (numba missing, or set by a test) runs the model's own
#: numpy/Python warm path, the code the kernels replace: the equivalence tests' reference.
ENABLED = True


def _package_dir_writable():
    here = os.path.dirname(os.path.abspath(__file__))
    cache = os.path.join(here, '__pycache__')
    try:
        os.makedirs(cache, exist_ok=True)
        probe = os.path.join(cache, '.ma1400_ik_write_probe_%d' % os.getpid())
        with open(probe, 'w'):
            pass
        os.remove(probe)
        return True
    except OSError:
        return False


def user_cache_dir():
    """Return the per-user numba cache directory used when the package is read-only."""
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return os.path.join(base, 'ma1400_ik', 'numba')


def source_key(directory=None):
    """
    Hash the source of the kinematics package: 16 hex digits that name its kernels' cache.

    :param directory: str or None: the package directory whose ``*.py`` are hashed (this
        one's by default).
    """
    directory = directory or os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha256()
    for name in sorted(os.listdir(directory)):
        if name.endswith('.py'):
            with open(os.path.join(directory, name), 'rb') as f:
                digest.update(name.encode() + b'\0' + f.read() + b'\0')
    return digest.hexdigest()[:16]


#: Where numba caches the kernels (None when they are not compiled); see the module docstring.
CACHE_DIR = None
if JIT:
    try:
        import numba
    except ImportError:          # numba is a pinned requirement; without it, no kernels
        JIT = ENABLED = False
    else:
        _base = (os.environ.get('NUMBA_CACHE_DIR')
                 or (os.path.join(os.path.dirname(os.path.abspath(__file__)), '__pycache__')
                     if _package_dir_writable() else user_cache_dir()))
        CACHE_DIR = os.path.join(_base, 'kernels-' + source_key())
        numba.config.CACHE_DIR = CACHE_DIR


def _kernel(fn):
    """Compile ``fn`` with numba (nopython, cached on disk), or return it as it is."""
    if not JIT:
        return fn
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError as e:      # no writable cache directory at all: compile every start
        warnings.warn('ma1400_ik kernels: no writable numba cache (%s); they compile at each '
                      'start. Set NUMBA_CACHE_DIR to a writable directory.' % e)
        return numba.njit(cache=False, nogil=True)(fn)


def py_func(kernel):
    """Return the plain Python function of a kernel (itself when not compiled)."""
    return getattr(kernel, 'py_func', kernel)


TWO_PI = 2.0 * math.pi
#: The warm path keeps a root only below this |f_b| (as ``RobotModel._ik_local``).
_WARM_F_TOL = 1e-13
_LOCAL_ITERATIONS = 12

# Layout of ``params``.
_I_A1, _I_A2, _I_A3, _I_A5, _I_D1, _I_D4, _I_D6 = 0, 1, 2, 3, 4, 5, 6
_I_L, _I_BETA, _I_COS_BETA, _I_SIN_BETA, _I_K_SUB, _I_K_DIV = 7, 8, 9, 10, 11, 12
_I_SIGN, _I_SHIFT, _I_LO, _I_HI = 13, 19, 25, 31            # 6 each
_I_TOL, _I_PLAIN, _I_SPHERICAL = 37, 38, 39
_I_DH_A, _I_DH_D, _I_DH_CA, _I_DH_SA = 40, 46, 52, 58      # 6 each
_I_BASE, _I_TOOL = 64, 80                                  # 16 each, row-major
_I_WARM_RADIUS, _I_CERT_SLACK, _I_SAMPLE_EXTRA, _I_LINEAR_TOL = 96, 97, 98, 99
_I_FRACTIONS = 100                                           # 4
N_PARAMS = 104

# Codes of warm_solve; the two negative ones are enumeration.warm_checked's input checks.
NO_RESULT, VERIFIED, CERTIFIED = 0, 1, 2
INVALID_POSE, INVALID_SEED = -1, -2


def pack_model(model, warm_radius, cert_slack, sample_extra, linear_tol, fractions):
    """
    Build the ``params`` array of a RobotModel and its warm-certificate constants.

    :return: ndarray, shape (N_PARAMS,), float64.
    """
    g = model.geometry
    p = np.zeros(N_PARAMS)
    p[:_I_SIGN] = (g.a1, g.a2, g.a3, g.a5, g.d1, g.d4, g.d6, g.L, g.beta, g.cos_beta,
                   g.sin_beta, g.k_sub, g.k_div)
    p[_I_SIGN:_I_SIGN + 6] = model._sign_list
    p[_I_SHIFT:_I_SHIFT + 6] = model._shift_list
    p[_I_LO:_I_LO + 6] = model._lo_list
    p[_I_HI:_I_HI + 6] = model._hi_list
    p[_I_TOL] = model.tolerance
    p[_I_PLAIN] = 1.0 if model._plain else 0.0
    p[_I_SPHERICAL] = 1.0 if g.spherical else 0.0
    rows = model.dh._rows
    for j in range(6):
        a, d, ca, sa = rows[j]
        p[_I_DH_A + j], p[_I_DH_D + j], p[_I_DH_CA + j], p[_I_DH_SA + j] = a, d, ca, sa
    p[_I_BASE:_I_BASE + 16] = model.T_base_dh.ravel()
    p[_I_TOOL:_I_TOOL + 16] = model.T_flange_tool.ravel()
    p[_I_WARM_RADIUS], p[_I_CERT_SLACK] = warm_radius, cert_slack
    p[_I_SAMPLE_EXTRA], p[_I_LINEAR_TOL] = sample_extra, linear_tol
    p[_I_FRACTIONS:_I_FRACTIONS + 4] = fractions
    return p


# --------------------------------------------------------------------------------------------
# One branch: f_b, its derivative, the angles of a root.
# --------------------------------------------------------------------------------------------

@_kernel
def _branch_terms(params, P, t6, shoulder, elbow):
    """
    Compute what ``branch_value`` and ``branch_angles`` share: f_b(t6) and its angle terms.

    :return: (f, K, sigma, c1, s1, c23, s23, z4x, z4y, z4z, x5x, x5y, x5z).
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
    P2 = Px * Px + Py * Py
    K = (P2 - params[_I_K_SUB]) / params[_I_K_DIV]
    sigma = elbow * math.sqrt(1.0 - K * K) if -1.0 < K < 1.0 else 0.0
    X = params[_I_A2] * K + params[_I_L]
    Y = params[_I_A2] * sigma
    n_cos, n_sin = Px * X - Py * Y, Px * Y + Py * X
    c23 = (n_cos * params[_I_COS_BETA] + n_sin * params[_I_SIN_BETA]) / P2
    s23 = (n_sin * params[_I_COS_BETA] - n_cos * params[_I_SIN_BETA]) / P2
    f = -c1 * s23 * z4x - s1 * s23 * z4y - c23 * z4z
    return f, K, sigma, c1, s1, c23, s23, z4x, z4y, z4z, x5x, x5y, x5z


@_kernel
def branch_value(params, P, t6, shoulder, elbow):
    """
    ``f_b(t6)`` of branch (shoulder, elbow): ``branch.branch_scalar`` without angles.

    :param P: ndarray (12,), the flange pose floats. :return: float.
    """
    return _branch_terms(params, P, t6, shoulder, elbow)[0]


@_kernel
def branch_slope(params, P, t6, shoulder, elbow):
    """Forward-difference derivative of f_b at ``t6`` (step ``branch._NEWTON_H``)."""
    f0 = branch_value(params, P, t6, shoulder, elbow)
    return (branch_value(params, P, t6 + _NEWTON_H, shoulder, elbow) - f0) / _NEWTON_H


@_kernel
def branch_angles(params, P, t6, shoulder, elbow, theta):
    """
    ``f_b(t6)`` and the DH angles there: ``branch.branch_scalar(..., angles=True)``.

    :param theta: ndarray (6,), filled with the DH angles (rad).
    :return: (f, K); |K| <= 1 where the branch is reachable.
    """
    return terms_angles(params, _branch_terms(params, P, t6, shoulder, elbow), t6, theta)


@_kernel
def terms_angles(params, terms, t6, theta):
    """:func:`branch_angles` from ``_branch_terms``' tuple at ``t6`` (where a search has it)."""
    f, K, sigma, c1, s1, c23, s23, z4x, z4y, z4z, x5x, x5y, x5z = terms
    theta3 = math.atan2(sigma, min(max(K, -1.0), 1.0)) - params[_I_BETA]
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
    return f, K


@_kernel
def arm_branch(params, theta2, theta3):
    """Shoulder and elbow signs (+-1.0) of DH angles theta2, theta3 (``model._arm_branch``)."""
    t23 = theta2 + theta3
    radial = (params[_I_A1] + params[_I_A2] * math.cos(theta2) + params[_I_A3] * math.cos(t23)
              - params[_I_D4] * math.sin(t23))
    elbow_sin = math.sin(theta3 + params[_I_BETA])
    return 1.0 if radial >= 0.0 else -1.0, 1.0 if elbow_sin >= 0.0 else -1.0


# --------------------------------------------------------------------------------------------
# The warm local solve and its certificate.
# --------------------------------------------------------------------------------------------

@_kernel
def local_solve(params, P, t6, shoulder, elbow, max_iterations):
    """
    Secant search for the root of f_b nearest ``t6`` (``warm.local_solve``).

    :return: (t6, f, iterations, slope); ``slope`` is the last secant estimate of f_b'.
    """
    return _local_solve(params, P, t6, shoulder, elbow, max_iterations)[:4]


@_kernel
def _local_solve(params, P, t6, shoulder, elbow, max_iterations):
    """:func:`local_solve`, and ``_branch_terms`` at the returned t6 as a fifth item."""
    t0, terms0 = t6, _branch_terms(params, P, t6, shoulder, elbow)
    t1 = t0 + _NEWTON_H
    terms1 = _branch_terms(params, P, t1, shoulder, elbow)
    f0, f1 = terms0[0], terms1[0]
    if abs(f0) <= _F_TOL:
        return t0, f0, 0, (f1 - f0) / _NEWTON_H, terms0
    for it in range(1, max_iterations + 1):
        if f1 == f0:
            return t1, f1, it, 0.0, terms1
        slope = (f1 - f0) / (t1 - t0)
        step = -f1 / slope
        if step > 0.05:
            step = 0.05
        elif step < -0.05:
            step = -0.05
        t0, f0 = t1, f1
        t1 = t1 + step
        terms1 = _branch_terms(params, P, t1, shoulder, elbow)
        f1 = terms1[0]
        if abs(f1) <= _F_TOL:
            return t1, f1, it, slope, terms1
    return t1, f1, max_iterations, 0.0, terms1


@_kernel
def locally_unique(params, P, t6, shoulder, elbow, K, step, slope):
    """
    Certify that no other solution lies within ``step`` (rad) of the seed.

    The three tests and their bounds are ``warm.locally_unique``'s.

    :return: bool.
    """
    a5 = params[_I_A5]
    margin = 2.0 * step + params[_I_CERT_SLACK]
    ct, st = math.cos(t6), math.sin(t6)
    Cx = P[9] - a5 * (ct * P[0] - st * P[3])
    Cy = P[10] - a5 * (ct * P[1] - st * P[4])
    Cz = P[11] - a5 * (ct * P[2] - st * P[5])
    rho = math.hypot(Cx, Cy)
    moved = a5 * margin
    if not moved < rho or math.pi - math.asin(moved / rho) < margin:
        return False
    radial = shoulder * rho - params[_I_A1]
    dK = ((2.0 * math.hypot(radial, params[_I_D1] - Cz) * moved + moved * moved)
          / params[_I_K_DIV])
    phi_min = math.acos(min(1.0, K + dK))
    phi_max = math.acos(max(-1.0, K - dK))
    if 2.0 * phi_min < margin or 2.0 * math.pi - 2.0 * phi_max < margin:
        return False
    if slope == 0.0:
        return False
    window = 2.0 * step + params[_I_SAMPLE_EXTRA]
    tol = params[_I_LINEAR_TOL]
    for k in range(4):
        x = params[_I_FRACTIONS + k] * window
        fx = branch_value(params, P, t6 + x, shoulder, elbow)
        if abs(fx - slope * x) > tol * abs(slope * x):
            return False
    return True


# --------------------------------------------------------------------------------------------
# Poses: flange pose floats, FK and its residual.
# --------------------------------------------------------------------------------------------

@_kernel
def _mat4_mul(A, ia, B, ib, C):
    """C (4, 4) = A[ia:ia+16] @ B[ib:ib+16], both flat row-major."""
    for r in range(4):
        for c in range(4):
            s = 0.0
            for k in range(4):
                s += A[ia + 4 * r + k] * B[ib + 4 * k + c]
            C[r, c] = s


@_kernel
def flange_floats(params, F, P):
    """
    Fill ``P`` (12,) with u, v, w and c0 = p - d6 w of the flange pose ``F`` (4, 4).

    The 12 floats of ``branch.pose_floats``.
    """
    d6 = params[_I_D6]
    for r in range(3):
        P[r] = F[r, 0]
        P[3 + r] = F[r, 1]
        P[6 + r] = F[r, 2]
        P[9 + r] = F[r, 3] - d6 * F[r, 2]


@_kernel
def _dh_step(params, j, th, r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz):
    """
    Compose a frame (rotation r, origin p, in the DH base frame) with joint j's DH matrix.

    A_j = Rz(th) Tz(d_j) Tx(a_j) Rx(alpha_j), th the DH angle: the columns of its rotation are
    x = (ct, st, 0), y = (-st ca, ct ca, sa), z = (st sa, -ct sa, ca) and its translation is
    (a ct, a st, d). :return: the 12 floats of the frame after joint j, as given.
    """
    a, d = params[_I_DH_A + j], params[_I_DH_D + j]
    ca, sa = params[_I_DH_CA + j], params[_I_DH_SA + j]
    ct, st = math.cos(th), math.sin(th)
    yx, yy, zx, zy = -st * ca, ct * ca, st * sa, -ct * sa
    return (r00 * ct + r01 * st, r00 * yx + r01 * yy + r02 * sa, r00 * zx + r01 * zy + r02 * ca,
            r10 * ct + r11 * st, r10 * yx + r11 * yy + r12 * sa, r10 * zx + r11 * zy + r12 * ca,
            r20 * ct + r21 * st, r20 * yx + r21 * yy + r22 * sa, r20 * zx + r21 * zy + r22 * ca,
            px + r00 * a * ct + r01 * a * st + r02 * d,
            py + r10 * a * ct + r11 * a * st + r12 * d,
            pz + r20 * a * ct + r21 * a * st + r22 * d)


@_kernel
def fk_residual(params, q, T):
    """
    Compute the FK residual of ``q`` (6,) against the tool pose ``T`` (4, 4).

    :return: (position error (m), orientation error (rad): the angle of ``R_fk^T R_T``), as
        ``RobotModel._residual``.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px = py = pz = 0.0
    for j in range(6):
        th = params[_I_SIGN + j] * q[j] + params[_I_SHIFT + j]
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = _dh_step(
            params, j, th, r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz)
    if params[_I_PLAIN] == 0.0:
        # The tool pose: T_base_dh @ flange @ T_flange_tool.
        flat = np.array([r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
                         0.0, 0.0, 0.0, 1.0])
        M = np.empty((4, 4))
        _mat4_mul(params, _I_BASE, flat, 0, M)
        for r in range(4):
            for c in range(4):
                flat[4 * r + c] = M[r, c]
        _mat4_mul(flat, 0, params, _I_TOOL, M)
        r00, r01, r02, px = M[0, 0], M[0, 1], M[0, 2], M[0, 3]
        r10, r11, r12, py = M[1, 0], M[1, 1], M[1, 2], M[1, 3]
        r20, r21, r22, pz = M[2, 0], M[2, 1], M[2, 2], M[2, 3]
    t00, t01, t02, t03 = T[0, 0], T[0, 1], T[0, 2], T[0, 3]
    t10, t11, t12, t13 = T[1, 0], T[1, 1], T[1, 2], T[1, 3]
    t20, t21, t22, t23 = T[2, 0], T[2, 1], T[2, 2], T[2, 3]
    pe = math.sqrt((px - t03) ** 2 + (py - t13) ** 2 + (pz - t23) ** 2)
    # D = R_fk^T R_target: D[i][j] = column i of R_fk . column j of R_target.
    d01 = r00 * t01 + r10 * t11 + r20 * t21
    d10 = r01 * t00 + r11 * t10 + r21 * t20
    d02 = r00 * t02 + r10 * t12 + r20 * t22
    d20 = r02 * t00 + r12 * t10 + r22 * t20
    d12 = r01 * t02 + r11 * t12 + r21 * t22
    d21 = r02 * t01 + r12 * t11 + r22 * t21
    trace = (r00 * t00 + r10 * t10 + r20 * t20 + r01 * t01 + r11 * t11 + r21 * t21
             + r02 * t02 + r12 * t12 + r22 * t22)
    sin_angle = 0.5 * math.sqrt((d21 - d12) ** 2 + (d02 - d20) ** 2 + (d10 - d01) ** 2)
    return pe, math.atan2(sin_angle, 0.5 * (trace - 1.0))


#: A row whose FK residual (m + rad) is above REFINE_ABOVE is refined in joint space
#: (:func:`refine`), moving no joint further than REFINE_MOVE (rad); ``ik_all`` refines
#: its candidates up to REFINE_BELOW, so that a solution the reduction places only to 1e-9
#: is verified (and kept) as the exact solution it is near.
REFINE_ABOVE, REFINE_BELOW, REFINE_MOVE = 1e-13, 1e-6, 1e-4
_REFINE_ITERATIONS = 40


@_kernel
def _flange_error(params, q, P, J, e):
    """
    Fill the flange pose error ``e`` (6,) of ``q`` against ``P`` and its Jacobian ``J`` (6, 6).

    ``P``: the flange pose floats (u, v, w, c0 = p - d6 w; :func:`flange_floats`). In the DH
    base frame, by the DH chain: e = (the flange origin's error, the rotation vector taking
    FK's orientation to the pose's to first order: 1/2 sum_i r_i x f_i over the columns r_i
    of FK's rotation and f_i of the pose's); J's column j = sign_j (z x (p - o), z), z and o
    the axis and origin of joint j, p the flange origin. :return: |e| (m + rad, the two
    norms' sum).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px = py = pz = 0.0
    for j in range(6):
        # Joint j turns about the z axis of the frame so far, through its origin.
        J[0, j], J[1, j], J[2, j] = px, py, pz
        J[3, j], J[4, j], J[5, j] = r02, r12, r22
        th = params[_I_SIGN + j] * q[j] + params[_I_SHIFT + j]
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = _dh_step(
            params, j, th, r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz)
    for j in range(6):
        ox, oy, oz = px - J[0, j], py - J[1, j], pz - J[2, j]
        zx, zy, zz = J[3, j], J[4, j], J[5, j]
        sign = params[_I_SIGN + j]
        J[0, j], J[1, j], J[2, j] = (sign * (zy * oz - zz * oy), sign * (zz * ox - zx * oz),
                                     sign * (zx * oy - zy * ox))
        J[3, j], J[4, j], J[5, j] = sign * zx, sign * zy, sign * zz
    d6 = params[_I_D6]
    e[0], e[1], e[2] = (P[9] + d6 * P[6] - px, P[10] + d6 * P[7] - py,
                        P[11] + d6 * P[8] - pz)
    wx = wy = wz = 0.0
    for i in range(3):
        ax, ay, az = ((r00, r10, r20), (r01, r11, r21), (r02, r12, r22))[i]
        bx, by, bz = P[3 * i], P[3 * i + 1], P[3 * i + 2]
        wx += ay * bz - az * by
        wy += az * bx - ax * bz
        wz += ax * by - ay * bx
    e[3], e[4], e[5] = 0.5 * wx, 0.5 * wy, 0.5 * wz
    return (math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
            + math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]))


@_kernel
def _normal_equations(J, e, A, g):
    """Fill A = J^T J (6, 6) and g = J^T e (6,) of a Jacobian J (6, 6); return A's trace."""
    scale = 0.0
    for r in range(6):
        g[r] = 0.0
        for k in range(6):
            g[r] += J[k, r] * e[k]
        for c in range(6):
            s = 0.0
            for k in range(6):
                s += J[k, r] * J[k, c]
            A[r, c] = s
        scale += A[r, r]
    return scale


@_kernel
def _cholesky(A, mu):
    """
    Factor A + mu I = L L^T in place: A (6, 6) symmetric, its lower triangle becomes L.

    :return: False when A + mu I is not positive definite (A is then left half-done).
    """
    for c in range(6):
        d = A[c, c] + mu
        for k in range(c):
            d -= A[c, k] * A[c, k]
        if not d > 0.0:
            return False
        A[c, c] = math.sqrt(d)
        for r in range(c + 1, 6):
            s = A[r, c]
            for k in range(c):
                s -= A[r, k] * A[c, k]
            A[r, c] = s / A[c, c]
    return True


@_kernel
def _cholesky_solve(L, b):
    """Solve L L^T x = b in place (b (6,)), with L from :func:`_cholesky`."""
    for r in range(6):
        s = b[r]
        for k in range(r):
            s -= L[r, k] * b[k]
        b[r] = s / L[r, r]
    for r in range(5, -1, -1):
        s = b[r]
        for k in range(r + 1, 6):
            s -= L[k, r] * b[k]
        b[r] = s / L[r, r]


@_kernel
def _workspace(params, P, q):
    """
    Allocate a joint-space solve's arrays and evaluate its start ``q`` (6,).

    :return: (J, A, J_trial) (6, 6), (start (a copy of q), e, g, trial, e_trial) (6,), |e|:
        ``J`` and ``e`` are q's (:func:`_flange_error`).
    """
    mats = np.empty((3, 6, 6))                  # one allocation: J, J^T J, a trial's J
    J, A, J_trial = mats[0], mats[1], mats[2]
    vecs = np.empty((5, 6))
    start, e, g, trial, e_trial = vecs[0], vecs[1], vecs[2], vecs[3], vecs[4]
    for j in range(6):
        start[j] = q[j]
    err = _flange_error(params, q, P, J, e)
    return J, A, J_trial, start, e, g, trial, e_trial, err


@_kernel
def _line_search(params, P, q, g, err, start, max_move, first, tries, shrink, trial,
                 J_trial, e_trial):
    """
    Try q + first g, then steps ``shrink`` times shorter, ``tries`` in all, for a lower |e|.

    A step that would move a joint more than ``max_move`` from ``start`` is not tried.
    :return: (the first error below ``err``, the fraction of g taken), with ``trial`` (6,)
        and its ``J_trial``, ``e_trial`` filled (:func:`_flange_error`); (math.inf, 0.0) when
        none is lower.
    """
    step = first
    for _ in range(tries):
        far = False
        for j in range(6):
            trial[j] = q[j] + step * g[j]
            far = far or not abs(trial[j] - start[j]) <= max_move
        if not far:
            new = _flange_error(params, trial, P, J_trial, e_trial)
            if new < err:
                return new, step
        step *= shrink
    return math.inf, 0.0


@_kernel
def _take(q, e, J, trial, e_trial, J_trial):
    """Make an accepted trial the current point, with its error and Jacobian (not recomputed)."""
    for j in range(6):
        q[j], e[j] = trial[j], e_trial[j]
        for k in range(6):
            J[j, k] = J_trial[j, k]


@_kernel
def refine(params, P, T, q, pe, oe, max_move):
    """
    Refine a verified solution ``q`` (6,) of tool pose T in joint space; return its residual.

    Where the reduction to theta6 is ill-conditioned (the wrist centre near axis 1 with the
    elbow near full stretch, theta5 near 0) a row can solve T only to 1e-11 and lie 1e-5 rad
    from the exact solution. Gauss-Newton on the flange pose error (:func:`_flange_error`
    against ``P``, the floats of T's flange pose): each step solves
    (J^T J + mu I) dq = J^T e by Cholesky (mu = 1e-24 |J|^2, for the exact singularities of
    J) and is halved up to 4 times until |e| falls.
    A step that would move a joint more than ``max_move`` (rad) from the row given is not
    taken. The result is kept only when its tool-pose residual ``fk_residual`` is lower than
    (pe, oe), the row's own; else q is left as it was.

    :return: (pe, oe) of q as left (m, rad).
    """
    J, A, J_trial, start, e, g, trial, e_trial, err = _workspace(params, P, q)
    for _ in range(_REFINE_ITERATIONS):
        if err == 0.0:
            break
        scale = _normal_equations(J, e, A, g)
        if not _cholesky(A, 1e-24 * scale + 1e-300):
            break
        _cholesky_solve(A, g)
        new = _line_search(params, P, q, g, err, start, max_move, 1.0, 5, 0.5, trial,
                           J_trial, e_trial)[0]
        if not new < err:
            break
        _take(q, e, J, trial, e_trial, J_trial)
        err = new
    p2, o2 = fk_residual(params, q, T)
    if p2 + o2 < pe + oe:
        return p2, o2
    for j in range(6):
        q[j] = start[j]
    return pe, oe


#: :func:`converge`: at most this many Levenberg-Marquardt trials, and the damping (in units
#: of |J|^2) above which it stops.
_CONVERGE_TRIALS, _CONVERGE_MAX_DAMPING = 300, 1e6
#: :func:`converge` stops at a failed trial once |e| (m + rad) is this low: rounding.
_CONVERGE_FLOOR = 1e-15
#: :func:`converge` restarts its damping at most this many times after it stalls.
_CONVERGE_RESTARTS = 3
#: :func:`one_curve`'s trials: a midpoint off a valley of solutions lands back on it in a
#: few; between two distinct roots it can crawl for all of ``_CONVERGE_TRIALS`` (0.3 ms)
#: toward one of them, which says "distinct" no better.
_ONE_CURVE_TRIALS = 60
#: ... and it stops once |e| has not halved over this many (``converge``'s patience): on a
#: valley it only polishes the point it reached.
_ONE_CURVE_PATIENCE = 16


@_kernel
def converge(params, P, T, q, max_move, trials=_CONVERGE_TRIALS, patience=0):
    """
    Take a seed ``q`` (6,) near a solution of tool pose T to it; return its residual.

    For seeds 1e-6 to 1e-1 rad from a solution near a singularity of J, where
    :func:`refine`'s Gauss-Newton steps overshoot. Levenberg-Marquardt on the flange pose
    error against ``P``: each trial solves (J^T J + (mu + lam) I) dq = J^T e (mu as in
    :func:`refine`) and tries f dq, f dq / 4, .. f dq / 256, f twice the fraction last taken
    (at most 1; 1 after a failed trial): in a curved valley the full step can leave it, and
    where one step in 64 fits, starting near it halves the evaluations. lam starts at
    |e|^2, is divided by 3 after a step that lowers |e| and multiplied by 10 when none does,
    or each would move a joint more than ``max_move`` (rad) from the seed. When lam exceeds
    ``_CONVERGE_MAX_DAMPING`` |J|^2 (stalled in a curved valley) it starts again from
    lam = |e|^2, up to ``_CONVERGE_RESTARTS`` times and only while the last start lowered |e|.
    It stops when |e| is 0, when a trial fails below ``_CONVERGE_FLOOR``, after ``trials``
    trials, or, with ``patience`` > 0, when |e| has not halved over the last ``patience``
    trials (counted in whole blocks): a crawl along a valley of near-solutions, which only
    polishes a point of it or stalls above it.

    :return: (pe, oe), the tool-pose residual ``fk_residual`` of q as left (m, rad).
    """
    J, A, J_trial, start, e, g, trial, e_trial, err = _workspace(params, P, q)
    lam = err * err
    restarts, before = 0, err
    first = 1.0
    mark = err
    for i in range(trials):
        if err == 0.0:
            break
        if patience > 0 and i > 0 and i % patience == 0:
            if not err <= 0.5 * mark:
                break
            mark = err
        scale = _normal_equations(J, e, A, g)
        if lam > _CONVERGE_MAX_DAMPING * scale:
            # Stalled in a curved valley: start the damping afresh while that helps.
            if restarts == _CONVERGE_RESTARTS or not err < before:
                break
            restarts, before, lam = restarts + 1, err, err * err
        accepted = False
        if _cholesky(A, 1e-24 * scale + 1e-300 + lam):
            _cholesky_solve(A, g)
            new, taken = _line_search(params, P, q, g, err, start, max_move, first, 5, 0.25,
                                      trial, J_trial, e_trial)
            if new < err:
                accepted = True
                first = min(1.0, 2.0 * taken)
                _take(q, e, J, trial, e_trial, J_trial)
                err = new
                lam /= 3.0
        if not accepted:
            if err <= _CONVERGE_FLOOR:
                break
            lam = 10.0 * lam + 1e-30 * scale
            first = 1.0
    return fk_residual(params, q, T)


@_kernel
def _wrap(x):
    """
    Wrap an angle to (-pi, pi] (``model._wrap``): ``pi - (pi - x) % (2 pi)``.

    Bit for bit that expression, without its fmod where y = pi - x lies in [-2 pi, 4 pi):
    there the remainder is y itself, y - 2 pi (fmod's exact result, which that subtraction
    gives exactly, by Sterbenz) or y + 2 pi (the very addition by which Python's remainder
    takes fmod's negative result to the divisor's sign). Joint differences are always there.
    """
    y = math.pi - x
    if 0.0 <= y < TWO_PI:
        return math.pi - y
    if TWO_PI <= y < 2.0 * TWO_PI:
        return math.pi - (y - TWO_PI)
    if -TWO_PI <= y < 0.0:
        return math.pi - (y + TWO_PI)
    return math.pi - y % TWO_PI


@_kernel
def one_curve(params, P, T, a, b, gap, bound):
    """
    Tell whether rows ``a`` and ``b`` (6,), ``gap`` (rad) apart, are one solution of T.

    Near a degenerate double root (full stretch with C on axis 1 at once) a pose exact to
    rounding pins the joints only to about 1e-5 rad, along a curved valley of rounding-level
    residual that the straight midpoint of two rows leaves. The midpoint is taken back to
    the solutions by :func:`converge`, moving at most half the gap: the rows are one
    solution when it lands at a residual within ``bound`` (m + rad), at least a quarter of
    the gap from each. Between two distinct roots it falls onto one of them, or stays
    between them at a residual above ``bound``.
    """
    mid = np.empty(6)
    for j in range(6):
        x = b[j] - a[j]
        mid[j] = a[j] + 0.5 * _wrap(x)
    pm, om = converge(params, P, T, mid, 0.5 * gap, _ONE_CURVE_TRIALS, _ONE_CURVE_PATIENCE)
    if not pm + om <= bound:
        return False
    da = db = 0.0
    for j in range(6):
        x, y = mid[j] - a[j], mid[j] - b[j]
        da = max(da, abs(_wrap(x)))
        db = max(db, abs(_wrap(y)))
    return da >= 0.25 * gap and db >= 0.25 * gap


@_kernel
def null_direction(params, P, q, n, shift=1e-24):
    """
    Fill ``n`` (6,) with the unit joint direction that moves the flange least at ``q``.

    The eigenvector of J^T J's smallest eigenvalue, by four steps of inverse iteration
    shifted by ``shift`` |J|^2 (J from :func:`_flange_error`): near a fold of the arm (the
    elbow at full stretch) it points from one solution of a close pair to the other.

    :return: |J n| / |J| (Frobenius): about J's smallest singular value over its size; 0.0
        with n = 0 when J^T J + shift |J|^2 I is not positive definite to rounding.
    """
    mats = np.empty((2, 6, 6))
    J, A = mats[0], mats[1]
    e, g = np.empty(6), np.empty(6)
    _flange_error(params, q, P, J, e)
    scale = _normal_equations(J, e, A, g)
    if not _cholesky(A, shift * scale + 1e-300):
        for j in range(6):
            n[j] = 0.0
        return 0.0
    for j in range(6):
        n[j] = 1.0
    for _ in range(4):
        _cholesky_solve(A, n)
        norm = 0.0
        for j in range(6):
            norm += n[j] * n[j]
        norm = math.sqrt(norm)
        for j in range(6):
            n[j] /= norm
    moved = 0.0
    for r in range(6):
        s = 0.0
        for k in range(6):
            s += J[r, k] * n[k]
        moved += s * s
    return math.sqrt(moved / scale)


@_kernel
def _refine_within_limits(params, P, T, q, seed, pe, oe, step):
    """
    :func:`refine` a warm answer ``q``, kept only where it stays within the joint limits.

    :return: (pe, oe, step): the residual and the largest joint move from ``seed`` of q as
        left.
    """
    before = np.empty(6)
    for j in range(6):
        before[j] = q[j]
    p2, o2 = refine(params, P, T, q, pe, oe, REFINE_MOVE)
    inside = True
    for j in range(6):
        inside = inside and params[_I_LO + j] <= q[j] <= params[_I_HI + j]
    if not inside:
        for j in range(6):
            q[j] = before[j]
        return pe, oe, step
    step = 0.0
    for j in range(6):
        step = max(step, abs(q[j] - seed[j]))
    return p2, o2, step


@_kernel
def all_finite(x):
    """Tell whether every entry of the 1-D float64 array ``x`` is finite."""
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@_kernel
def is_rigid(T):
    """
    Tell whether ``transforms.rigid_problem(T)`` is None, for a (4, 4) float64 ``T``.

    The same tests, tolerance and arithmetic; the caller asks ``rigid_problem`` for the reason.
    """
    for r in range(4):
        for c in range(4):
            if not math.isfinite(T[r, c]):
                return False
    largest = 0.0
    for r in range(3):
        for c in range(3):
            largest = max(largest, abs(T[r, c]))
    if largest > 1.0 + RIGID_TOLERANCE:
        return False
    deviation = 0.0
    for i in range(3):
        for j in range(i, 3):
            d = T[0, i] * T[0, j] + T[1, i] * T[1, j] + T[2, i] * T[2, j]
            deviation = max(deviation, abs(d - 1.0) if i == j else abs(d))
    if deviation > RIGID_TOLERANCE:
        return False
    cx = T[1, 0] * T[2, 1] - T[2, 0] * T[1, 1]
    cy = T[2, 0] * T[0, 1] - T[0, 0] * T[2, 1]
    cz = T[0, 0] * T[1, 1] - T[1, 0] * T[0, 1]
    if cx * T[0, 2] + cy * T[1, 2] + cz * T[2, 2] < 0.0:
        return False
    return T[3, 0] == 0.0 and T[3, 1] == 0.0 and T[3, 2] == 0.0 and T[3, 3] == 1.0


# --------------------------------------------------------------------------------------------
# The warm path and the chain.
# --------------------------------------------------------------------------------------------

@_kernel
def warm_solve(params, F, T, seed, q, out):
    """
    Warm-start like ``RobotModel._ik_local``: follow the seed's branch to the nearest root.

    :param F: ndarray (4, 4), the flange pose of ``T`` (``RobotModel._flange_pose``; numpy
        makes it, so the kernels see the very floats the Python path sees).
    :param T: ndarray (4, 4), a rigid tool pose (m). :param seed: ndarray (6,), finite (rad).
    :param q: ndarray (6,), filled with the solution (rad) unless NO_RESULT.
    :param out: ndarray (4,), filled with (iterations, position error (m), orientation error
        (rad), step (rad): the largest joint move from the seed).
    :return: NO_RESULT, VERIFIED (FK-verified, within limits, not certified nearest) or
        CERTIFIED (also proven the nearest solution, see ``locally_unique``).
    """
    return _warm_solve(params, F, T, seed, q, out, np.empty(6), np.empty(12))


@_kernel
def _warm_solve(params, F, T, seed, q, out, theta, P):
    """:func:`warm_solve` with its scratch arrays ``theta`` (6,) and ``P`` (12,) given."""
    if params[_I_SPHERICAL] != 0.0:
        return NO_RESULT
    for j in range(6):
        theta[j] = params[_I_SIGN + j] * seed[j] + params[_I_SHIFT + j]
    shoulder, elbow = arm_branch(params, theta[1], theta[2])
    flange_floats(params, F, P)
    return warm_branch(params, T, seed, q, out, theta, P, shoulder, elbow)


@_kernel
def warm_branch(params, T, seed, q, out, theta, P, shoulder, elbow):
    """
    :func:`_warm_solve` on the branch (shoulder, elbow), whatever the seed's own branch.

    :param P: ndarray (12,), the flange pose floats. :param theta: ndarray (6,), scratch.
    """
    t6, f, iterations, slope, terms = _local_solve(params, P, params[_I_SIGN + 5] * seed[5]
                                                   + params[_I_SHIFT + 5], shoulder, elbow,
                                                   _LOCAL_ITERATIONS)
    if not abs(f) <= _WARM_F_TOL:
        return NO_RESULT
    f, K = terms_angles(params, terms, t6, theta)
    if not -1.0 <= K <= 1.0:
        return NO_RESULT
    step = 0.0
    for j in range(6):
        lo, hi = params[_I_LO + j], params[_I_HI + j]
        v = params[_I_SIGN + j] * (theta[j] - params[_I_SHIFT + j])
        v += TWO_PI * np.rint((seed[j] - v) / TWO_PI)    # the winding nearest the seed
        if v < lo:
            v += TWO_PI
        elif v > hi:
            v -= TWO_PI
        if not lo <= v <= hi:
            return NO_RESULT
        step = max(step, abs(v - seed[j]))
        q[j] = v
    pe, oe = fk_residual(params, q, T)
    tol = params[_I_TOL]
    if not (pe <= tol and oe <= tol):
        return NO_RESULT
    if pe + oe > REFINE_ABOVE:
        pe, oe, step = _refine_within_limits(params, P, T, q, seed, pe, oe, step)
    out[0], out[1], out[2], out[3] = iterations, pe, oe, step
    if step <= params[_I_WARM_RADIUS] and locally_unique(params, P, t6, shoulder, elbow, K,
                                                         step, slope):
        return CERTIFIED
    return VERIFIED


@_kernel
def path_chain(params, Fs, Ts, start, prev, max_step, Q, ok):
    """
    Run the ``ik_path`` chain from pose ``start`` while every pose is certified warm.

    Pose i is solved from ``prev`` (the last good solution, updated in place): a certified
    warm answer within ``max_step`` (rad; inf for none) is taken (Q[i], ok[i] = True); a
    certified one that moves further fails that pose (``ik()``'s 'no_continuous'); a pose
    that is not rigid fails (``ik()``'s 'invalid_pose'). Any other pose is ``ik()``'s to
    decide: the chain stops there.

    :param Fs: ndarray (N, 4, 4), the flange poses of ``Ts`` (N, 4, 4).
    :param Q: ndarray (N, 6), ``ok``: bool ndarray (N,), filled in.
    :return: the index of the first pose the caller must solve with ``ik()`` (N when none).
    """
    n = Ts.shape[0]
    q, out, theta, P = np.empty(6), np.empty(4), np.empty(6), np.empty(12)
    i = start
    while i < n:
        if is_rigid(Ts[i]):
            code = _warm_solve(params, Fs[i], Ts[i], prev, q, out, theta, P)
            if code != CERTIFIED:
                return i
            if out[3] <= max_step:
                for j in range(6):
                    Q[i, j] = q[j]
                    prev[j] = q[j]
                ok[i] = True
        i += 1
    return n


# --------------------------------------------------------------------------------------------
# Compilation ahead of use.
# --------------------------------------------------------------------------------------------

#: What :func:`warm_up` can load: each name is a ``RobotModel`` method (``ik`` warm and cold),
#: and 'fallback' the kernels the numpy enumeration calls on a pose the compiled one hands
#: off (a continuum, a spherical wrist).
WARM_UP_CALLS = ('ik', 'ik_all', 'ik_all_many', 'ik_path', 'plan_path', 'fallback')


def warm_up(model=None, calls=WARM_UP_CALLS, layouts=True):
    """
    Compile (or load from the cache) the kernels for the argument types the model passes.

    Loading is not free either: about 0.5 s for numba's first kernel in a process, then
    about 0.1 s per compiled entry point. A process that uses a few calls names them.

    :param model: a RobotModel, or None for the built-in MA1400.
    :param calls: the names of :data:`WARM_UP_CALLS` to load.
    :param layouts: also the array types other than C-contiguous and writable that a caller
        may pass (Fortran order, strided views, read-only): True for a library process,
        False where every array is the caller's own C array (the node).
    :return: float, seconds spent.
    """
    t = time.perf_counter()
    unknown = sorted(set(calls) - set(WARM_UP_CALLS))
    if unknown:
        raise ValueError('warm_up: unknown calls %s; the calls are %s'
                         % (unknown, ', '.join(WARM_UP_CALLS)))
    if model is None:
        from .model import RobotModel
        model = RobotModel.ma1400()
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    T = model.fk(q)
    Ts = np.ascontiguousarray(model.fk(q + np.linspace(0.0, 0.01, 4)[:, None]))
    poses = [T]
    if layouts:
        # The layouts a caller's pose may come in: C, Fortran, a strided view, read-only.
        frozen = T.copy()
        frozen.flags.writeable = False
        poses += [np.asfortranarray(T), np.stack([T, T], axis=-1)[..., 0], frozen]
    for pose in poses:
        if 'ik' in calls:
            model.ik(pose, q + 0.01)
            model.ik(pose)                              # cold: the compiled enumeration
        if 'ik_all' in calls:
            model.ik_all(pose)
            model.ik_all(pose, q, within_limits=False)
    if 'ik' in calls and layouts:
        model.ik(T, np.stack([q + 0.01, q], axis=-1)[:, 0])      # a strided seed (a view)
    if 'ik_all_many' in calls:
        model.ik_all_many(Ts)
    if 'ik_path' in calls:
        model.ik_path(Ts, q)
    if 'plan_path' in calls:
        model.plan_path(Ts, q, max_step=0.1)
    if 'fallback' in calls:
        P = np.empty(12)
        flange_floats(model._kernel_params, model._flange_pose(T), P)
        branch_slope(model._kernel_params, P, 0.1, 1.0, 1.0)
        # As the numpy enumeration calls it.
        refine(model._kernel_params, P, np.ascontiguousarray(T), q + 1e-6, 1.0, 1.0,
               REFINE_MOVE)
        from .stretch_on_axis import MAX_ROWS, stretch_axis_rows
        stretch_axis_rows(model._kernel_params, P, np.ascontiguousarray(T),
                          np.empty((MAX_ROWS, 6)), np.empty((MAX_ROWS, 2)), 0)
    return time.perf_counter() - t


@contextlib.contextmanager
def blas_probe_skipped():
    """
    Within this block, numba's first kernel load does not import ``scipy.linalg``.

    At the first kernel load of a process numba imports its numpy implementations, and one
    of them imports ``scipy.linalg`` (0.1-0.4 s, where scipy is installed) only to learn
    whether ``np.dot`` may use a BLAS. The kernels use none. This is for a process that
    compiles nothing else (the node): in another, numba's ``np.dot`` would then stay
    unavailable to the process's own kernels. It does nothing where ``scipy.linalg`` is
    imported already.
    """
    hide = 'scipy.linalg' not in sys.modules
    if hide:
        sys.modules['scipy.linalg'] = None    # its import raises ImportError: "no BLAS"
    try:
        yield
    finally:
        if hide and sys.modules.get('scipy.linalg', 0) is None:
            del sys.modules['scipy.linalg']


def main(argv=None):
    """Command line: ``--compile`` fills the cache for both built-in arms and says how long."""
    argv = sys.argv[1:] if argv is None else argv
    if argv != ['--compile']:
        print('usage: python -m ma1400_ik.kinematics --compile', file=sys.stderr)
        return 2
    if not JIT:
        print('[kernels] not compiled (MA1400_IK_NO_JIT=1 or numba missing): plain Python')
        return 0
    from .model import RobotModel
    t = time.perf_counter()
    for name in ('ma1400', 'wu2015'):
        warm_up(RobotModel.builtin(name))
    print('[kernels] numba kernels of %s compiled (or loaded from the cache) in %.1f s; '
          'cache: %s' % (os.path.dirname(os.path.abspath(__file__)), time.perf_counter() - t,
                         CACHE_DIR))
    return 0
