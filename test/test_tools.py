"""
The client helpers (ma1400_ik.client) and the developer tools (tools/, not installed).

The pose helpers run without a ROS graph; the echo baseline is started as a process (slow).
"""

import os
import subprocess
import sys
import time

from conftest import TOOLS
from harness import NodeUnderTest, seam_targets
from ma1400_ik.client import matrix_of_pose, pose_msg
from ma1400_ik.kinematics import RobotModel
import numpy as np
import pytest
import setuptools

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
#: A pose survives pose_msg -> matrix_of_pose to rounding (m, and rotation-matrix entries).
ROUND_TRIP_TOL = 1e-12


def test_pose_message_round_trip():
    model = RobotModel.ma1400()
    rng = np.random.default_rng(5)
    for q in rng.uniform(-2.0, 2.0, size=(50, 6)):
        T = model.fk(q)
        msg = pose_msg(T, frame_id='base_link')
        assert msg.header.frame_id == 'base_link'
        np.testing.assert_allclose(matrix_of_pose(msg), T, atol=ROUND_TRIP_TOL)
        np.testing.assert_allclose(matrix_of_pose(msg.pose), T, atol=ROUND_TRIP_TOL)


@pytest.mark.parametrize('field, value, words', [
    ('x', float('nan'), 'NaN'),
    ('w', 2.0, 'unit quaternion'),
])
def test_a_pose_the_node_refuses_is_an_error_naming_why(field, value, words):
    msg = pose_msg(np.eye(4))
    target = msg.pose.position if field == 'x' else msg.pose.orientation
    setattr(target, field, value)
    with pytest.raises(ValueError, match=words):
        matrix_of_pose(msg)


def test_tools_are_not_installed_and_the_reproduction_is():
    packages = setuptools.find_packages(ROOT, exclude=['test'])
    assert 'ma1400_ik.paper_reproduction' in packages
    assert not [p for p in packages if p.split('.')[0] == 'tools'], packages
    assert os.path.exists(os.path.join(TOOLS, 'harness.py'))
    text = open(os.path.join(ROOT, 'setup.py'), encoding='utf-8').read()
    assert 'bench' not in text.split('console_scripts')[1], 'a tool is installed as a script'


def test_turn_hunt_reports_a_pose_whose_turn_differs(monkeypatch, capsys):
    import hunt_turns
    # FLAT_REACH_BOUNDARY came from this seed's paper pose: it turns exactly now.
    assert hunt_turns.main(['--seed', '310825', '--count', '1']) == 0
    assert capsys.readouterr().out.splitlines()[-1] == 'turns 10 differ 0'
    # A solver that loses a row of every turned pose is caught at every turn.
    solve, turn = hunt_turns.solutions, hunt_turns.turned
    turned = []

    def turn_and_mark(model, T, angle, spin):
        turned.append(angle)
        return turn(model, T, angle, spin)

    def lossy(model, T):
        S = solve(model, T)
        return S[1:] if turned and turned.pop() is not None else S
    monkeypatch.setattr(hunt_turns, 'turned', turn_and_mark)
    monkeypatch.setattr(hunt_turns, 'solutions', lossy)
    hunt_turns.main(['--seed', '310825', '--count', '1'])
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == 'turns 10 differ 10'
    assert 'gives' in out[0] and 'theta [' in out[0]


def test_the_command_line_imports_no_ros():
    code = ('import sys, ma1400_ik.cli; '
            'bad = [m for m in sys.modules if m.startswith(("rclpy", "rosidl")) '
            'or m.endswith("_msgs")]; print(bad); sys.exit(1 if bad else 0)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.slow
def test_echo_baseline_has_its_own_name_and_answers():
    node = NodeUnderTest(command=[sys.executable, os.path.join(TOOLS, 'bench_node.py'),
                                  '--echo'], client_name='echo_test_client', service=False)
    try:
        end = time.monotonic() + 20.0
        while 'ma1400_ik_echo' not in node.client.get_node_names() \
                and time.monotonic() < end:
            node.spin_once(0.05)
        names = node.client.get_node_names()
        assert 'ma1400_ik_echo' in names and 'ma1400_ik' not in names, names
        s = node.streamer(seam_targets(RobotModel.ma1400())[:20])
        sent = s.run(250.0, 20)
        assert s.answered(sent) == list(sent)
    finally:
        code, err = node.stop()
    assert code == 0, err
