"""
The ``~/plan_path`` service of the installed ``ik_node``, called over DDS from this process.

Own domain, loopback discovery, temporary ROS_HOME (see conftest). One node for the module.
"""

import math
import signal
import subprocess

from conftest import FK_TOL
from geometry_msgs.msg import PoseStamped
from ma1400_ik.client import pose_msg
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.config import parameters_from_yaml, validate_parameters
from ma1400_ik.kinematics.transforms import pose_errors
from ma1400_ik.trajectory import MAX_WAYPOINTS, MIN_INTERVAL
from ma1400_ik_interfaces.srv import PlanPath
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from test_node_process import CONFIG, start

MODEL = RobotModel.from_yaml(CONFIG)
VMAX = np.array(validate_parameters(parameters_from_yaml(CONFIG))['joint_limits.velocity'])
#: Finite differences recomputed here agree with the node's to this (rad/s).
V_TOL = 1e-9


def stop(proc):
    """SIGINT the node; return its exit code, stdout and stderr."""
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, out, err


@pytest.fixture(scope='module')
def planner():
    proc = start()
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('plan_service_test_client', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    srv = node.create_client(PlanPath, '/ma1400_ik/plan_path')
    try:
        assert srv.wait_for_service(timeout_sec=20.0), 'node did not come up'

        def call(request, timeout=60.0):
            future = srv.call_async(request)
            executor.spin_until_future_complete(future, timeout_sec=timeout)
            assert future.done(), 'no answer within %g s' % timeout
            return future.result()
        yield call
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        code, out, err = stop(proc)
    assert code == 0, err


def torch_turn_from_t_limit(n, degrees=300.0):
    """Make poses of T turned by 0..``degrees`` from 10 deg below its upper limit."""
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, MODEL.qlim[5, 1] - math.radians(10.0)])
    Q = np.repeat(q0[None], n, axis=0)
    Q[:, 5] += np.radians(np.linspace(0.0, degrees, n))
    return q0, MODEL.fk(Q)


def request_of(Ts, dt=None, speed=0.0, start=None, max_joint_step=0.1):
    """Make a PlanPath request; stamps ``dt`` s apart (None: all zero)."""
    request = PlanPath.Request(max_joint_step=max_joint_step, cartesian_speed=speed)
    request.path.header.frame_id = 'base_link'
    poses = []
    for i, T in enumerate(Ts):
        msg = pose_msg(T)
        if dt is not None:
            ns = int(round(i * dt * 1e9))
            msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10 ** 9, ns % 10 ** 9
        poses.append(msg)
    request.path.poses = poses
    if start is not None:
        request.start = JointState(name=MODEL.joint_names, position=list(start))
    return request


def unpack(trajectory):
    """Return times (s), positions and velocities of a JointTrajectory as arrays."""
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                  for p in trajectory.points])
    Q = np.array([p.positions for p in trajectory.points])
    V = np.array([p.velocities for p in trajectory.points])
    return t, Q, V


def check_trajectory(trajectory, Ts):
    """Check what every returned trajectory promises; return its times, positions, speeds."""
    assert list(trajectory.joint_names) == MODEL.joint_names
    t, Q, V = unpack(trajectory)
    assert t[0] == 0.0 and np.all(np.diff(t) >= MIN_INTERVAL - 1e-9)
    pe, oe = pose_errors(MODEL.fk(Q), Ts[:len(Q)])
    assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
    assert np.all(V[0] == 0.0) and np.all(V[-1] == 0.0)
    fd = (Q[2:] - Q[:-2]) / (t[2:] - t[:-2])[:, None]
    np.testing.assert_allclose(V[1:-1], fd, atol=V_TOL, rtol=1e-6)
    # Stretched timing keeps every joint within its speed (ns rounding of the times aside).
    assert np.all(np.abs(np.diff(Q, axis=0)) <= VMAX * np.diff(t)[:, None] * (1 + 1e-6))
    assert np.all(np.abs(V) <= VMAX * (1 + 1e-6))
    return t, Q, V


def test_a_seam_the_greedy_chain_cannot_follow_is_planned_whole(planner):
    q0, Ts = torch_turn_from_t_limit(301)
    r = planner(request_of(Ts, dt=0.01))
    assert r.success and r.error_code == PlanPath.Response.SUCCESS, r.message
    assert r.fraction == 1.0 and list(r.breaks) == []
    assert len(r.trajectory.points) == len(Ts)
    t, Q, V = check_trajectory(r.trajectory, Ts)
    np.testing.assert_allclose(t, 0.01 * np.arange(len(Ts)), atol=1e-9)   # the stamps
    assert np.max(np.abs(np.diff(Q, axis=0))) <= 0.1
    assert 'stretched' not in r.message


def test_too_fast_stamps_are_stretched_to_the_speed_limits(planner):
    q0, Ts = torch_turn_from_t_limit(301)
    r = planner(request_of(Ts, dt=0.0005))          # 2000 deg/s of T asked
    assert r.success, r.message
    assert 'stretched on 300 of 300' in r.message
    t, Q, V = check_trajectory(r.trajectory, Ts)
    assert t[-1] >= math.radians(300.0) / VMAX[5] * (1 - 1e-6)
    # T is the only joint moving: the stretched timing runs it at its limit.
    np.testing.assert_allclose(np.abs(V[1:-1, 5]), VMAX[5], rtol=1e-6)


def test_unstamped_paths_are_timed_by_the_cartesian_speed(planner):
    q0 = np.array([0.0, 0.35, -0.25, 0.0, 1.2, 0.0])
    T0 = MODEL.fk(q0)
    Ts = np.repeat(T0[None], 101, axis=0)
    Ts[:, 1, 3] += np.linspace(0.0, 0.2, 101)       # 0.2 m along y
    r = planner(request_of(Ts, dt=None, speed=0.1, start=q0))
    assert r.success, r.message
    assert 'cartesian_speed' in r.message and 'stretched' not in r.message
    t, Q, V = check_trajectory(r.trajectory, Ts)
    np.testing.assert_allclose(t, np.linspace(0.0, 2.0, 101), atol=1e-9)


def test_a_start_at_the_t_limit_gets_breaks_and_the_prefix(planner):
    q0, Ts = torch_turn_from_t_limit(301)
    r = planner(request_of(Ts, dt=0.01, start=q0))
    assert not r.success and r.error_code == PlanPath.Response.NO_CONTINUOUS, r.message
    assert len(r.breaks) == 1 and 'reconfigure' in r.message
    m = r.breaks[0]
    assert len(r.trajectory.points) == m and r.fraction == pytest.approx(m / len(Ts))
    if m:
        t, Q, V = check_trajectory(r.trajectory, Ts)
        assert np.max(np.abs(Q[0] - q0)) <= 0.1


def test_a_free_start_ignores_the_start_state(planner):
    q0, Ts = torch_turn_from_t_limit(301)
    request = request_of(Ts, dt=0.01, start=q0)
    request.free_start = True
    r = planner(request)
    assert r.success and r.fraction == 1.0, r.message
    t, Q, V = check_trajectory(r.trajectory, Ts)
    assert abs(Q[0, 5] - q0[5]) > math.pi      # T starts a winding below the seed's


def test_an_unreachable_waypoint_gives_no_solution_and_the_prefix(planner):
    q0, Ts = torch_turn_from_t_limit(40, degrees=40.0)
    Ts[25, :3, 3] += 10.0
    r = planner(request_of(Ts, dt=0.01))
    assert r.error_code == PlanPath.Response.NO_SOLUTION and 'out of reach' in r.message
    assert len(r.trajectory.points) == 25 and r.fraction == pytest.approx(25 / 40)
    assert list(r.breaks) == [26]
    check_trajectory(r.trajectory, Ts)


def bad_requests():
    """Map each kind of bad request to (request, error code, words of the message)."""
    q0, Ts = torch_turn_from_t_limit(5, degrees=5.0)
    out = {}
    out['empty'] = (PlanPath.Request(), PlanPath.Response.INVALID_PATH, 'empty')
    r = request_of(Ts, dt=0.01)
    r.path.poses[2].pose.position.x = float('nan')
    out['nan'] = (r, PlanPath.Response.INVALID_POSE, 'waypoint 2')
    r = request_of(Ts, dt=0.01)
    o = r.path.poses[3].pose.orientation
    o.x, o.y, o.z, o.w = 0.0, 0.0, 0.0, 1.01
    out['non_unit_quaternion'] = (r, PlanPath.Response.INVALID_POSE, 'unit quaternion')
    r = request_of(Ts, dt=0.01)
    r.path.header.frame_id = 'world'
    out['path_frame'] = (r, PlanPath.Response.INVALID_FRAME, '"world"')
    r = request_of(Ts, dt=0.01)
    r.path.poses[1].header.frame_id = 'tool0'
    out['pose_frame'] = (r, PlanPath.Response.INVALID_FRAME, 'waypoint 1')
    r = request_of(Ts, dt=0.01)
    r.start = JointState(name=['a', 'b'], position=[0.0, 0.0])
    out['start_names'] = (r, PlanPath.Response.INVALID_START, 'lacks joint')
    r = request_of(Ts, dt=0.01, start=[0.0, 0.0, float('nan'), 0.0, 0.0, 0.0])
    out['start_nan'] = (r, PlanPath.Response.INVALID_START, 'NaN')
    out['no_timing'] = (request_of(Ts, dt=None), PlanPath.Response.INVALID_PATH,
                        'cartesian_speed')
    out['negative_speed'] = (request_of(Ts, dt=0.01, speed=-1.0),
                             PlanPath.Response.INVALID_PATH, 'cartesian_speed')
    out['negative_step'] = (request_of(Ts, dt=0.01, max_joint_step=-0.1),
                            PlanPath.Response.INVALID_PATH, 'max_joint_step')
    r = PlanPath.Request()
    r.path.poses = [PoseStamped()] * (MAX_WAYPOINTS + 1)
    out['too_many'] = (r, PlanPath.Response.INVALID_PATH, str(MAX_WAYPOINTS))
    return out


BAD = bad_requests()


@pytest.mark.parametrize('case', sorted(BAD))
def test_each_bad_request_gets_a_code_and_a_message(planner, case):
    request, code, words = BAD[case]
    r = planner(request)
    assert not r.success and r.error_code == code and words in r.message, r.message
    assert len(r.trajectory.points) == 0


def test_the_node_still_plans_after_the_bad_requests(planner):
    q0, Ts = torch_turn_from_t_limit(11, degrees=10.0)
    r = planner(request_of(Ts, dt=0.01))
    assert r.success, r.message
    check_trajectory(r.trajectory, Ts)
