"""
The installed ``ik_node`` executable, started as a user would and talked to over DDS.

Own domain, loopback discovery, temporary ROS_HOME (see conftest). Every test here starts a
process: all are marked slow.
"""

import os
import signal
import subprocess

from conftest import FK_TOL
from harness import NodeUnderTest
from ma1400_ik.client import find_executable, pose_msg
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.transforms import pose_errors
from ma1400_ik_interfaces.srv import SolveIK
import numpy as np
import pytest
from sensor_msgs.msg import JointState

CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'config', 'ma1400.yaml')
MODEL = RobotModel.from_yaml(CONFIG)               # what the node runs
Q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, 0.3])

pytestmark = pytest.mark.slow


def start(params_file=CONFIG, extra=(), executor='events'):
    env = dict(os.environ, MA1400_IK_EXECUTOR=executor)
    return subprocess.Popen([find_executable(), '--ros-args', '--params-file', params_file,
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)


def node_under_test(executor):
    """Start the installed node on CONFIG with the given executor, and a client beside it."""
    return NodeUnderTest(CONFIG, client_name='process_test_client',
                         env={'MA1400_IK_EXECUTOR': executor})


@pytest.mark.parametrize('executor', ['events', 'single'])
def test_service_and_stream_over_dds_then_sigint(executor):
    node = node_under_test(executor)
    try:
        T = MODEL.fk(Q0)
        request = SolveIK.Request(target=pose_msg(T), all_solutions=True)
        request.seed = JointState(name=MODEL.joint_names, position=list(Q0 + 0.01))
        r, _ = node.call(request)
        assert r is not None and r.success and len(r.solutions) >= 1
        np.testing.assert_allclose(r.solution.position, Q0, atol=1e-9)

        Ts = []
        for k in range(100):
            Tk = T.copy()
            Tk[2, 3] += 0.001 * k
            Ts.append(Tk)
        # connect(): one target answered end to end first, or the first answers can be lost.
        s = node.streamer(Ts, depth=10)
        sent = s.run(250.0, len(Ts), drain=5.0)
        assert list(s.got) == list(sent)                 # every one, in the order sent
        Q = s.positions(sent)
        pe, oe = pose_errors(MODEL.fk(Q), np.array(Ts))
        assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
        assert np.max(np.abs(np.diff(Q, axis=0))) < 0.01
    finally:
        code, err = node.stop()
    assert code == 0, err


@pytest.mark.parametrize('executor', ['events', 'single'])
def test_sigterm_is_a_clean_exit(executor):
    node = node_under_test(executor)            # it waits for the node's service
    code, err = node.stop(signal.SIGTERM)
    assert code == 0, err


def write(tmp_path, text):
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    return str(path)


BAD_FILES = {
    'unsupported_geometry': ('ma1400_ik:\n  ros__parameters:\n'
                             '    dh:\n      alpha: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n', 'alpha1'),
    'inverted_limits': ('ma1400_ik:\n  ros__parameters:\n    joint_limits:\n'
                        '      lower: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n'
                        '      upper: [0.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n', 'lower'),
    'wrong_type': ('ma1400_ik:\n  ros__parameters:\n    max_joint_step: fast\n',
                   'max_joint_step'),
    'int_for_double': ('ma1400_ik:\n  ros__parameters:\n    solver:\n      tolerance: 1\n',
                       'solver.tolerance'),
    'wrong_length': ('ma1400_ik:\n  ros__parameters:\n    dh:\n      a: [0.1, 0.2]\n',
                     'dh.a'),
}


@pytest.mark.parametrize('case', sorted(BAD_FILES))
def test_bad_parameter_file_stops_startup_with_one_line(tmp_path, case):
    text, words = BAD_FILES[case]
    proc = start(write(tmp_path, text))
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 2, (out, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0], err


def test_missing_parameter_file(tmp_path):
    proc = start(str(tmp_path / 'absent.yaml'))
    out, err = proc.communicate(timeout=30)
    assert proc.returncode != 0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and 'absent.yaml' in lines[0], err
