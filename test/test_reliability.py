"""
Reliability, short versions; the long runs are ``python tools/stress.py`` (./run.sh stress).

A fuzzed stream of service requests, a flood with live parameter changes, a soak, signals
mid-stream and a client that vanishes mid-call. Invariants only; no timing is asserted. Each
test runs the real node for seconds: all are marked slow.
"""

import glob
import signal
import subprocess
import sys
import textwrap
import time

from harness import NodeUnderTest
from ma1400_ik.client import default_config, pose_msg
from ma1400_ik.kinematics import RobotModel
import numpy as np
import pytest
from stress import check_stream, flood, fuzz, seam_stream, soak

MODEL = RobotModel.from_yaml(default_config())      # what NodeUnderTest runs

pytestmark = pytest.mark.slow


@pytest.fixture
def node():
    n = NodeUnderTest()
    yield n
    if n.alive():
        n.stop()


def test_fuzzed_requests_all_answered_with_the_right_code(node):
    stats = fuzz(node, MODEL, 2000, seed=11)
    assert stats['failures'] == []
    assert stats['answered'] == 2000 and node.alive()
    # Every category was exercised: successes and each error code.
    assert set(stats['by_code']) == {1, -1, -3, -4, -5, -6}


def test_flood_with_parameter_changes_publishes_only_verified_continuous_solutions(node):
    out = flood(node, MODEL, rate=2000.0, seconds=3.0, service_period=0.05,
                parameter_period=0.5)
    assert node.alive() and out['unanswered'] == 0 and out['parameter_changes'] >= 3
    assert out['received'] > 0 and out['worst_fk'] <= 1e-10
    assert out['largest_step'] <= 0.6          # never more than max_joint_step (0.5 / 0.6)
    # Consecutive targets are 0.0016 rad apart on the seam: the solutions follow it (a
    # larger step between solutions received comes from targets lost in between).
    assert out['largest_adjacent_step'] < 0.05
    assert len(out['service_ms']) > 10


def test_short_soak_loses_nothing(node):
    out = soak(node, MODEL, seconds=15.0)
    assert out['sent'] == out['received'] and out['unanswered'] == 0
    assert out['worst_fk'] <= 1e-10 and out['largest_step'] < 0.05


def _shm():
    return set(glob.glob('/dev/shm/fastrtps_*'))


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_mid_stream_is_a_clean_exit_without_leftover_shared_memory(sig):
    before = _shm()
    node = NodeUnderTest()
    s, Ts = seam_stream(node, MODEL)
    s.run(250.0, 250)
    out = check_stream(s, Ts, MODEL)
    s.publish_next()
    code, err = node.stop(sig)                 # right after the stream, a target in flight
    assert code == 0, err
    assert out['received'] > 0 and out['worst_fk'] <= 1e-10
    time.sleep(0.5)
    assert _shm() - before == set()


def test_a_client_that_vanishes_mid_call_does_not_hurt_the_node(node):
    script = textwrap.dedent("""
        import os, rclpy
        from ma1400_ik_interfaces.srv import SolveIK
        rclpy.init()
        n = rclpy.create_node('vanishing_client')
        c = n.create_client(SolveIK, '/ma1400_ik/solve_ik')
        c.wait_for_service(timeout_sec=20.0)
        r = SolveIK.Request(all_solutions=True)
        r.target.pose.position.x, r.target.pose.position.z = 1.0, 1.2
        r.target.pose.orientation.y = r.target.pose.orientation.w = 0.5 ** 0.5
        for _ in range(20):
            c.call_async(r)
        rclpy.spin_once(n, timeout_sec=0.01)
        os._exit(0)                              # gone before the answers arrive
    """)
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    from ma1400_ik_interfaces.srv import SolveIK
    q = np.array([0.2, 0.4, -0.1, 0.3, 0.9, -0.5])
    response, _ = node.call(SolveIK.Request(target=pose_msg(MODEL.fk(q))))
    assert response is not None and response.success and node.alive()
    code, err = node.stop()
    assert code == 0, err
    # Nothing escaped a callback of the node while the answers had nowhere to go.
    assert 'Traceback' not in err and 'Exception' not in err, err
