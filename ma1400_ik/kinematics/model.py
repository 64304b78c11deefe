"""
``RobotModel``: the MA1400 (or any arm of its geometry family) with FK and every IK entry point.

Names used throughout (see also ``transforms``):

- ``q``: joint values, shape (6,) or (N, 6), radians, in the controller's convention.
- ``theta``: DH angles, ``theta = joint_sign * q + joint_offset + theta_offset``.
- ``T``: the tool pose in the base frame, shape (4, 4) or (N, 4, 4), metres:
  ``T = T_base_dh @ fk_dh(theta) @ T_flange_tool``.
"""

import math

import numpy as np

from . import branch, enumeration, kernels, offset_wrist, paper, stretch_on_axis, warm
from .config import parameters_from_yaml
from .dh import DHTable
from .parameters import check_value, DEFAULTS, PARAMETERS, validate_parameters
from .result import IKResult
from .robots import BUILTIN
from .transforms import invert_transform, make_transform, pose_errors, quat_xyzw_to_matrix
from .transforms import rigid_mask, rigid_problem, wrap_angle as _wrap

TWO_PI = 2.0 * math.pi
#: Default FK acceptance: a solution is returned only when its residual is below this,
#: in metres (position) and in radians (orientation).
DEFAULT_TOLERANCE = PARAMETERS['solver.tolerance'].default
#: Two solutions closer than this (rad, every joint) are the same solution: a thousandth of
#: a millimetre at a metre's reach, far below any arm's repeatability (the MA1400's is
#: +-0.08 mm). Near a double root a pose exact to rounding pins the joints no better.
DUPLICATE_TOLERANCE = 1e-6
#: Rows up to this far apart (rad) are also one solution when the midpoint between them
#: solves the pose as well as they do, to within MERGE_NOISE (m + rad): see
#: _verified_solutions. This ties the deduplication to the conditioning at the root.
MERGE_RADIUS = 1e-4
MERGE_NOISE = 1e-14
#: Limits are widened by this much (rad) so a solution exactly on a limit is kept.
LIMIT_SLACK = 1e-9
#: ik_path solves blocks of this many poses at once, doubling while the path stays smooth.
_BLOCK_MIN, _BLOCK_MAX = 8, 256
#: ik_all_many's first output buffer holds this many rows per pose (it grows when full).
_MANY_ROWS_PER_POSE = 8

# The family the solver supports: alpha in degrees, and the entries that must be zero.
_ALPHA_DEG = (-90.0, 0.0, -90.0, 90.0, -90.0, 0.0)
_ZERO_ENTRIES = (('a', 3), ('a', 5), ('d', 1), ('d', 2), ('d', 4))


class RobotModel:
    """
    A 6R arm of the MA1400's geometry family, with limits, joint convention, tool and base.

    Build it with :meth:`ma1400`, :meth:`from_yaml` or :meth:`from_parameters`.

    :param dh: ``DHTable`` of the arm.
    :param joint_names: six strings.
    :param qlim: array-like, shape (6, 2), lower and upper joint limits (rad).
    :param joint_sign: array-like, shape (6,), +-1 per joint.
    :param joint_offset: array-like, shape (6,), rad.
    :param T_flange_tool: array-like, shape (4, 4), the tool point in the flange frame.
    :param T_base_dh: array-like, shape (4, 4), the DH base frame in the base frame.
    :param home: array-like, shape (6,), the cold-start reference pose (rad).
    :param tolerance: float, FK acceptance of every returned solution (m and rad).
    """

    def __init__(self, dh, joint_names, qlim, joint_sign=None, joint_offset=None,
                 T_flange_tool=None, T_base_dh=None, home=None, tolerance=DEFAULT_TOLERANCE):
        self.dh = dh
        self.geometry = _geometry_of(dh)
        self.joint_names = [str(n) for n in joint_names]
        if len(self.joint_names) != 6 or len(set(self.joint_names)) != 6:
            raise ValueError('joint_names must be 6 distinct names, got %r' % (joint_names,))
        self.qlim = np.array(qlim, dtype=float)
        if self.qlim.shape != (6, 2):
            raise ValueError('qlim must have shape (6, 2), got %s' % (self.qlim.shape,))
        bad = np.flatnonzero(~(self.qlim[:, 0] <= self.qlim[:, 1]))
        if bad.size:
            raise ValueError('joint limits of %s have lower > upper (or NaN)'
                             % self.joint_names[bad[0]])
        self.joint_sign = _vector('joint_sign', np.ones(6) if joint_sign is None else joint_sign)
        if not np.all(np.abs(self.joint_sign) == 1.0):
            raise ValueError('joint_sign entries must be +1 or -1, got %s'
                             % self.joint_sign.tolist())
        self.joint_offset = _vector('joint_offset',
                                    np.zeros(6) if joint_offset is None else joint_offset)
        self.T_flange_tool = _transform('T_flange_tool', T_flange_tool)
        self.T_base_dh = _transform('T_base_dh', T_base_dh)
        self._T_tool_flange = invert_transform(self.T_flange_tool)
        self._T_dh_base = invert_transform(self.T_base_dh)
        self._plain = (np.array_equal(self.T_flange_tool, np.eye(4))
                       and np.array_equal(self.T_base_dh, np.eye(4)))
        self.home = _vector('home', np.zeros(6) if home is None else home)
        self.tolerance = check_value(PARAMETERS['solver.tolerance'], tolerance)
        self._theta_shift = self.joint_offset + self.dh.theta_offset
        self._sign_list = self.joint_sign.tolist()
        self._shift_list = self._theta_shift.tolist()
        self._lo_list = (self.qlim[:, 0] - LIMIT_SLACK).tolist()
        self._hi_list = (self.qlim[:, 1] + LIMIT_SLACK).tolist()
        self._kernel_params = kernels.pack_model(self, warm.WARM_RADIUS, warm.CERT_SLACK,
                                                 warm.SAMPLE_EXTRA, warm.LINEAR_TOL,
                                                 warm.SAMPLE_FRACTIONS)

    # ---------------------------------------------------------------------------- builders

    @classmethod
    def ma1400(cls):
        """
        Build the real Yaskawa MA1400 in its ROS driver's joint convention (the defaults).

        Geometry, limits and convention with their sources: ``robots.MA1400``.
        """
        return cls.from_parameters(DEFAULTS)

    @classmethod
    def wu2015(cls):
        """
        Build the arm of the 2015 paper (its Table I) in the paper's joint convention.

        The paper's cases, sweeps and figures use it; see ``robots.WU2015``.
        """
        return cls.builtin('wu2015')

    @classmethod
    def builtin(cls, name):
        """
        Build a built-in arm by name: 'ma1400' or 'wu2015' (``robots.BUILTIN``).

        :raises ValueError: for another name.
        """
        if name not in BUILTIN:
            raise ValueError('unknown built-in robot %r (known: %s)'
                             % (name, ', '.join(sorted(BUILTIN))))
        return cls.from_parameters(dict(BUILTIN[name]))

    @classmethod
    def from_yaml(cls, path):
        """
        Load the node's own parameter file (``ma1400_ik: ros__parameters: ...``).

        :raises ValueError: naming the file and the offending entry.
        """
        return cls.from_parameters(parameters_from_yaml(path))

    @classmethod
    def from_parameters(cls, params):
        """
        Build from a flat dict of dotted parameter names (the ROS parameters of the node).

        Missing entries take the defaults; see ``parameters.PARAMETERS`` for the names.
        """
        p = validate_parameters(params)
        dh = DHTable(p['dh.a'], p['dh.alpha'], p['dh.d'], p['dh.theta_offset'])
        qlim = np.stack([p['joint_limits.lower'], p['joint_limits.upper']], axis=-1)
        tool = make_transform(p['tool.xyz'], quat_xyzw_to_matrix(p['tool.quat_xyzw']))
        base = make_transform(p['base.xyz'], quat_xyzw_to_matrix(p['base.quat_xyzw']))
        return cls(dh, p['joint_names'], qlim, p['joint_sign'], p['joint_offset'],
                   tool, base, p['home'], p['solver.tolerance'])

    # ---------------------------------------------------------------------------- FK

    def fk(self, q):
        """
        Tool pose for joint values.

        :param q: array-like, shape (6,) or (N, 6), rad.
        :return: ndarray, shape (4, 4) or (N, 4, 4), metres.
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (6,) or q.ndim not in (1, 2):
            raise ValueError('q must have shape (6,) or (N, 6), got %s' % (q.shape,))
        T = self.dh.fk(self.joint_sign * q + self._theta_shift)
        if self._plain:
            return T
        return self.T_base_dh @ T @ self.T_flange_tool

    def q_to_theta(self, q):
        """DH angles (rad) of joint values ``q`` (rad), any leading shape."""
        return self.joint_sign * np.asarray(q, dtype=float) + self._theta_shift

    def theta_to_q(self, theta):
        """Joint values (rad) of DH angles, wrapped to (-pi, pi]."""
        return _wrap(self.joint_sign * (np.asarray(theta, dtype=float) - self._theta_shift))

    def within_limits(self, q):
        """Tell per row whether every joint of ``q`` ((6,) or (N, 6)) is within its limits."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.qlim[:, 0] - LIMIT_SLACK) & (q <= self.qlim[:, 1] + LIMIT_SLACK),
                      axis=-1)

    # ---------------------------------------------------------------------------- IK

    def ik_all(self, T, seed=None, within_limits=True):
        """
        Every IK solution of a tool pose, nearest to ``seed`` (or ``home``) first.

        :param T: array-like, shape (4, 4), metres.
        :param seed: array-like, shape (6,), rad, or None (use ``home``).
        :param within_limits: keep only solutions within the joint limits and add every
            2 pi winding that fits them; False returns each solution once, wrapped to
            (-pi, pi].
        :return: ndarray, shape (k, 6), rad; k = 0 when unreachable, when the pose is invalid
            and when the seed is not finite (nothing is ordered from a NaN seed). Each row is
            FK-verified to ``tolerance`` (m and rad).
        """
        T = _pose('T', T)
        ref = self.home if seed is None else _seed(seed)
        if kernels.ENABLED:
            T = _kernel_array(T)
            ref = _kernel_array(ref)
            if not kernels.is_rigid(T) or _not_finite(ref):
                return np.zeros((0, 6))
            F = T if self._plain else np.ascontiguousarray(self._flange_pose(T))
            # The batch kernel on a batch of one: one compiled entry point for both calls
            # (each one the node loads at start costs it about 0.1 s).
            counts = np.zeros(1, dtype=np.int64)
            rows = 64
            while True:
                Q = np.empty((rows, 6))
                done, n = enumeration.ik_all_batch(
                    self._kernel_params, F[None], T[None], 0, ref, within_limits, Q,
                    np.empty(rows, dtype=np.int64), 0, counts, DUPLICATE_TOLERANCE,
                    MERGE_RADIUS, MERGE_NOISE)
                if done == 1:
                    break
                rows *= 4
            if counts[0] != enumeration.HANDOFF:
                return Q[:n]
        elif rigid_problem(T) is not None or _not_finite(ref):
            return np.zeros((0, 6))
        Q = self._verified_solutions(T)[0]
        if within_limits:
            Q = self._windings_within_limits(Q)
            dist = np.max(np.abs(Q - ref), axis=-1)
        else:
            dist = np.max(np.abs(_wrap(Q - ref)), axis=-1)
        return Q[np.argsort(dist, kind='stable')]

    def ik_all_many(self, Ts, seed=None, within_limits=True):
        """
        :meth:`ik_all` of many poses in one call, for reachability studies.

        :param Ts: array-like, shape (N, 4, 4), tool poses (m).
        :param seed: array-like, shape (6,), rad, or None (``home``): each pose's rows are
            ordered by their distance from it, as :meth:`ik_all` orders them.
        :param within_limits: as :meth:`ik_all`.
        :return: (Q, counts): ndarray (M, 6) of every pose's rows, pose by pose (rad), and
            int ndarray (N,) of each pose's row count; ``np.split(Q, np.cumsum(counts)[:-1])``
            gives ``[ik_all(T, seed, within_limits) for T in Ts]``.
        """
        Ts = np.asarray(Ts, dtype=float)
        if Ts.ndim != 3 or Ts.shape[1:] != (4, 4):
            raise ValueError('Ts must have shape (N, 4, 4), got %s' % (Ts.shape,))
        ref = self.home if seed is None else _seed(seed)
        N = Ts.shape[0]
        if N == 0 or _not_finite(ref):
            return np.zeros((0, 6)), np.zeros(N, dtype=np.int64)
        if not kernels.ENABLED:
            rows = [self.ik_all(T, ref, within_limits) for T in Ts]
            return (np.concatenate(rows), np.array([r.shape[0] for r in rows], dtype=np.int64))
        Ts, ref = _kernel_array(Ts), _kernel_array(ref)
        Fs = Ts if self._plain else np.ascontiguousarray(self._flange_pose(Ts))
        counts = np.zeros(N, dtype=np.int64)
        Q = np.empty((_MANY_ROWS_PER_POSE * N + 64, 6))
        index = np.empty(Q.shape[0], dtype=np.int64)
        start, n = 0, 0
        while True:
            start, n = enumeration.ik_all_batch(
                self._kernel_params, Fs, Ts, start, ref, within_limits, Q, index, n, counts,
                DUPLICATE_TOLERANCE, MERGE_RADIUS, MERGE_NOISE)
            if start == N:
                break
            Q = np.concatenate([Q, np.empty_like(Q)])          # full: grow and go on
            index = np.concatenate([index, np.empty_like(index)])
        Q, index = Q[:n], index[:n]
        handoff = np.flatnonzero(counts == enumeration.HANDOFF)
        if handoff.size:
            # Poses the compiled enumeration leaves to offset_wrist: solved one by one and
            # put back in pose order.
            extra = [self.ik_all(Ts[i], ref, within_limits) for i in handoff]
            counts[handoff] = [e.shape[0] for e in extra]
            Q = np.concatenate([Q] + extra)
            index = np.concatenate([index, np.repeat(handoff, counts[handoff])])
            Q = Q[np.argsort(index, kind='stable')]
        return Q, counts

    def ik(self, T, seed=None, method='robust', max_step=None):
        """
        Solve for the solution nearest ``seed`` (largest single-joint move), within limits.

        :param T: array-like, shape (4, 4), the tool pose (m).
        :param seed: array-like, shape (6,), rad, or None for a cold start (nearest to
            ``home``).
        :param method: 'robust' (default, exact everywhere) or 'paper' (the paper's
            Steps 1-6, for comparison).
        :param max_step: float (rad) or None: refuse with 'no_continuous' rather than move
            any joint further than this from the seed.
        :return: IKResult.
        """
        T = _pose('T', T)
        seed_q = None if seed is None else _seed(seed)
        _check_max_step(max_step)
        if method not in ('robust', 'paper'):
            raise ValueError("method must be 'robust' or 'paper', got %r" % (method,))
        if kernels.ENABLED and seed_q is not None and method == 'robust':
            # The streaming case in one compiled call: the checks below, the warm solve and
            # its certificate. A pose or seed it refuses falls through to the checks' reasons.
            code, local, step = self._ik_local_kernel(T, seed_q)
            if code == kernels.CERTIFIED:
                return self._check_step(local, seed_q, max_step, step)
            if code >= kernels.NO_RESULT:
                return self._ik_enumerated(T, seed_q, local, max_step)
        problem = None if kernels.ENABLED and kernels.is_rigid(T) else rigid_problem(T)
        if problem is not None:
            return IKResult.failure('invalid_pose', 'Invalid target pose: %s.' % problem)
        if seed_q is not None and _not_finite(seed_q):
            return IKResult.failure('invalid_seed', 'The seed must be finite (rad), got %s.'
                                    % seed_q.tolist())
        if method == 'paper':
            return paper.ik(self, T, seed_q)
        local = None
        if seed_q is not None:
            local, certified = self._ik_local(T, seed_q)
            if certified:
                return self._check_step(local, seed_q, max_step)
        return self._ik_enumerated(T, seed_q, local, max_step)

    def _ik_enumerated(self, T, seed_q, local, max_step):
        """
        Finish :meth:`ik` where the warm answer (``local``, or None) is not certified nearest.

        The nearest of every solution within the limits, ``local`` among them; the member
        nearest the seed where the solutions form a continuum.
        """
        ref = self.home if seed_q is None else seed_q
        if kernels.ENABLED:
            result = self._ik_enumerated_kernel(T, ref, local)
            if result is not None and not result.success:
                return result
            if result is not None:
                return self._check_step(result, seed_q, max_step)
        Q, branches, pos_err, ori_err = self._verified_solutions(T)
        enumerated = Q.shape[0]
        if local is not None:
            # Verified but not certified nearest: it competes with the enumeration.
            Q = np.concatenate([Q, local.q[None]])
        if Q.shape[0] == 0:
            return IKResult.failure('unreachable', 'The target pose is out of reach: no joint '
                                    'configuration reaches it.')
        Qw = self._windings_within_limits(Q)
        if Qw.shape[0] == 0:
            return IKResult.failure('joint_limits', '%d solution(s) reach the target, but none '
                                    'is within the joint limits.' % Q.shape[0])
        best = Qw[int(np.argmin(np.max(np.abs(Qw - ref), axis=-1)))]
        message = 'Solved by enumerating all %d solutions.' % enumerated
        member = self._nearest_continuum_member(T, Q, best, ref)
        if member is not None:
            best = member
            message = ('The solutions form a continuum (theta1 and theta6 turn together about '
                       'axis 1); this is its member nearest the seed.')
        T_best = self.fk(best)
        pe, oe = pose_errors(T_best, T)
        result = IKResult(True, best, 'success', 0, float(pe), float(oe), message,
                          self.branch_of(best))
        return self._check_step(result, seed_q, max_step)

    def ik_path(self, Ts, seed, max_step=None):
        """
        Warm-started IK along a trajectory: pose i is solved from solution i - 1.

        :param Ts: array-like, shape (N, 4, 4), tool poses (m).
        :param seed: array-like, shape (6,), rad: the configuration before pose 0.
        :param max_step: float (rad) or None: a pose whose nearest solution moves a joint
            further than this from the previous one fails (the chain never jumps branch
            silently).
        :return: (Q, ok): ndarray (N, 6) of joint values (rad; NaN where not ok) and bool
            ndarray (N,). After a failure the chain continues from the last good solution; a
            seed that is not finite solves nothing (every ``ok`` is False).
        """
        Ts = np.asarray(Ts, dtype=float)
        if Ts.ndim != 3 or Ts.shape[1:] != (4, 4):
            raise ValueError('Ts must have shape (N, 4, 4), got %s' % (Ts.shape,))
        prev = _seed(seed)
        Q = np.full((Ts.shape[0], 6), np.nan)
        ok = np.zeros(Ts.shape[0], dtype=bool)
        _check_max_step(max_step)
        n = 0 if _not_finite(prev) else Ts.shape[0]
        if kernels.ENABLED and not self.geometry.spherical:
            return self._ik_path_kernel(Ts, prev, n, max_step, Q, ok)
        rigid = rigid_mask(Ts) if n else np.zeros(0, dtype=bool)
        i, block, rate = 0, _BLOCK_MIN, 0.0
        # After a block that solved nothing, blocks wait until the warm path certifies a
        # pose again (the path is smooth again): a run of unreachable poses is not retried
        # as a block at every pose.
        blocks_on = True
        while i < n:
            # Many poses at once where the path is smooth (see warm.path_block); the answers are
            # those of the pose-by-pose chain below, which takes over wherever a block stops.
            if blocks_on and not self.geometry.spherical and rigid[i]:
                m = min(block, n - i)
                m = int(np.argmin(rigid[i:i + m])) if not rigid[i:i + m].all() else m
                Qb, tb, t_start = warm.path_block(self, Ts[i:i + m], prev, rate, max_step)
                k = Qb.shape[0]
                if k:
                    Q[i:i + k], ok[i:i + k], prev = Qb, True, Qb[-1]
                    rate = float(tb[-1] - (tb[-2] if k > 1 else t_start))
                    i += k
                    block = min(2 * block, _BLOCK_MAX) if k == m else _BLOCK_MIN
                    continue
                block = _BLOCK_MIN
                blocks_on = False
            # ik()'s certified warm path without its per-call argument checks; anything
            # else (an invalid pose, an uncertified answer) goes through ik() itself.
            r = None
            if rigid[i]:
                local, certified = self._ik_local(Ts[i], prev)
                if certified:
                    r = self._check_step(local, prev, max_step)
                    blocks_on = True
            if r is None:
                r = self.ik(Ts[i], prev, max_step=max_step)
            if r.success:
                Q[i], ok[i], prev = r.q, True, r.q
            i += 1
        return Q, ok

    def plan_path(self, Ts, seed=None, max_step=None, cost='max_abs', weights=None):
        """
        Plan a whole seam over every solution of every pose: fewest breaks, then lowest cost.

        Exact dynamic programming over the solutions of ``ik_all`` (every 2 pi winding within
        the limits); see ``planning`` for what a break and the cost are.

        :param Ts: array-like, shape (N, 4, 4), tool poses (m).
        :param seed: array-like, shape (6,), rad, or None: with a seed, waypoint 0 must be
            within ``max_step`` of it; without, the start is free.
        :param max_step: float (rad) or None (no limit): the largest joint move between
            consecutive waypoints of one segment.
        :param cost: 'max_abs' (largest joint move per step) or 'sum_sq' (weighted sum of
            squares).
        :param weights: array-like, shape (6,), per-joint cost weights, or None (ones).
        :return: ``planning.PathPlan``.
        """
        from .planning import plan_path
        return plan_path(self, Ts, seed, max_step, cost, weights)

    def flange_pose(self, T):
        """
        Return the DH flange pose (in the DH base) of a tool pose in the base frame.

        :param T: ndarray, shape (4, 4) or (N, 4, 4), metres. :return: the same shape.
        """
        return self._flange_pose(np.asarray(T, dtype=float))

    def arm_signs(self, theta):
        """
        Return the shoulder and elbow signs (+1 front/up, -1 back/down) of DH angles.

        :param theta: array-like, shape (6,), DH angles (rad). :return: (float, float).
        """
        return self._arm_branch([float(v) for v in theta])

    def residual(self, q, T):
        """
        Return the FK residual of one configuration against a tool pose.

        :param q: array-like, shape (6,), rad. :param T: ndarray, shape (4, 4), metres.
        :return: (position error (m), orientation error (rad)), floats.
        """
        pe, oe = self._residual(np.asarray(q, dtype=float), np.asarray(T, dtype=float))
        return float(pe), float(oe)

    def branch_of(self, q):
        """
        Named branch flags of a configuration.

        :param q: array-like, shape (6,), rad.
        :return: dict with 'shoulder' ('front'/'back'), 'elbow' ('up'/'down') and 'wrist'
            ('noflip'/'flip', the sign of theta5).
        """
        theta = self.q_to_theta(q)
        s, e = self._arm_branch(theta.tolist())
        return _branch_names(s, e, math.sin(theta[4]))

    # ---------------------------------------------------------------------------- internals

    def _flange_pose(self, T):
        return T if self._plain else self._T_dh_base @ T @ self._T_tool_flange

    def _verified_solutions(self, T):
        """All distinct solutions (wrapped q), FK-verified; plus branches and residuals."""
        if kernels.ENABLED:
            T = _kernel_array(T)
            F = T if self._plain else np.ascontiguousarray(self._flange_pose(T))
            cap = enumeration.CAP_ROWS
            Q, branches, pe, oe = np.empty((cap, 6)), np.empty((cap, 2)), np.empty(cap), \
                np.empty(cap)
            n = enumeration.verified_solutions(self._kernel_params, F, T, Q, branches, pe, oe,
                                               DUPLICATE_TOLERANCE, MERGE_RADIUS, MERGE_NOISE)
            if n >= 0:
                return Q[:n], branches[:n], pe[:n], oe[:n]
        return self._verified_solutions_python(T)

    def _verified_solutions_python(self, T):
        """:meth:`_verified_solutions` by ``offset_wrist.solve_all`` (every pose)."""
        F = np.ascontiguousarray(self._flange_pose(T))
        P, T_c = np.empty(12), np.ascontiguousarray(T, dtype=float)
        kernels.flange_floats(self._kernel_params, F, P)
        theta, branches = offset_wrist.solve_all(self.geometry, F)
        # With the joint-space search's rows at full stretch with C on axis 1 at once.
        extra = np.empty((stretch_on_axis.MAX_ROWS, 6))
        extra_branch = np.empty((stretch_on_axis.MAX_ROWS, 2))
        k = stretch_on_axis.stretch_axis_rows(self._kernel_params, P, T_c, extra, extra_branch, 0)
        if k:
            theta = np.concatenate([theta.reshape(-1, 6), extra[:k]])
            branches = np.concatenate([branches.reshape(-1, 2), extra_branch[:k]])
        if theta.shape[0] == 0:
            empty = np.zeros(0)
            return np.zeros((0, 6)), np.zeros((0, 2)), empty, empty
        Q = self.theta_to_q(theta)
        pe, oe = pose_errors(self.fk(Q), T)
        loose = np.flatnonzero((pe + oe > kernels.REFINE_ABOVE)
                               & (pe + oe <= kernels.REFINE_BELOW))
        # Rows the reduction solves only loosely, to rounding in q (as the kernels do).
        for i in loose:
            q = Q[i].copy()
            pe[i], oe[i] = kernels.refine(self._kernel_params, P, T_c, q, pe[i], oe[i],
                                          kernels.REFINE_MOVE)
            Q[i] = q
        good = (pe <= self.tolerance) & (oe <= self.tolerance)
        Q, branches, pe, oe = Q[good], branches[good], pe[good], oe[good]
        # Keep the most accurate of each group of duplicates.
        order = np.argsort(pe + oe, kind='stable')
        Q, branches, pe, oe = Q[order], branches[order], pe[order], oe[order]
        dist = np.max(np.abs(_wrap(Q[:, None, :] - Q[None, :, :])), axis=-1)
        near = np.tril(dist <= DUPLICATE_TOLERANCE, -1)
        # Rows a little further apart are one solution when the straight path between them
        # is a solution too, to rounding: the midpoint's FK residual is no worse than theirs
        # (a double or near-double root, where the pose pins the joints only loosely). Two
        # distinct roots always have a residual bump between them.
        i, j = np.nonzero(np.tril((dist > DUPLICATE_TOLERANCE) & (dist <= MERGE_RADIUS), -1))
        if i.size:
            mid = Q[j] + 0.5 * _wrap(Q[i] - Q[j])
            pm, om = pose_errors(self.fk(mid), T)
            res = pe + oe
            bound = 2.0 * np.maximum(res[i], res[j]) + MERGE_NOISE
            same = pm + om <= bound
            for k in np.flatnonzero(~same):
                # Or on one curve of solutions that the straight midpoint leaves.
                same[k] = kernels.one_curve(self._kernel_params, P, T_c, Q[j[k]], Q[i[k]],
                                            dist[i[k], j[k]], bound[k])
            near[i[same], j[same]] = True
        duplicate = np.zeros(Q.shape[0], dtype=bool)
        for a in range(Q.shape[0]):      # most accurate first: a row goes if a kept one is near
            duplicate[a] = bool(np.any(near[a, :a] & ~duplicate[:a]))
        keep = np.flatnonzero(~duplicate)
        return Q[keep], branches[keep], pe[keep], oe[keep]

    def _nearest_continuum_member(self, T, Q, best, ref):
        """
        Find the exact member of a continuum nearest ``ref`` (largest single-joint move).

        A flange axis on axis 1 (w = +-z, p on the axis) makes the solution set a continuum:
        turning joint 1 by alpha and joint 6 by -+alpha keeps the pose. ``ik_all`` samples it
        (``offset_wrist.CONTINUUM_SAMPLES`` members per branch); here each sampled member is
        moved along its circle to the point nearest ``ref``: with both joints moving at unit
        rate, that point balances their distances to ``ref``.

        :return: ndarray (6,), or None when the pose is no continuum or no member beats
            the nearest sample.
        """
        F = self._flange_pose(T)
        if not (math.hypot(F[0, 2], F[1, 2]) < 1e-12 and math.hypot(F[0, 3], F[1, 3]) < 1e-12):
            return None
        sampled = float(np.max(np.abs(best - ref)))
        found, found_dist = None, sampled
        for q in Q:
            q = q - TWO_PI * np.round((q - ref) / TWO_PI)        # the winding nearest ref
            for turn in (1.0, -1.0):
                dq = np.zeros(6)
                dq[0], dq[5] = 1.0, turn
                alpha = -((q[0] - ref[0]) + turn * (q[5] - ref[5])) / 2.0
                cand = q + alpha * dq
                cand -= TWO_PI * np.round((cand - ref) / TWO_PI)
                dist = float(np.max(np.abs(cand - ref)))
                if not dist < found_dist or not self.within_limits(cand):
                    continue
                pe, oe = pose_errors(self.fk(cand), T)
                if pe <= self.tolerance and oe <= self.tolerance:
                    found, found_dist = cand, dist
        return found

    def _windings_within_limits(self, Q):
        """Every 2 pi representative of each row of Q that lies within the limits."""
        if kernels.ENABLED:
            rows = 8 * Q.shape[0] + 8
            while True:
                out = np.empty((rows, 6))
                n = enumeration.windings_within_limits(self._kernel_params,
                                                       np.ascontiguousarray(Q), out)
                if n >= 0:
                    return out[:n]
                rows *= 4
        lo, hi = self._lo_list, self._hi_list
        out = []
        for q in Q.tolist():
            rows = [[]]
            for j in range(6):
                options = [v for v in (q[j] - 2 * TWO_PI, q[j] - TWO_PI, q[j], q[j] + TWO_PI,
                                       q[j] + 2 * TWO_PI) if lo[j] <= v <= hi[j]]
                rows = [r + [v] for r in rows for v in options]
                if not rows:
                    break
            out.extend(rows)
        return np.array(out, dtype=float).reshape(-1, 6)

    def _arm_branch(self, theta):
        """Shoulder and elbow signs of DH angles (list of 6 floats)."""
        radial, elbow_sin = branch.arm_measures(self.geometry, theta[1], theta[2], math.cos,
                                                math.sin)
        return 1.0 if radial >= 0.0 else -1.0, 1.0 if elbow_sin >= 0.0 else -1.0

    def _ik_local(self, T, seed_q):
        """
        Warm start: follow the seed's branch to the nearest root.

        :return: (result or None, certified): certified when cheap checks rule out a nearer
            solution elsewhere; an uncertified result is still FK-verified.
        """
        if kernels.ENABLED:
            code, local, _ = self._ik_local_kernel(T, seed_q)
            return local, code == kernels.CERTIFIED
        g = self.geometry
        if g.spherical:
            return None, False
        sign, shift = self._sign_list, self._shift_list
        seed = seed_q.tolist()
        theta_s = [sign[j] * seed[j] + shift[j] for j in range(6)]
        shoulder, elbow = self._arm_branch(theta_s)
        P = branch.pose_floats(self._flange_pose(T), g)
        t6, f, iterations, slope = warm.local_solve(
            g, P, theta_s[5], shoulder, elbow)
        if not abs(f) <= 1e-13:
            return None, False
        f, theta, K = branch.branch_scalar(g, P, t6, shoulder, elbow, angles=True)
        if not -1.0 <= K <= 1.0:
            return None, False
        q = []
        step = 0.0
        for j in range(6):
            v = sign[j] * (theta[j] - shift[j])
            v += TWO_PI * round((seed[j] - v) / TWO_PI)      # the winding nearest the seed
            if v < self._lo_list[j]:
                v += TWO_PI
            elif v > self._hi_list[j]:
                v -= TWO_PI
            if not self._lo_list[j] <= v <= self._hi_list[j]:
                return None, False
            step = max(step, abs(v - seed[j]))
            q.append(v)
        q = np.array(q)
        pe, oe = self._residual(q, T)
        if not (pe <= self.tolerance and oe <= self.tolerance):
            return None, False
        result = IKResult(True, q, 'success', iterations, float(pe), float(oe),
                          'Solved by a warm start from the seed.', None)
        certified = (step <= warm.WARM_RADIUS
                     and warm.locally_unique(g, P, t6, shoulder, elbow, K, step, slope))
        return result, certified

    # ------------------------------------------------------------- the compiled warm path

    def _ik_local_kernel(self, T, seed_q):
        """
        Run :meth:`_ik_local` by ``enumeration.warm_checked``: the same answers, compiled.

        :return: (code, result or None, step): a ``kernels`` code (``INVALID_POSE`` and
            ``INVALID_SEED`` before any solve), the verified warm answer, and its largest
            joint move from the seed (rad).
        """
        q, out = np.empty(6), np.empty(5)
        T = np.ascontiguousarray(T)
        F = T if self._plain else self._flange_pose(T)
        code = enumeration.warm_checked(self._kernel_params, F, T, seed_q, q, out)
        if code <= kernels.NO_RESULT:
            return code, None, None
        iterations, pe, oe, _, step = out.tolist()
        return (code, IKResult(True, q, 'success', int(iterations), pe, oe,
                               'Solved by a warm start from the seed.', None), step)

    def _ik_enumerated_kernel(self, T, ref, local):
        """
        Run the enumeration part of :meth:`ik` by ``enumeration.nearest`` (same answers).

        :return: IKResult, or None where the Python path must answer (a continuum, or a
            pose the compiled enumeration hands off).
        """
        T = _kernel_array(T)
        F = T if self._plain else np.ascontiguousarray(self._flange_pose(T))
        if math.hypot(F[0, 2], F[1, 2]) < 1e-12 and math.hypot(F[0, 3], F[1, 3]) < 1e-12:
            return None                      # a continuum: _nearest_continuum_member's
        q, info = np.empty(6), np.empty(7)
        extra = local.q if local is not None else q
        k = enumeration.nearest(self._kernel_params, F, T, _kernel_array(ref),
                                _kernel_array(extra), local is not None, q, info,
                                DUPLICATE_TOLERANCE, MERGE_RADIUS, MERGE_NOISE)
        if k < 0:
            return None
        if k == 0:
            return IKResult.failure('unreachable', 'The target pose is out of reach: no joint '
                                    'configuration reaches it.')
        if info[0] == 0:
            return IKResult.failure('joint_limits', '%d solution(s) reach the target, but none '
                                    'is within the joint limits.' % k)
        return IKResult(True, q, 'success', 0, float(info[1]), float(info[2]),
                        'Solved by enumerating all %d solutions.' % int(info[3]),
                        _branch_names(info[4], info[5], info[6]))

    def _ik_path_kernel(self, Ts, prev, n, max_step, Q, ok):
        """
        Run :meth:`ik_path`'s chain by ``kernels.path_chain``.

        Certified warm poses in the kernel, every other pose by :meth:`ik` (as the Python
        chain does), then the kernel again from the next pose.
        """
        Ts = np.ascontiguousarray(Ts)
        Fs = Ts if self._plain else np.ascontiguousarray(self._flange_pose(Ts))
        prev = prev.copy()
        limit = math.inf if max_step is None else float(max_step)
        i = 0
        while i < n:
            i = kernels.path_chain(self._kernel_params, Fs, Ts, i, prev, limit, Q, ok)
            if i < n:
                r = self.ik(Ts[i], prev, max_step=max_step)
                if r.success:
                    Q[i], ok[i], prev[:] = r.q, True, r.q
                i += 1
        return Q, ok

    def _residual(self, q, T):
        """FK residual (m, rad) of one configuration: ``kernels.fk_residual``, or numpy's."""
        if kernels.ENABLED:
            return kernels.fk_residual(self._kernel_params, _kernel_array(q), _kernel_array(T))
        pe, oe = pose_errors(self.fk(q), T)
        return float(pe), float(oe)

    def _check_step(self, result, seed_q, max_step, step=None):
        """Refuse ``result`` as 'no_continuous' where it moves a joint more than ``max_step``."""
        if max_step is None or seed_q is None:
            return result
        if step is None:
            step = max(abs(a - b) for a, b in zip(result.q.tolist(), seed_q.tolist()))
        if step > max_step:
            return IKResult.failure(
                'no_continuous', 'The nearest solution moves a joint by %.4g rad, more than '
                'max_step = %.4g rad.' % (step, max_step), result.iterations)
        return result


def _branch_names(shoulder, elbow, wrist_sin):
    """``RobotModel.branch_of``'s dict from the shoulder and elbow signs and sin(theta5)."""
    return {'shoulder': 'front' if shoulder > 0 else 'back',
            'elbow': 'up' if elbow > 0 else 'down',
            'wrist': 'noflip' if wrist_sin >= 0.0 else 'flip'}


def _geometry_of(dh):
    """Return the solver's lengths, or raise ValueError naming an entry outside the family."""
    for i, want in enumerate(_ALPHA_DEG):
        got = math.degrees(dh.alpha[i])
        if abs(got - want) > 1e-9:
            raise ValueError('unsupported geometry: alpha%d must be %g deg, got %.6g deg'
                             % (i + 1, want, got))
    for col, i in _ZERO_ENTRIES:
        value = getattr(dh, col)[i]
        if value != 0.0:
            raise ValueError('unsupported geometry: %s%d must be 0, got %r' % (col, i + 1, value))
    for col, i in (('a', 1), ('d', 3)):
        if not getattr(dh, col)[i] > 0.0:
            raise ValueError('unsupported geometry: %s%d must be > 0, got %r'
                             % (col, i + 1, getattr(dh, col)[i]))
    for col, i in (('a', 4),):
        if getattr(dh, col)[i] < 0.0:
            raise ValueError('unsupported geometry: %s%d must be >= 0, got %r'
                             % (col, i + 1, getattr(dh, col)[i]))
    return branch.Geometry(dh.a[0], dh.a[1], dh.a[2], dh.a[4], dh.d[0], dh.d[3], dh.d[5])


def _kernel_array(x):
    """
    Return x as a C-contiguous, writable float64 array (a copy only when needed).

    The compiled enumeration is compiled once per array type; a read-only or strided input
    would compile (and cache) it all again for that type.
    """
    x = np.ascontiguousarray(x)
    return x if x.flags.writeable else x.copy()


def _vector(name, value):
    v = np.asarray(value, dtype=float)
    if v.shape != (6,):
        raise ValueError('%s must have shape (6,), got %s' % (name, v.shape))
    if not np.all(np.isfinite(v)):
        raise ValueError('%s must be finite, got %s' % (name, v.tolist()))
    return v


def _seed(seed):
    """Convert a seed to a float array of shape (6,); the caller checks its values."""
    s = np.asarray(seed, dtype=float)
    if s.shape != (6,):
        raise ValueError('seed must have shape (6,), got %s' % (s.shape,))
    return s


def _check_max_step(max_step):
    if max_step is not None and not max_step > 0.0:
        raise ValueError('max_step must be a positive number of radians, got %r' % (max_step,))


def _not_finite(q):
    """Tell whether a (6,) array holds a NaN or an infinity (runs per solve)."""
    if kernels.ENABLED:
        return not kernels.all_finite(q)
    return not all(math.isfinite(v) for v in q.tolist())


def _pose(name, T):
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError('%s must have shape (4, 4), got %s' % (name, T.shape))
    return T


def _transform(name, T):
    if T is None:
        return np.eye(4)
    T = _pose(name, T)
    problem = rigid_problem(T)
    if problem is not None:
        raise ValueError('%s is not a rigid transform: %s' % (name, problem))
    return T
