"""The parameter file and the model's validation: every bad entry is named."""

import math
import os
import subprocess
import sys

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.config import DEFAULTS, parameters_from_yaml
import numpy as np
import pytest
import yaml

CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'config', 'ma1400.yaml')


def write(tmp_path, params, node='ma1400_ik'):
    path = tmp_path / 'p.yaml'
    nested = {}
    for name, value in params.items():
        d = nested
        *parents, leaf = name.split('.')
        for key in parents:
            d = d.setdefault(key, {})
        d[leaf] = value
    path.write_text(yaml.safe_dump({node: {'ros__parameters': nested}}))
    return str(path)


def test_shipped_config_is_the_builtin_default():
    a, b = RobotModel.from_yaml(CONFIG), RobotModel.ma1400()
    q = np.array([0.3, -0.2, 0.5, 1.0, 0.7, -2.0])
    np.testing.assert_allclose(a.fk(q), b.fk(q), atol=1e-15)
    np.testing.assert_allclose(a.qlim, b.qlim, atol=1e-15)
    assert a.joint_names == b.joint_names == ['joint_1_s', 'joint_2_l', 'joint_3_u',
                                              'joint_4_r', 'joint_5_b', 'joint_6_t']


def test_limits_are_the_documented_degrees():
    m = RobotModel.ma1400()
    np.testing.assert_allclose(np.degrees(m.qlim), [[-170, 170], [-90, 155], [-175, 190],
                                                    [-150, 150], [-45, 180], [-200, 200]])


def test_wildcard_node_name_is_accepted(tmp_path):
    path = write(tmp_path, {'qos_depth': 5}, node='/**')
    assert parameters_from_yaml(path)['qos_depth'] == 5


@pytest.mark.parametrize('name, value, words', [
    ('dh.a', [0.15, 0.76], 'dh.a'),
    ('dh.alpha', [0.0] * 6, 'alpha1'),
    ('dh.d', [0.555, 0.1, 0.0, 0.87, 0.0, 0.185], 'd2'),
    ('dh.a', [0.15, 0.76, 0.22, 0.05, 0.045, 0.0], 'a4'),
    ('joint_limits.lower', [0.0, 0.0, 0.0, 0.0, 0.0, 4.0], 'lower'),
    ('joint_names', ['a', 'b'], 'joint_names'),
    ('joint_sign', [1.0, 1.0, 2.0, 1.0, 1.0, 1.0], 'joint_sign'),
    ('tool.quat_xyzw', [0.0, 0.0, 0.0, 2.0], 'unit quaternion'),
    ('solver.method', 'newton', 'solver.method'),
    ('solver.tolerance', 'tight', 'solver.tolerance'),
    ('max_joint_step', -1.0, 'max_joint_step'),
    ('qos_depth', 0, 'qos_depth'),
    ('dh.d', [0.555, 0.0, 0.0, 'x', 0.0, 0.185], 'dh.d'),
    ('unknown_key', 1.0, 'unknown parameter'),
])
def test_bad_entries_are_named(tmp_path, name, value, words):
    params = {name: value}
    with pytest.raises(ValueError, match=words):
        RobotModel.from_yaml(write(tmp_path, params))


def test_missing_or_malformed_files_are_named(tmp_path):
    with pytest.raises(ValueError, match='cannot read'):
        RobotModel.from_yaml(str(tmp_path / 'nope.yaml'))
    bad = tmp_path / 'bad.yaml'
    bad.write_text('ma1400_ik: [unclosed')
    with pytest.raises(ValueError, match='not valid YAML'):
        RobotModel.from_yaml(str(bad))
    other = tmp_path / 'other.yaml'
    other.write_text('some_node:\n  ros__parameters:\n    qos_depth: 3\n')
    with pytest.raises(ValueError, match='ros__parameters'):
        RobotModel.from_yaml(str(other))


def test_every_default_has_the_type_ros_needs():
    # ROS rejects an int where a double is declared: every number in the file is a float.
    params = parameters_from_yaml(CONFIG)
    for name, value in params.items():
        if isinstance(DEFAULTS[name], list) and not isinstance(DEFAULTS[name][0], str):
            assert all(isinstance(v, float) for v in value), name
        elif isinstance(DEFAULTS[name], float):
            assert isinstance(value, float), name


def test_alpha_in_the_file_is_radians():
    alpha = parameters_from_yaml(CONFIG)['dh.alpha']
    assert alpha[0] == pytest.approx(-math.pi / 2, abs=1e-15)


def test_core_does_not_import_ros():
    code = ('import sys, ma1400_ik.kinematics as k; k.RobotModel.ma1400(); '
            'bad = [m for m in sys.modules if m.startswith(("rclpy", "rosidl")) '
            'or m.endswith("_msgs")]; print(bad); sys.exit(1 if bad else 0)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
