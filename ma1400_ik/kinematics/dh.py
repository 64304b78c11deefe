"""
Standard (distal) Denavit-Hartenberg chains: ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.

``theta`` here is always the DH angle, i.e. the joint value already mapped through the
robot's sign/offset convention and the table's ``theta_offset`` (see ``RobotModel``).
Lengths in metres, angles in radians.
"""

import math

import numpy as np


class DHTable:
    """
    A six-row standard DH table.

    :param a: array-like, shape (6,), link lengths a_i (m).
    :param alpha: array-like, shape (6,), link twists alpha_i (rad).
    :param d: array-like, shape (6,), link offsets d_i (m).
    :param theta_offset: array-like, shape (6,), added to each joint angle (rad).
    """

    def __init__(self, a, alpha, d, theta_offset):
        self.a = _vector6('a', a)
        self.alpha = _vector6('alpha', alpha)
        self.d = _vector6('d', d)
        self.theta_offset = _vector6('theta_offset', theta_offset)
        self._ca = np.cos(self.alpha)
        self._sa = np.sin(self.alpha)
        # Exact zeros for the twists that are multiples of 90 degrees keep FK free of 1e-17 noise.
        self._ca[np.abs(self._ca) < 1e-15] = 0.0
        self._sa[np.abs(self._sa) < 1e-15] = 0.0
        self._rows = [(float(self.a[i]), float(self.d[i]), float(self._ca[i]),
                       float(self._sa[i])) for i in range(6)]

    def fk(self, theta):
        """
        Flange pose for DH angles.

        :param theta: ndarray, shape (6,) or (N, 6), DH angles (rad).
        :return: ndarray, shape (4, 4) or (N, 4, 4): ``T_base_flange`` (m).
        """
        theta = np.asarray(theta, dtype=float)
        batch = theta.reshape(-1, 6)
        n = batch.shape[0]
        ct, st = np.cos(batch), np.sin(batch)
        A = np.zeros((n, 6, 4, 4))
        A[..., 0, 0] = ct
        A[..., 0, 1] = -st * self._ca
        A[..., 0, 2] = st * self._sa
        A[..., 0, 3] = self.a * ct
        A[..., 1, 0] = st
        A[..., 1, 1] = ct * self._ca
        A[..., 1, 2] = -ct * self._sa
        A[..., 1, 3] = self.a * st
        A[..., 2, 1] = self._sa
        A[..., 2, 2] = self._ca
        A[..., 2, 3] = self.d
        A[..., 3, 3] = 1.0
        T = A[:, 0]
        for i in range(1, 6):
            T = T @ A[:, i]
        return T[0] if theta.ndim == 1 else T

    def fk_list(self, theta):
        """
        Flange pose for one DH configuration, in plain Python (fast for single calls).

        :param theta: sequence of 6 floats, DH angles (rad).
        :return: list of 12 floats: rotation rows then position,
            ``[r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz]``.
        """
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        px = py = pz = 0.0
        for (a, d, ca, sa), th in zip(self._rows, theta):
            ct, st = math.cos(th), math.sin(th)
            # Columns of A_i's rotation: x = (ct, st, 0), y = (-st ca, ct ca, sa),
            # z = (st sa, -ct sa, ca); translation (a ct, a st, d).
            yx, yy, zx, zy = -st * ca, ct * ca, st * sa, -ct * sa
            px, py, pz = (px + r00 * a * ct + r01 * a * st + r02 * d,
                          py + r10 * a * ct + r11 * a * st + r12 * d,
                          pz + r20 * a * ct + r21 * a * st + r22 * d)
            r00, r01, r02 = (r00 * ct + r01 * st, r00 * yx + r01 * yy + r02 * sa,
                             r00 * zx + r01 * zy + r02 * ca)
            r10, r11, r12 = (r10 * ct + r11 * st, r10 * yx + r11 * yy + r12 * sa,
                             r10 * zx + r11 * zy + r12 * ca)
            r20, r21, r22 = (r20 * ct + r21 * st, r20 * yx + r21 * yy + r22 * sa,
                             r20 * zx + r21 * zy + r22 * ca)
        return [r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz]


def _vector6(name, values):
    v = np.asarray(values, dtype=float)
    if v.shape != (6,):
        raise ValueError('DH column %r must have 6 entries, got shape %s' % (name, v.shape))
    if not np.all(np.isfinite(v)):
        raise ValueError('DH column %r contains NaN or infinite values: %s' % (name, v.tolist()))
    return v
