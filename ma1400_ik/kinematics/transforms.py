"""
Rigid-transform helpers shared by the core, the node and the tools.

Conventions (used everywhere in the package):

- ``T_a_b``: pose of frame ``b`` expressed in frame ``a``, shape (4, 4), metres.
- ``R``: rotation matrix, shape (3, 3); ``p``: position, shape (3,), metres.
- ``quat_xyzw``: unit quaternion in ROS order (x, y, z, w).
- Angles in radians unless a name ends in ``_deg``.
"""

import math

import numpy as np

#: A rotation is accepted as rigid when ``R^T R`` is the identity to this tolerance.
RIGID_TOLERANCE = 1e-6


def quat_xyzw_to_matrix(quat_xyzw):
    """
    Convert a unit quaternion to a rotation matrix.

    :param quat_xyzw: array-like, shape (4,), ROS order (x, y, z, w); must be unit length.
    :return: ndarray, shape (3, 3).
    """
    x, y, z, w = (float(c) for c in quat_xyzw)
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def pose_matrix(xyz, quat_xyzw):
    """
    Build the transform of a position and a unit quaternion in one step (the per-message path).

    :param xyz: 3 floats, metres. :param quat_xyzw: 4 floats, ROS order, unit length.
    :return: ndarray, shape (4, 4).
    """
    x, y, z, w = quat_xyzw
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w), xyz[0]],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w), xyz[1]],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y), xyz[2]],
        [0.0, 0.0, 0.0, 1.0],
    ], dtype=float)


def matrix_to_quat_xyzw(R):
    """
    Convert a rotation matrix to a unit quaternion with w >= 0.

    :param R: array-like, shape (3, 3), a rotation matrix.
    :return: ndarray, shape (4,), ROS order (x, y, z, w).
    """
    R = np.asarray(R, dtype=float)
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4, (R[1, 0] - R[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0.0 else q


def rpy_to_matrix(roll, pitch, yaw):
    """
    Rotation from fixed-axis roll, pitch, yaw (radians): ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    :return: ndarray, shape (3, 3).
    """
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def matrix_to_rpy(R):
    """
    Fixed-axis roll, pitch, yaw (radians) of a rotation, the inverse of :func:`rpy_to_matrix`.

    :param R: array-like, shape (3, 3).
    :return: tuple (roll, pitch, yaw).
    """
    R = np.asarray(R, dtype=float)
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def make_transform(p, R):
    """
    Build a homogeneous transform.

    :param p: array-like, shape (3,), metres.
    :param R: array-like, shape (3, 3).
    :return: ndarray, shape (4, 4).
    """
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def invert_transform(T):
    """
    Invert a rigid transform without a general matrix inverse.

    :param T: array-like, shape (4, 4).
    :return: ndarray, shape (4, 4).
    """
    T = np.asarray(T, dtype=float)
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def rigid_problem(T):
    """
    Say what, if anything, keeps ``T`` from being a finite rigid transform.

    Plain Python on purpose: this runs before every solve.

    :param T: ndarray, shape (4, 4).
    :return: None when ``T`` is rigid, else a sentence naming the problem.
    """
    m = T.tolist()
    if not all(math.isfinite(v) for row in m for v in row):
        return 'the pose contains NaN or infinite values'
    c0 = (m[0][0], m[1][0], m[2][0])
    c1 = (m[0][1], m[1][1], m[2][1])
    c2 = (m[0][2], m[1][2], m[2][2])
    largest = max(abs(v) for v in c0 + c1 + c2)
    if largest > 1.0 + RIGID_TOLERANCE:
        return 'the rotation is not orthonormal (an entry has magnitude %.3g > 1)' % largest

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    deviation = max(abs(dot(c0, c0) - 1.0), abs(dot(c1, c1) - 1.0), abs(dot(c2, c2) - 1.0),
                    abs(dot(c0, c1)), abs(dot(c0, c2)), abs(dot(c1, c2)))
    if deviation > RIGID_TOLERANCE:
        return ('the rotation is not orthonormal (|R^T R - I| = %.3g > %.0e)'
                % (deviation, RIGID_TOLERANCE))
    cross = (c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2],
             c0[0] * c1[1] - c0[1] * c1[0])
    if dot(cross, c2) < 0.0:
        return 'the rotation is a reflection (det R < 0)'
    if m[3] != [0.0, 0.0, 0.0, 1.0]:
        return 'the last row of the pose is not (0, 0, 0, 1)'
    return None


def rigid_mask(Ts):
    """
    Tell per pose whether :func:`rigid_problem` would accept it, for many poses at once.

    :param Ts: ndarray, shape (N, 4, 4).
    :return: bool ndarray, shape (N,); the same tests and tolerance as ``rigid_problem``.
    """
    with np.errstate(invalid='ignore', over='ignore'):
        finite = np.all(np.isfinite(Ts.reshape(-1, 16)), axis=1)
        R = np.where(finite[:, None, None], Ts[:, :3, :3], 0.0)
        gram = np.swapaxes(R, 1, 2) @ R
        deviation = np.max(np.abs(gram - np.eye(3)).reshape(-1, 9), axis=1)
        det = np.einsum('ni,ni->n', np.cross(R[:, :, 0], R[:, :, 1]), R[:, :, 2])
        last = np.all(Ts[:, 3, :] == np.array([0.0, 0.0, 0.0, 1.0]), axis=1)
        return (finite & (np.max(np.abs(R).reshape(-1, 9), axis=1) <= 1.0 + RIGID_TOLERANCE)
                & (deviation <= RIGID_TOLERANCE) & (det >= 0.0) & last)


def pose_errors(T_a, T_b):
    """
    Distance between two poses.

    :param T_a: ndarray, shape (..., 4, 4).
    :param T_b: ndarray, shape (..., 4, 4) or (4, 4).
    :return: (position_error, orientation_error): ndarrays of shape (...), metres and
        radians (the angle of ``R_a^T R_b``, accurate near zero).
    """
    dp = np.linalg.norm(T_a[..., :3, 3] - T_b[..., :3, 3], axis=-1)
    Rd = np.swapaxes(T_a[..., :3, :3], -1, -2) @ T_b[..., :3, :3]
    skew = np.stack([Rd[..., 2, 1] - Rd[..., 1, 2],
                     Rd[..., 0, 2] - Rd[..., 2, 0],
                     Rd[..., 1, 0] - Rd[..., 0, 1]], axis=-1)
    sin_angle = 0.5 * np.linalg.norm(skew, axis=-1)
    cos_angle = 0.5 * (Rd[..., 0, 0] + Rd[..., 1, 1] + Rd[..., 2, 2] - 1.0)
    return dp, np.arctan2(sin_angle, cos_angle)


def wrap_angle(x):
    """Angles (rad, any shape) wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - x, 2.0 * np.pi)
