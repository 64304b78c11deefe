"""
The ``ma1400_ik`` node: a thin rclpy adapter over ``ma1400_ik.kinematics``.

Interfaces (relative to the node's namespace):

- ``~/target_pose`` (geometry_msgs/PoseStamped, subscribed): each target is solved warm from
  the node's seed and the solution is published on ``~/joint_solution``.
- ``~/joint_solution`` (sensor_msgs/JointState, published): header.stamp = the target's.
- ``joint_states`` (sensor_msgs/JointState, subscribed): the robot's feedback, a seed source.
- ``~/solve_ik`` (ma1400_ik_interfaces/SolveIK, service): one-shot IK.
- ``~/plan_path`` (ma1400_ik_interfaces/PlanPath, service): a whole seam (see ``trajectory``).
- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, published about once a second).
"""

import collections
import math
import os
import signal
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from ma1400_ik_interfaces.srv import PlanPath, SolveIK
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from .conversions import joint_state_msg, q_from_joint_state, transform_from_pose_msg
from .kinematics import RobotModel
from .kinematics.config import DEFAULTS, validate_parameters
from .trajectory import fill_plan_response

#: IKResult.status -> SolveIK error code.
ERROR_CODES = {
    'success': SolveIK.Response.SUCCESS,
    'unreachable': SolveIK.Response.NO_SOLUTION,
    'joint_limits': SolveIK.Response.JOINT_LIMITS,
    'no_continuous': SolveIK.Response.NO_CONTINUOUS,
    'invalid_pose': SolveIK.Response.INVALID_POSE,
    'invalid_seed': SolveIK.Response.INVALID_SEED,
    'not_converged': SolveIK.Response.NO_SOLUTION,
}
CODE_NAMES = {SolveIK.Response.SUCCESS: 'success', SolveIK.Response.NO_SOLUTION: 'no_solution',
              SolveIK.Response.JOINT_LIMITS: 'joint_limits',
              SolveIK.Response.NO_CONTINUOUS: 'no_continuous',
              SolveIK.Response.INVALID_POSE: 'invalid_pose',
              SolveIK.Response.INVALID_FRAME: 'invalid_frame',
              SolveIK.Response.INVALID_SEED: 'invalid_seed'}

#: Parameters that may change while the node runs; the rest are read-only.
LIVE_PARAMETERS = ('solver.method', 'solver.tolerance', 'max_joint_step', 'seed_source',
                   'tool.xyz', 'tool.quat_xyzw', 'base.xyz', 'base.quat_xyzw', 'home')
_DESCRIPTIONS = {
    'base_frame': 'frame of the targets and of the DH base (header.frame_id must match or be '
                  'empty)',
    'joint_names': 'names of joints 1..6 in the JointState messages',
    'dh.a': 'DH link lengths a1..a6 (m)', 'dh.alpha': 'DH twists alpha1..alpha6 (rad)',
    'dh.d': 'DH offsets d1..d6 (m)', 'dh.theta_offset': 'DH joint-angle offsets (rad)',
    'joint_limits.lower': 'lower joint limits (rad)',
    'joint_limits.upper': 'upper joint limits (rad)',
    'joint_limits.velocity': 'joint speed limits of planned trajectories (rad/s)',
    'joint_sign': 'DH angle = joint_sign * joint + joint_offset + theta_offset (+-1)',
    'joint_offset': 'controller-to-DH joint offsets (rad)',
    'tool.xyz': 'tool point in the flange frame (m)',
    'tool.quat_xyzw': 'tool orientation in the flange frame (x, y, z, w)',
    'base.xyz': 'DH base frame in base_frame (m)',
    'base.quat_xyzw': 'DH base orientation in base_frame (x, y, z, w)',
    'home': 'cold-start reference configuration (rad)',
    'solver.method': 'robust (default, exact everywhere) or paper',
    'solver.tolerance': 'FK acceptance of every solution (m and rad)',
    'max_joint_step': 'refuse a solution moving any joint further from the seed (rad); 0 = off',
    'seed_source': 'last_solution (default) or joint_states',
    'qos_depth': 'queue depth of the topics',
}
_RANGES = {'solver.tolerance': (1e-14, 1e-3), 'max_joint_step': (0.0, 2.0 * math.pi)}
_STANDARD_PARAMETERS = ('use_sim_time', 'start_type_description_service')


class ConfigurationError(Exception):
    """The node's parameters cannot describe a robot; the message says which and why."""


class IKNode(Node):
    """IK service and streaming solver for the Yaskawa MA1400 (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__('ma1400_ik', **kwargs)
        self._params = self._declare_all()
        try:
            self._model = RobotModel.from_parameters(self._params)
        except ValueError as e:
            raise ConfigurationError(str(e)) from None
        self._names = list(self._params['joint_names'])
        self._last_solution = None
        self._robot_state = None
        self._solve_times = collections.deque(maxlen=2000)
        self._counts = collections.Counter()
        self._last_error = ''
        self.add_on_set_parameters_callback(self._on_set_parameters)

        qos = QoSProfile(depth=self._params['qos_depth'], reliability=ReliabilityPolicy.RELIABLE)
        self._solution_pub = self.create_publisher(JointState, '~/joint_solution', qos)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(PoseStamped, '~/target_pose', self._on_target, qos)
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, qos)
        self.create_service(SolveIK, '~/solve_ik', self._on_solve_ik)
        self.create_service(PlanPath, '~/plan_path', lambda req, res: fill_plan_response(
            self._model, self._params, self._node_seed(), req, res, self.get_logger()))
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(
            'ready: %s solver, a5 = %.4g m, base frame "%s", max_joint_step %.3g rad'
            % (self._params['solver.method'], self._model.geometry.a5,
               self._params['base_frame'], self._params['max_joint_step']))

    # ------------------------------------------------------------------------- parameters

    def _declare_all(self):
        values = {}
        for name, default in DEFAULTS.items():
            descriptor = ParameterDescriptor(description=_DESCRIPTIONS[name],
                                             read_only=name not in LIVE_PARAMETERS)
            if name in _RANGES:
                lo, hi = _RANGES[name]
                descriptor.floating_point_range = [FloatingPointRange(from_value=lo,
                                                                      to_value=hi)]
            if name == 'qos_depth':
                descriptor.integer_range = [IntegerRange(from_value=1, to_value=1000, step=1)]
            try:
                values[name] = self.declare_parameter(name, default, descriptor).value
            except ParameterException as e:
                raise ConfigurationError('parameter %s: %s' % (name, e)) from None
            except Exception as e:      # rclpy raises several types for a wrong-typed value
                raise ConfigurationError('parameter %s has the wrong type or value: %s'
                                         % (name, str(e).splitlines()[0])) from None
        unknown = sorted(set(getattr(self, '_parameter_overrides', {})) - set(DEFAULTS)
                         - set(_STANDARD_PARAMETERS))
        for name in unknown:
            self.get_logger().warning('ignoring unknown parameter "%s"' % name)
        try:
            return validate_parameters({k: _plain(v) for k, v in values.items()})
        except ValueError as e:
            raise ConfigurationError(str(e)) from None

    def _on_set_parameters(self, parameters):
        candidate = dict(self._params)
        for p in parameters:
            if p.name not in DEFAULTS:
                return SetParametersResult(successful=False,
                                           reason='unknown parameter "%s"' % p.name)
            candidate[p.name] = _plain(p.value)
        try:
            checked = validate_parameters(candidate)
            model = RobotModel.from_parameters(checked)
        except Exception as e:          # refuse, never raise out of the callback
            return SetParametersResult(successful=False, reason=str(e))
        self._params, self._model = checked, model
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------------- solving

    def _node_seed(self):
        if self._params['seed_source'] == 'joint_states':
            return self._robot_state if self._robot_state is not None else self._last_solution
        return self._last_solution if self._last_solution is not None else self._robot_state

    def _solve(self, target, seed):
        """
        Solve one PoseStamped from a seed (or None); never raises on data.

        :return: (error_code, message, IKResult or None, T or None).
        """
        frame = target.header.frame_id
        if frame not in ('', self._params['base_frame']):
            return (SolveIK.Response.INVALID_FRAME, 'target frame "%s" is not the base frame '
                    '"%s" (no tf here: send targets in the base frame)'
                    % (frame, self._params['base_frame']), None, None)
        T, problem = transform_from_pose_msg(target.pose)
        if problem is not None:
            return SolveIK.Response.INVALID_POSE, 'invalid target: %s' % problem, None, None
        step = self._params['max_joint_step']
        result = self._model.ik(T, seed=seed, method=self._params['solver.method'],
                                max_step=step if step > 0.0 and seed is not None else None)
        return ERROR_CODES[result.status], result.message, result, T

    def _record(self, code, message, seconds):
        self._solve_times.append(seconds)
        self._counts[code] += 1
        if code != SolveIK.Response.SUCCESS:
            self._last_error = '%s: %s' % (CODE_NAMES.get(code, str(code)), message)

    def _on_target(self, msg):
        start = time.perf_counter()
        try:
            code, message, result, _ = self._solve(msg, self._node_seed())
            if code == SolveIK.Response.SUCCESS:
                solution = joint_state_msg(result.q, self._names, msg.header.stamp)
        except Exception as e:          # the node must outlive any message
            code, message, result = SolveIK.Response.NO_SOLUTION, 'internal error: %r' % e, None
        self._record(code, message, time.perf_counter() - start)
        if code == SolveIK.Response.SUCCESS:
            self._last_solution = result.q
            self._solution_pub.publish(solution)
        else:
            self.get_logger().warning('target not solved (%s): %s'
                                      % (CODE_NAMES.get(code, code), message),
                                      throttle_duration_sec=1.0)

    def _on_joint_states(self, msg):
        try:
            q, problem = q_from_joint_state(msg, self._names)
        except Exception as e:          # the node must outlive any message
            q, problem = None, 'internal error: %r' % (e,)
        if problem is None:
            self._robot_state = q
        else:
            self.get_logger().warning('ignoring joint_states: %s' % problem,
                                      throttle_duration_sec=5.0)

    def _on_solve_ik(self, request, response):
        start = time.perf_counter()
        try:
            self._fill_response(request, response)
        except Exception as e:          # never let an exception end spin()
            response.success = False
            response.error_code = SolveIK.Response.NO_SOLUTION
            response.message = 'internal error: %r' % (e,)
        self._record(response.error_code, response.message, time.perf_counter() - start)
        return response

    def _fill_response(self, request, response):
        response.position_error = response.orientation_error = float('nan')
        seed_msg = request.seed
        if seed_msg.name or seed_msg.position:
            seed, problem = q_from_joint_state(seed_msg, self._names)
            if problem is not None:
                response.success = False
                response.error_code = SolveIK.Response.INVALID_SEED
                response.message = 'invalid seed: %s' % problem
                return
        else:
            seed = self._node_seed()
        code, message, result, T = self._solve(request.target, seed)
        response.error_code = code
        response.success = code == SolveIK.Response.SUCCESS
        response.message = message
        stamp = request.target.header.stamp
        if result is not None:
            response.iterations = int(result.iterations)
            if result.success:
                response.solution = joint_state_msg(result.q, self._names, stamp)
                response.position_error = result.position_error
                response.orientation_error = result.orientation_error
        if request.all_solutions and T is not None:
            S = self._model.ik_all(T, seed=seed)
            response.solutions = [joint_state_msg(q, self._names, stamp) for q in S]

    # ------------------------------------------------------------------------- diagnostics

    def _publish_diagnostics(self):
        status = DiagnosticStatus(name='ma1400_ik: solver', hardware_id='ma1400')
        solves = sum(self._counts.values())
        failures = solves - self._counts[SolveIK.Response.SUCCESS]
        status.level = DiagnosticStatus.OK if failures == 0 else DiagnosticStatus.WARN
        status.message = '%d solves, %d failures' % (solves, failures)
        times = np.array(self._solve_times) * 1e6
        values = [('solves', solves), ('failures', failures)]
        values += [('failures.' + CODE_NAMES[c], self._counts[c]) for c in sorted(CODE_NAMES)
                   if c != SolveIK.Response.SUCCESS]
        if times.size:
            values += [('solve_time_p50_us', '%.1f' % np.percentile(times, 50)),
                       ('solve_time_p99_us', '%.1f' % np.percentile(times, 99))]
        values.append(('last_error', self._last_error))
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(msg)


def _plain(value):
    """Convert a parameter value to plain Python (arrays from rclpy become lists)."""
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return list(value.tolist() if hasattr(value, 'tolist') else value)
    return value


def make_executor(context=None):
    """
    Make the executor ``main`` spins: rclpy's events executor (C++) where this rclpy has it.

    It costs a fraction of the CPU per message of the Python SingleThreadedExecutor, which
    stays available as ``MA1400_IK_EXECUTOR=single``. Only ``spin_once`` is used: this
    rclpy's ``EventsExecutor.spin()`` does not serve other processes' requests here.
    """
    if os.environ.get('MA1400_IK_EXECUTOR', 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except ImportError:
            pass
    return SingleThreadedExecutor(context=context)


def main(args=None):
    """Entry point of ``ros2 run ma1400_ik ik_node``."""
    argv = sys.argv if args is None else args
    for i, arg in enumerate(argv[:-1]):
        # rcl reports an unreadable parameter file in several lines; say it in one.
        if arg == '--params-file' and not os.access(argv[i + 1], os.R_OK):
            print('ma1400_ik: cannot read parameter file %s' % argv[i + 1], file=sys.stderr)
            return 2
    try:
        rclpy.init(args=args)
    except Exception as e:              # e.g. a parameter file rcl itself cannot parse
        print('ma1400_ik: invalid arguments or parameter file: %s' % str(e).splitlines()[0],
              file=sys.stderr)
        return 2
    node = None
    code = 0
    try:
        node = IKNode()
        executor = make_executor()
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except ConfigurationError as e:
        print('ma1400_ik: invalid configuration: %s' % e, file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A signal that lands while rclpy is tearing the wait set down can surface as an
        # RCL error from inside spin(); after a shutdown request that is a clean exit.
        if rclpy.ok():
            raise
    finally:
        # A second Ctrl-C (or SIGTERM) while shutting down must not turn a clean exit into a
        # traceback: the node is already on its way out.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
