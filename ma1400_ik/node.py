"""
The ``ma1400_ik`` node: a thin rclpy adapter over ``ma1400_ik.kinematics``.

Interfaces (relative to the node's namespace):

- ``~/target_pose`` (geometry_msgs/PoseStamped, subscribed): each target is solved warm from
  the node's seed and the solution is published on ``~/joint_solution``.
- ``~/joint_solution`` (sensor_msgs/JointState, published): header.stamp = the target's.
- ``joint_states`` (sensor_msgs/JointState, subscribed): the robot's feedback, a seed source.
- ``~/solve_ik`` (ma1400_ik_interfaces/SolveIK, service): one-shot IK.
- ``~/plan_path`` (ma1400_ik_interfaces/PlanPath, service): a whole seam (see ``trajectory``).
- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, published about once a second): the
  solves of the last ``diagnostics.WINDOW`` seconds.

Parameters: every one is declared from ``kinematics.parameters.PARAMETERS`` (default, range,
choices, read-only unless live, description).
"""

import math
import os
import re
import signal
import sys
import tempfile
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from ma1400_ik_interfaces.srv import PlanPath, SolveIK
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from .conversions import internal_error, joint_state_msg, q_from_joint_state, quote
from .conversions import set_joint_state, transform_from_pose_msg
from .diagnostics import SolveWindow
from .kinematics import kernels, RobotModel
from .kinematics.parameters import DEFAULTS, PARAMETERS, validate_parameters
from .trajectory import fill_plan_response

#: IKResult.status -> SolveIK error code.
ERROR_CODES = {
    'success': SolveIK.Response.SUCCESS,
    'unreachable': SolveIK.Response.NO_SOLUTION,
    'joint_limits': SolveIK.Response.JOINT_LIMITS,
    'no_continuous': SolveIK.Response.NO_CONTINUOUS,
    'invalid_pose': SolveIK.Response.INVALID_POSE,
    'invalid_seed': SolveIK.Response.INVALID_SEED,
    'not_converged': SolveIK.Response.NOT_CONVERGED,
}
CODE_NAMES = {SolveIK.Response.SUCCESS: 'success', SolveIK.Response.NO_SOLUTION: 'no_solution',
              SolveIK.Response.JOINT_LIMITS: 'joint_limits',
              SolveIK.Response.NO_CONTINUOUS: 'no_continuous',
              SolveIK.Response.INVALID_POSE: 'invalid_pose',
              SolveIK.Response.INVALID_FRAME: 'invalid_frame',
              SolveIK.Response.INVALID_SEED: 'invalid_seed',
              SolveIK.Response.INTERNAL_ERROR: 'internal_error',
              SolveIK.Response.NOT_CONVERGED: 'not_converged'}

#: The model's calls the node makes (``kernels.warm_up`` loads their kernels at start), and
#: the kernels of the numpy enumeration, which answers the poses the compiled one hands off
#: (a continuum, a spherical wrist): none of them may stall a stream by loading.
NODE_CALLS = ('ik', 'ik_all', 'plan_path', 'fallback')
#: Parameters that may change while the node runs; the rest are read-only.
LIVE_PARAMETERS = tuple(name for name, spec in PARAMETERS.items() if spec.live)
_STANDARD_PARAMETERS = ('use_sim_time', 'start_type_description_service')
#: joint_states subscription: best effort, keep the newest message only.
JOINT_STATES_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                              reliability=ReliabilityPolicy.BEST_EFFORT)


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
        self._stats = SolveWindow([CODE_NAMES[c] for c in sorted(CODE_NAMES, reverse=True)])
        self._warned = {}
        self.add_on_set_parameters_callback(self._on_set_parameters)

        qos = QoSProfile(depth=self._params['qos_depth'], reliability=ReliabilityPolicy.RELIABLE)
        self._solution_pub = self.create_publisher(JointState, '~/joint_solution', qos)
        self._solution_msg = JointState(name=self._names)     # reused: publish() copies it
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(PoseStamped, '~/target_pose', self._on_target, qos)
        # Robot feedback: best effort, newest only. MotoROS2 publishes joint_states with the
        # sensor-data profile (best effort); a reliable subscription would never match it,
        # while a best-effort one hears reliable publishers too.
        self.create_subscription(JointState, 'joint_states', self._on_joint_states,
                                 JOINT_STATES_QOS)
        self.create_service(SolveIK, '~/solve_ik', self._on_solve_ik)
        self.create_service(PlanPath, '~/plan_path', self._on_plan_path)
        self.create_timer(1.0, self._publish_diagnostics)
        # Load the compiled kernels of the node's calls before the first target (every array
        # the node passes is its own C array).
        kernels.warm_up(self._model, calls=NODE_CALLS, layouts=False)
        self.get_logger().info(
            'ready: %s solver, a5 = %.4g m, base frame %s, max_joint_step %.3g rad'
            % (self._params['solver.method'], self._model.geometry.a5,
               quote(self._params['base_frame']), self._params['max_joint_step']))

    # ------------------------------------------------------------------------- parameters

    def _declare_all(self):
        values = {}
        for name, spec in PARAMETERS.items():
            try:
                values[name] = self.declare_parameter(name, DEFAULTS[name],
                                                      parameter_descriptor(spec)).value
            except ParameterException as e:
                raise ConfigurationError('parameter %s: %s' % (name, e)) from None
            except Exception as e:      # rclpy raises several types for a wrong-typed value
                raise ConfigurationError('parameter %s has the wrong type or value: %s'
                                         % (name, str(e).splitlines()[0])) from None
        unknown = sorted(set(getattr(self, '_parameter_overrides', {})) - set(DEFAULTS)
                         - set(_STANDARD_PARAMETERS))
        for name in unknown:
            self.get_logger().warning('ignoring unknown parameter %s' % quote(name))
        try:
            return validate_parameters({k: _plain(v) for k, v in values.items()})
        except ValueError as e:
            raise ConfigurationError(str(e)) from None

    def _on_set_parameters(self, parameters):
        candidate = dict(self._params)
        for p in parameters:
            if p.name not in PARAMETERS:
                return SetParametersResult(successful=False,
                                           reason='unknown parameter %s' % quote(p.name))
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
            return (SolveIK.Response.INVALID_FRAME, 'target frame %s is not the base frame '
                    '%s (no tf here: send targets in the base frame)'
                    % (quote(frame), quote(self._params['base_frame'])), None, None)
        T, problem = transform_from_pose_msg(target.pose)
        if problem is not None:
            return SolveIK.Response.INVALID_POSE, 'invalid target: %s' % problem, None, None
        step = self._params['max_joint_step']
        result = self._model.ik(T, seed=seed, method=self._params['solver.method'],
                                max_step=step if step > 0.0 and seed is not None else None)
        return ERROR_CODES[result.status], result.message, result, T

    def _record(self, code, message, seconds):
        self._stats.record(CODE_NAMES.get(code, str(code)), seconds, message)

    def _warn(self, key, text, period):
        """Log a warning at most once per ``period`` s per ``key``; never raises."""
        now = time.monotonic()
        if now - self._warned.get(key, -math.inf) < period:
            return
        self._warned[key] = now
        if not self.context.ok():
            return                      # shutting down: the logger may be gone
        try:
            self.get_logger().warning(text)
        except Exception:               # a logger torn down mid-shutdown must not raise
            pass

    def _on_plan_path(self, request, response):
        try:
            seed = self._node_seed()
        except Exception:               # the planner then starts free; it never raises
            seed = None
        return fill_plan_response(self._model, self._params, seed, request, response,
                                  lambda text: self._warn('plan_path', text, 1.0))

    def _on_target(self, msg):
        start = time.perf_counter()
        try:
            code, message, result, _ = self._solve(msg, self._node_seed())
            if code == SolveIK.Response.SUCCESS:
                solution = set_joint_state(self._solution_msg, result.q, msg.header.stamp)
        except Exception as e:          # the node must outlive any message
            code, message, result = SolveIK.Response.INTERNAL_ERROR, internal_error(e), None
        try:
            self._record(code, message, time.perf_counter() - start)
            if code == SolveIK.Response.SUCCESS:
                self._last_solution = result.q
                self._solution_pub.publish(solution)
            else:
                self._warn('target', 'target not solved (%s): %s'
                           % (CODE_NAMES.get(code, code), message), 1.0)
        except Exception as e:          # e.g. publishing while the context shuts down
            self._warn('target', 'target not answered: %s' % internal_error(e), 1.0)

    def _on_joint_states(self, msg):
        try:
            q, problem = q_from_joint_state(msg, self._names)
        except Exception as e:          # the node must outlive any message
            q, problem = None, internal_error(e)
        if problem is None:
            self._robot_state = q
        else:
            self._warn('joint_states', 'ignoring joint_states: %s' % problem, 5.0)

    def _on_solve_ik(self, request, response):
        start = time.perf_counter()
        try:
            self._fill_response(request, response)
        except Exception as e:          # never let an exception end spin()
            response.success = False
            response.error_code = SolveIK.Response.INTERNAL_ERROR
            response.message = internal_error(e)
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
                # Filled in place: the response's own JointState (building one costs more).
                response.solution.name = self._names
                set_joint_state(response.solution, result.q, stamp)
                response.position_error = result.position_error
                response.orientation_error = result.orientation_error
        if request.all_solutions and T is not None:
            S = self._model.ik_all(T, seed=seed)
            response.solutions = [joint_state_msg(q, self._names, stamp) for q in S]

    # ------------------------------------------------------------------------- diagnostics

    def _publish_diagnostics(self):
        try:
            msg = DiagnosticArray(status=[self._stats.status('ma1400_ik: solver', 'ma1400')])
            msg.header.stamp = self.get_clock().now().to_msg()
            self._diag_pub.publish(msg)
        except Exception as e:          # e.g. a timer firing while the context shuts down
            self._warn('diagnostics', 'diagnostics not published: %s' % internal_error(e), 5.0)


def parameter_descriptor(spec):
    """
    Build the ``ParameterDescriptor`` of one ``kinematics.parameters.ParameterSpec``.

    Description, read-only unless live, the range (floating-point or integer) and, in
    ``additional_constraints``, the length and the choices.
    """
    descriptor = ParameterDescriptor(description=spec.description, read_only=not spec.live)
    constraints = []
    if spec.length is not None:
        constraints.append('exactly %d entries' % spec.length)
    if spec.choices is not None:
        constraints.append('one of: %s' % ', '.join(spec.choices))
    descriptor.additional_constraints = '; '.join(constraints)
    if spec.bounds is not None:
        lo, hi = spec.bounds
        if spec.kind == 'integer':
            descriptor.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi)]
    return descriptor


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


def init_quietly(args=None):
    """
    Call ``rclpy.init(args=args)``; on failure return rcl's reason in one line, else None.

    rcl checks the arguments and reads every ``--params-file`` itself. It reports a missing,
    unreadable or malformed file as the exception and also as a console line of its own;
    that line is held back so the caller can say it once. Whatever rcl writes during an
    init that succeeds is passed on to stderr unchanged.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        try:
            rclpy.init(args=args)
            problem = None
        except Exception as e:
            problem = str(e)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        if problem is None:
            held.seek(0)
            os.write(2, held.read())
            return None
    # 'failed to initialize rcl: <reason>, at <file>:<line>, at ...' -> '<reason>'
    problem = re.sub(r', at \S+:\d+', '', problem.replace('failed to initialize rcl: ', ''))
    return ' '.join(problem.split()) or 'rclpy.init failed'


def main(args=None):
    """Entry point of ``ros2 run ma1400_ik ik_node``."""
    # SIGINT and SIGTERM end the spin loop below instead of raising KeyboardInterrupt
    # wherever Python happens to be (inside a callback, the executor reports that as a
    # fatal exception). rclpy's own handlers, installed by init, shut the context down and
    # then call these.
    stop_requests = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop_requests.append(signum))
    problem = init_quietly(args)
    if problem is not None:             # e.g. a parameter file rcl cannot read or parse
        print('ma1400_ik: invalid arguments or parameter file: %s' % problem, file=sys.stderr)
        return 2
    node = None
    code = 0
    try:
        with kernels.blas_probe_skipped():
            node = IKNode()
        executor = make_executor()
        executor.add_node(node)
        while rclpy.ok() and not stop_requests:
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
