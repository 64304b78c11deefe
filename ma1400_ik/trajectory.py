"""
The node's ``~/plan_path`` service: a ``nav_msgs/Path`` in, a planned JointTrajectory out.

The request is checked (frame, finite unit quaternions, size, timing, start state), the whole
seam is planned with ``RobotModel.plan_path`` and the continuous part of the plan from
waypoint 0 becomes a ``trajectory_msgs/JointTrajectory``:

- Timing. ``time_from_start`` of waypoint i is its pose stamp less waypoint 0's when the
  stamps increase strictly; otherwise the Cartesian distance along the path divided by the
  request's ``cartesian_speed`` (m/s). An interval is then stretched wherever a joint would
  move faster than ``joint_limits.velocity`` (rad/s), and no interval is shorter than
  :data:`MIN_INTERVAL`; the message says how many intervals were stretched.
- Velocities. Central finite differences of the positions over those times,
  ``(q[i + 1] - q[i - 1]) / (t[i + 1] - t[i - 1])``, and zero at the first and last point;
  with every interval within the speed limits, so is every velocity.
- The trajectory's first point is waypoint 0's solution, within ``max_joint_step`` of the
  start state (the request's ``start``, else the node's seed); with ``free_start``, or when
  the node has no seed, the plan may begin anywhere. It stops before the first break or
  unsolved waypoint; ``fraction`` is its share of the path, as MoveIt's
  ``compute_cartesian_path`` reports.
"""

import array
import math

from builtin_interfaces.msg import Duration
import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .conversions import internal_error, q_from_joint_state, quote, transform_from_pose_msg

#: The longest trajectory (s): builtin_interfaces/Duration counts whole seconds in an int32.
MAX_DURATION = 2 ** 31 - 1
#: The largest path the service plans (poses); a longer one is refused as INVALID_PATH.
MAX_WAYPOINTS = 20000
#: No two trajectory points are closer in time than this (s).
MIN_INTERVAL = 1e-4


def waypoint_times(stamps, positions, cartesian_speed):
    """
    Nominal times of the waypoints, before the joint speed limits.

    :param stamps: ndarray (N,), the pose stamps (s). :param positions: ndarray (N, 3), m.
    :param cartesian_speed: float, m/s (used when the stamps do not increase).
    :return: (t (N,) s from waypoint 0, source) or (None, reason).
    """
    n = len(stamps)
    if n == 1:
        return np.zeros(1), 'a single point'
    if np.all(np.diff(stamps) > 0.0):
        return stamps - stamps[0], 'the pose stamps'
    if not cartesian_speed > 0.0:
        return None, ('the pose stamps do not increase and cartesian_speed is %r: give '
                      'increasing stamps or a speed > 0 (m/s)' % cartesian_speed)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)]) / cartesian_speed, \
        'cartesian_speed %.4g m/s' % cartesian_speed


def respect_speed_limits(t, Q, velocity_limits):
    """
    Stretch intervals so no joint exceeds its speed limit and none is below MIN_INTERVAL.

    :param t: ndarray (N,), s. :param Q: ndarray (N, 6), rad.
    :param velocity_limits: array-like (6,), rad/s, > 0.
    :return: (t (N,) s, number of intervals stretched).
    """
    if len(t) < 2:
        return np.zeros(len(t)), 0
    dt = np.diff(t)
    need = np.max(np.abs(np.diff(Q, axis=0)) / np.asarray(velocity_limits), axis=1)
    new = np.maximum(np.maximum(dt, need), MIN_INTERVAL)
    return np.concatenate([[0.0], np.cumsum(new)]), int(np.count_nonzero(new > dt))


def finite_difference_velocities(t, Q):
    """
    Joint velocities (rad/s) of positions ``Q`` (N, 6) at times ``t`` (N,).

    Central differences inside, zero at both ends.
    """
    V = np.zeros_like(Q)
    if len(t) > 2:
        V[1:-1] = (Q[2:] - Q[:-2]) / (t[2:] - t[:-2])[:, None]
    return V


def joint_trajectory_msg(joint_names, t, Q, V):
    """Build a ``trajectory_msgs/JointTrajectory`` from times (s), positions and velocities."""
    msg = JointTrajectory()
    msg.joint_names = list(joint_names)
    ns = np.round(t * 1e9).astype(np.int64).tolist()
    points = []
    for k, (q, v) in enumerate(zip(Q.tolist(), V.tolist())):
        p = JointTrajectoryPoint()
        p.positions = array.array('d', q)
        p.velocities = array.array('d', v)
        p.time_from_start = Duration(sec=ns[k] // 1000000000, nanosec=ns[k] % 1000000000)
        points.append(p)
    msg.points = points
    return msg


def fill_plan_response(model, params, seed, request, response, warn=None):
    """
    Answer a ``PlanPath`` request; never raises (a failure is a code and a message).

    :param model: RobotModel. :param params: the node's validated parameters (dict).
    :param seed: ndarray (6,) or None, the node's seed for an empty ``start``.
    :param warn: callable(text) or None, told about every failure (the node throttles it).
    :return: ``response``.
    """
    Response = type(response)
    try:
        code, message = _fill(model, params, seed, request, response)
    except Exception as e:          # never let an exception end spin()
        code, message = Response.INTERNAL_ERROR, internal_error(e)
    response.error_code = code
    response.success = code == Response.SUCCESS
    response.message = message
    if code != Response.SUCCESS and warn is not None:
        warn('plan_path: %s' % message)
    return response


def _fill(model, params, seed, request, response):
    R = type(response)
    poses = request.path.poses
    n = len(poses)
    if n == 0:
        return R.INVALID_PATH, 'the path is empty'
    if n > MAX_WAYPOINTS:
        return R.INVALID_PATH, ('the path has %d poses, more than the maximum of %d; plan it '
                                'in parts' % (n, MAX_WAYPOINTS))
    base = params['base_frame']
    frames = [request.path.header.frame_id] + [p.header.frame_id for p in poses]
    wrong = [k for k, f in enumerate(frames) if f not in ('', base)]
    if wrong:
        where = 'the path' if wrong[0] == 0 else 'waypoint %d' % (wrong[0] - 1)
        return R.INVALID_FRAME, ('%s is in frame %s, not the base frame %s (no tf here: '
                                 'send paths in the base frame)'
                                 % (where, quote(frames[wrong[0]]), quote(base)))
    Ts = np.empty((n, 4, 4))
    for i, p in enumerate(poses):
        T, problem = transform_from_pose_msg(p.pose)
        if problem is not None:
            return R.INVALID_POSE, 'waypoint %d: %s' % (i, problem)
        Ts[i] = T
    if request.free_start:
        seed = None
    elif request.start.name or request.start.position:
        seed, problem = q_from_joint_state(request.start, params['joint_names'])
        if problem is not None:
            return R.INVALID_START, 'invalid start: %s' % problem
    step = request.max_joint_step
    if not step >= 0.0:
        return R.INVALID_PATH, 'max_joint_step must be >= 0 rad (0 = the parameter), got %r' % step
    if step == 0.0:
        step = params['max_joint_step']
    speed = request.cartesian_speed
    if not (speed >= 0.0 and math.isfinite(speed)):
        return R.INVALID_PATH, 'cartesian_speed must be a finite speed >= 0 (m/s), got %r' % speed
    stamps = np.array([p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec for p in poses])
    t_nominal, source = waypoint_times(stamps, Ts[:, :3, 3], speed)
    if t_nominal is None:
        return R.INVALID_PATH, source

    plan = model.plan_path(Ts, seed=seed, max_step=step if step > 0.0 else None)
    m = plan.continuous_prefix()
    Q = plan.q[:m]
    t, stretched = respect_speed_limits(t_nominal[:m], Q, params['joint_limits.velocity'])
    if not (m == 0 or (np.all(np.isfinite(t)) and t[-1] < MAX_DURATION)):
        return R.INVALID_PATH, ('the trajectory would last %.6g s, more than a Duration holds '
                                '(%d s): slower than any robot moves' % (t[-1], MAX_DURATION))
    V = finite_difference_velocities(t, Q)
    response.trajectory = joint_trajectory_msg(params['joint_names'], t, Q, V)
    response.fraction = m / n
    response.breaks = array.array('I', plan.breaks.tolist())
    code = _CODES[plan.status](R)
    timing = ''
    if m:
        timing = (' Trajectory: waypoints 0..%d (%.1f %% of the path), %.3f s, timed by %s'
                  % (m - 1, 100.0 * m / n, t[-1], source))
        if stretched:
            timing += ('; time stretched on %d of %d interval(s) to respect '
                       'joint_limits.velocity (%.3f s before)'
                       % (stretched, m - 1, t_nominal[m - 1] - t_nominal[0]))
        timing += '.'
    else:
        timing = ' The trajectory is empty: waypoint 0 cannot be reached continuously.'
    return code, plan.message + timing


_CODES = {
    'success': lambda R: R.SUCCESS,
    'no_continuous': lambda R: R.NO_CONTINUOUS,
    'joint_limits': lambda R: R.JOINT_LIMITS,
    'unreachable': lambda R: R.NO_SOLUTION,
    'invalid_pose': lambda R: R.INVALID_POSE,
    'invalid_seed': lambda R: R.INVALID_START,
}
