"""
The node in-process: a private rclpy context, injected parameters, a client node beside it.

One test per SolveIK error code, the streaming topic, seed sources, live parameters, and
the callbacks surviving a shutdown.
"""

import math

from conftest import FK_TOL
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from ma1400_ik.client import pose_msg
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.parameters import PARAMETERS
from ma1400_ik.kinematics.transforms import pose_errors
from ma1400_ik.node import CODE_NAMES, ConfigurationError, ERROR_CODES, IKNode
from ma1400_ik_interfaces.srv import SolveIK
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from sensor_msgs.msg import JointState

MODEL = RobotModel.ma1400()
NAMES = MODEL.joint_names
Q0 = np.array([0.2, 0.4, -0.1, 0.3, 0.9, -0.5])
R = SolveIK.Response


class Harness:
    """A node under test, a client node and an executor in one private context."""

    def __init__(self, **params):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = IKNode(context=self.context, parameter_overrides=overrides)
        self.client = rclpy.create_node('test_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.client)
        self.srv = self.client.create_client(SolveIK, '/ma1400_ik/solve_ik')
        self.received = []
        self.client.create_subscription(JointState, '/ma1400_ik/joint_solution',
                                        self.received.append, 100)
        self.diagnostics = []
        self.client.create_subscription(DiagnosticArray, '/diagnostics',
                                        self.diagnostics.append, 10)
        self.target_pub = self.client.create_publisher(PoseStamped, '/ma1400_ik/target_pose',
                                                       100)
        self.state_pub = self.client.create_publisher(JointState, '/joint_states', 10)
        assert self.srv.wait_for_service(timeout_sec=5.0)
        # Topics too must be matched both ways before a test publishes.
        solution_pub = next(p for p in self.node.publishers
                            if p.topic_name == '/ma1400_ik/joint_solution')
        assert self.spin_until(lambda: self.target_pub.get_subscription_count() > 0
                               and self.state_pub.get_subscription_count() > 0
                               and solution_pub.get_subscription_count() > 0)

    def call(self, target, seed=None, all_solutions=False):
        req = SolveIK.Request(target=target, all_solutions=all_solutions)
        if seed is not None:
            req.seed = seed
        future = self.srv.call_async(req)
        self.executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.done(), 'no answer from solve_ik'
        return future.result()

    def diagnostic_values(self):
        """Return the key/values of the latest diagnostics status received, or {}."""
        if not self.diagnostics:
            return {}
        return {kv.key: kv.value for kv in self.diagnostics[-1].status[0].values}

    def spin_until(self, predicate, timeout=5.0):
        end = self.node.get_clock().now().nanoseconds + timeout * 1e9
        while not predicate() and self.node.get_clock().now().nanoseconds < end:
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.client.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def harness():
    h = Harness()
    yield h
    h.close()


def node_parameters(node):
    """Read the node's current parameters (public API) into the flat dict of the core."""
    values = {}
    for p in node.get_parameters(list(PARAMETERS)):
        v = p.value
        values[p.name] = v if isinstance(v, (str, int, float)) else list(v)
    return values


def joint_state(q, names=NAMES):
    return JointState(name=list(names), position=[float(v) for v in q])


def assert_solution_reaches(js, T):
    assert list(js.name) == NAMES
    pe, oe = pose_errors(MODEL.fk(np.array(js.position)), T)
    assert pe <= FK_TOL and oe <= FK_TOL


def test_success_fills_every_field(harness):
    T = MODEL.fk(Q0)
    r = harness.call(pose_msg(T), seed=joint_state(Q0 + 0.02))
    assert r.success and r.error_code == R.SUCCESS and r.message
    assert_solution_reaches(r.solution, T)
    np.testing.assert_allclose(r.solution.position, Q0, atol=1e-9)
    assert 0.0 <= r.position_error <= FK_TOL and 0.0 <= r.orientation_error <= FK_TOL
    assert r.solutions == []


def test_empty_frame_id_means_the_base_frame(harness):
    T = MODEL.fk(Q0)
    assert harness.call(pose_msg(T, frame_id=''), seed=joint_state(Q0)).success


def test_all_solutions_nearest_first_and_verified(harness):
    T = MODEL.fk(Q0)
    r = harness.call(pose_msg(T), seed=joint_state(Q0), all_solutions=True)
    assert r.success and len(r.solutions) >= 2
    dist = [np.max(np.abs(np.array(s.position) - Q0)) for s in r.solutions]
    assert dist == sorted(dist) and dist[0] < 1e-9
    for s in r.solutions:
        assert_solution_reaches(s, T)


def test_no_solution_for_an_unreachable_pose(harness):
    T = np.eye(4)
    T[:3, 3] = [4.0, 0.0, 0.0]
    r = harness.call(pose_msg(T))
    assert not r.success and r.error_code == R.NO_SOLUTION and 'reach' in r.message


def test_joint_limits_code():
    h = Harness(**{'joint_limits.lower': [-0.1] * 6, 'joint_limits.upper': [0.1] * 6})
    try:
        r = h.call(pose_msg(MODEL.fk(Q0 * 3)))
        assert r.error_code == R.JOINT_LIMITS and 'limits' in r.message
    finally:
        h.close()


def test_no_continuous_when_the_seed_is_far(harness):
    T = MODEL.fk(Q0)
    r = harness.call(pose_msg(T), seed=joint_state(Q0 + 0.8))
    assert r.error_code == R.NO_CONTINUOUS and 'max_step' in r.message


@pytest.mark.parametrize('field, value', [('x', math.nan), ('z', math.inf), ('qw', 0.0),
                                          ('qw', 0.9), ('qx', math.nan)])
def test_invalid_pose_codes(harness, field, value):
    msg = pose_msg(MODEL.fk(Q0))
    if field.startswith('q'):
        o = msg.pose.orientation
        if field == 'qw' and value == 0.0:
            o.x = o.y = o.z = o.w = 0.0
        else:
            setattr(o, field[1], value)
    else:
        setattr(msg.pose.position, field, value)
    r = harness.call(msg)
    assert r.error_code == R.INVALID_POSE and not r.success and r.message


def test_invalid_frame(harness):
    r = harness.call(pose_msg(MODEL.fk(Q0), frame_id='tool0'))
    assert r.error_code == R.INVALID_FRAME and 'tool0' in r.message


@pytest.mark.parametrize('seed', [
    JointState(name=['a', 'b', 'c', 'd', 'e', 'f'], position=[0.0] * 6),
    JointState(position=[0.0] * 5),
    JointState(name=NAMES, position=[0.0, math.nan, 0.0, 0.0, 0.0, 0.0]),
    JointState(name=NAMES[:5] + [NAMES[0]], position=[0.0] * 6),
    JointState(name=NAMES, position=[0.0] * 4),
])
def test_invalid_seed(harness, seed):
    r = harness.call(pose_msg(MODEL.fk(Q0)), seed=seed)
    assert r.error_code == R.INVALID_SEED and r.message.startswith('invalid seed')


def test_seed_with_extra_joints_in_any_order(harness):
    names = ['gripper'] + NAMES[::-1]
    seed = JointState(name=names, position=[0.5] + [float(v) for v in Q0[::-1]])
    r = harness.call(pose_msg(MODEL.fk(Q0)), seed=seed)
    assert r.success
    np.testing.assert_allclose(r.solution.position, Q0, atol=1e-9)


def test_streamed_path_is_continuous_and_matches_fk(harness):
    Ts = [MODEL.fk(Q0 + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))]
    for k in range(1, 60):
        T = Ts[0].copy()
        T[1, 3] += 0.004 * k
        Ts.append(T)
    harness.call(pose_msg(Ts[0]), seed=joint_state(Q0))      # warm the seed
    for k, T in enumerate(Ts):
        msg = pose_msg(T)
        msg.header.stamp.sec = 100 + k
        harness.target_pub.publish(msg)
        # Paced like a real stream: the next target goes out once this one is answered.
        assert harness.spin_until(lambda: len(harness.received) == k + 1), k
    stamps = [m.header.stamp.sec for m in harness.received]
    assert stamps == list(range(100, 100 + len(Ts)))
    Q = np.array([m.position for m in harness.received])
    for q, T in zip(Q, Ts):
        pe, oe = pose_errors(MODEL.fk(q), T)
        assert pe <= FK_TOL and oe <= FK_TOL
    assert np.max(np.abs(np.diff(Q, axis=0))) < 0.05


def test_failed_target_publishes_nothing_and_is_counted(harness):
    msg = pose_msg(MODEL.fk(Q0))
    msg.pose.position.x = math.nan
    harness.target_pub.publish(msg)
    assert harness.spin_until(lambda: any(
        kv.key == 'failures.invalid_pose' and kv.value == '1'
        for d in harness.diagnostics for s in d.status for kv in s.values), timeout=4.0)
    assert harness.received == []


def test_seed_source_joint_states():
    h = Harness(seed_source='joint_states', max_joint_step=0.1)
    try:
        T = MODEL.fk(Q0)
        # Without robot feedback and without a solution: cold start (no step limit).
        assert h.call(pose_msg(T)).success
        h.state_pub.publish(joint_state(Q0 + 0.5))
        # The robot is 0.5 rad away: once the node has its state, max_joint_step refuses.
        assert h.spin_until(lambda: h.call(pose_msg(T)).error_code == R.NO_CONTINUOUS)
        h.state_pub.publish(joint_state(Q0 + 0.03))
        assert h.spin_until(lambda: h.call(pose_msg(T)).success)
    finally:
        h.close()


def test_last_solution_falls_back_to_joint_states():
    h = Harness(max_joint_step=0.1)
    try:
        T = MODEL.fk(Q0)
        h.state_pub.publish(joint_state(Q0 + 0.5))
        # Cold (no step limit) until the robot's state arrives, then seeded by the robot.
        assert h.spin_until(lambda: h.call(pose_msg(T)).error_code == R.NO_CONTINUOUS)
        h.target_pub.publish(pose_msg(MODEL.fk(Q0 + 0.45)))
        assert h.spin_until(lambda: len(h.received) == 1)               # a solution now
        r = h.call(pose_msg(MODEL.fk(Q0 + 0.5)))
        assert r.success                                                # seeded by it
    finally:
        h.close()


def test_live_parameter_changes_are_validated(harness):
    node = harness.node
    ok = node.set_parameters([Parameter('max_joint_step', value=1.0)])[0]
    assert ok.successful and node.get_parameter('max_joint_step').value == 1.0
    bad = node.set_parameters([Parameter('tool.quat_xyzw', value=[0.0, 0.0, 0.0, 2.0])])[0]
    assert not bad.successful and 'unit quaternion' in bad.reason
    out_of_range = node.set_parameters([Parameter('solver.tolerance', value=1.0)])[0]
    assert not out_of_range.successful
    read_only = node.set_parameters([Parameter('dh.a', value=[0.1] * 6)])[0]
    assert not read_only.successful
    method = node.set_parameters([Parameter('solver.method', value='bogus')])[0]
    assert not method.successful and 'solver.method' in method.reason
    T = MODEL.fk(Q0)
    assert harness.call(pose_msg(T), seed=joint_state(Q0)).success


def test_tool_change_applies_to_the_next_solve(harness):
    node = harness.node
    assert node.set_parameters([Parameter('tool.xyz', value=[0.0, 0.0, 0.2])])[0].successful
    tooled = RobotModel.from_parameters(node_parameters(node))
    T = tooled.fk(Q0)
    r = harness.call(pose_msg(T), seed=joint_state(Q0))
    assert r.success
    np.testing.assert_allclose(r.solution.position, Q0, atol=1e-9)


@pytest.mark.parametrize('params, words', [
    ({'dh.alpha': [0.0] * 6}, 'alpha1'),
    ({'joint_limits.lower': [0.0] * 6, 'joint_limits.upper': [-1.0] * 6}, 'lower'),
    ({'seed_source': 'magic'}, 'seed_source'),
    ({'dh.a': [0.1, 0.2]}, 'dh.a'),
])
def test_bad_parameters_stop_construction_with_a_reason(params, words):
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(ConfigurationError, match=words):
            IKNode(context=context,
                   parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    finally:
        rclpy.shutdown(context=context)


def test_diagnostics_report_solves_and_times(harness):
    harness.call(pose_msg(MODEL.fk(Q0)), seed=joint_state(Q0))
    assert harness.spin_until(lambda: len(harness.diagnostics) > 0, timeout=3.0)
    keys = {kv.key: kv.value for kv in harness.diagnostics[-1].status[0].values}
    assert int(keys['solves']) >= 1 and 'solve_time_p50_us' in keys


def test_every_core_status_has_an_error_code():
    from ma1400_ik.kinematics import STATUSES
    assert sorted(ERROR_CODES) == sorted(STATUSES)
    assert ERROR_CODES['invalid_seed'] == R.INVALID_SEED
    assert ERROR_CODES['not_converged'] == R.NOT_CONVERGED
    # Only an unreachable pose is NO_SOLUTION.
    assert [s for s, c in ERROR_CODES.items() if c == R.NO_SOLUTION] == ['unreachable']


def test_every_code_of_the_service_has_a_distinct_name():
    codes = {name: getattr(R, name) for name in dir(R)
             if name.isupper() and isinstance(getattr(R, name), int)}
    assert 'INTERNAL_ERROR' in codes and 'NOT_CONVERGED' in codes
    assert len(set(codes.values())) == len(codes)
    assert {CODE_NAMES[c] for c in codes.values()} == {n.lower() for n in codes}


def test_an_exception_inside_a_solve_is_internal_error(harness, monkeypatch):
    def broken_ik(self, T, seed=None, method='robust', max_step=None):
        raise RuntimeError('injected fault in the solver')

    monkeypatch.setattr(RobotModel, 'ik', broken_ik)
    r = harness.call(pose_msg(MODEL.fk(Q0)), seed=joint_state(Q0))
    assert not r.success and r.error_code == R.INTERNAL_ERROR
    assert 'RuntimeError' in r.message and 'injected fault in the solver' in r.message
    # The topic path fails the same way and publishes nothing: two internal errors counted.
    harness.target_pub.publish(pose_msg(MODEL.fk(Q0)))
    assert harness.spin_until(
        lambda: harness.diagnostic_values().get('failures.internal_error') == '2', timeout=4.0)
    assert harness.received == []
    monkeypatch.undo()
    assert harness.call(pose_msg(MODEL.fk(Q0)), seed=joint_state(Q0)).success


def test_paper_method_not_converging_is_not_converged():
    # theta5 = 0 exactly: the paper's eqs. (12)-(13) divide by sin(theta5).
    q = np.array([0.787, 0.412, 0.222, 0.990, 0.0, 1.377])
    T = MODEL.fk(q)
    assert MODEL.ik(T, seed=q, method='paper').status == 'not_converged'      # the premise
    h = Harness(**{'solver.method': 'paper'})
    try:
        r = h.call(pose_msg(T), seed=joint_state(q))
        assert not r.success and r.error_code == R.NOT_CONVERGED
        assert 'paper' in r.message and 'robust' in r.message
        # The same pose is reachable: the robust method solves it.
        assert h.node.set_parameters([Parameter('solver.method', value='robust')])[0].successful
        r = h.call(pose_msg(T), seed=joint_state(q))
        assert r.success
        assert_solution_reaches(r.solution, T)
    finally:
        h.close()


def test_a_huge_frame_id_is_quoted_truncated(harness):
    frame = 'f' * 100000
    r = harness.call(pose_msg(MODEL.fk(Q0), frame_id=frame))
    assert r.error_code == R.INVALID_FRAME
    assert len(r.message) < 300 and '"%s..."' % ('f' * 64) in r.message
    assert '100000 characters' in r.message


def test_huge_joint_names_in_a_seed_are_quoted_truncated(harness):
    seed = JointState(name=['j' * 100000] + NAMES[1:], position=[0.0] * 6)
    r = harness.call(pose_msg(MODEL.fk(Q0)), seed=seed)
    assert r.error_code == R.INVALID_SEED and len(r.message) < 600
    many = JointState(name=['x'] * 5000 + NAMES, position=[0.0] * 5006)
    r = harness.call(pose_msg(MODEL.fk(Q0)), seed=many)
    assert r.error_code == R.INVALID_SEED and '"x"' in r.message and len(r.message) < 600


def test_diagnostics_warn_after_a_failure_and_name_the_window(harness):
    harness.call(pose_msg(MODEL.fk(Q0), frame_id='elsewhere'))
    assert harness.spin_until(lambda: harness.diagnostic_values().get('failures') == '1',
                              timeout=4.0)
    status = harness.diagnostics[-1].status[0]
    assert status.level == status.WARN and 'in the last' in status.message
    values = harness.diagnostic_values()
    assert float(values['window_s']) > 0.0 and values['failures.invalid_frame'] == '1'
    assert values['last_error'].startswith('invalid_frame')


def bad_messages():
    """Make a message for each subscription that makes its callback warn."""
    target = pose_msg(MODEL.fk(Q0))
    target.pose.position.x = math.nan
    return {'/ma1400_ik/target_pose': target,
            '/joint_states': JointState(position=[0.0] * 3)}


def run_every_callback(node):
    """Call every subscription, timer and service callback of the node (public API)."""
    messages = bad_messages()
    for sub in node.subscriptions:
        sub.callback(messages[sub.topic_name])
    good = pose_msg(MODEL.fk(Q0))
    for sub in node.subscriptions:
        if sub.topic_name == '/ma1400_ik/target_pose':
            sub.callback(good)
    for timer in node.timers:
        timer.callback()
    responses = []
    for srv in node.services:
        if srv.srv_type is SolveIK:
            request = SolveIK.Request(target=pose_msg(MODEL.fk(Q0), frame_id='elsewhere'))
            responses.append(srv.callback(request, SolveIK.Response()))
    return responses


def test_no_callback_raises_after_shutdown():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = IKNode(context=context)
    rclpy.shutdown(context=context)
    try:
        responses = run_every_callback(node)      # must not raise
        assert [r.error_code for r in responses] == [R.INVALID_FRAME]
    finally:
        node.destroy_node()


def test_no_callback_raises_when_logging_and_publishing_fail(monkeypatch):
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = IKNode(context=context)
    calls = []

    def failing(self, *args, **kwargs):
        calls.append(args)
        raise RuntimeError('context is invalid')

    try:
        monkeypatch.setattr(RcutilsLogger, 'warning', failing)
        monkeypatch.setattr(Publisher, 'publish', failing)
        responses = run_every_callback(node)      # must not raise
        assert calls                               # the failures were reached
        assert [r.error_code for r in responses] == [R.INVALID_FRAME]
    finally:
        monkeypatch.undo()
        node.destroy_node()
        rclpy.shutdown(context=context)
