"""Forward kinematics: hand-checked poses, batches, the joint convention, tool and base."""

import math

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.config import DEFAULTS
from ma1400_ik.kinematics.transforms import make_transform, pose_matrix, quat_xyzw_to_matrix
import numpy as np
import pytest


#: Lengths (m) of each built-in arm, written out here from their sources (not read from
#: the package): a1, a2, a3, a5, d1, d4, d6.
LENGTHS = {'ma1400': (0.150, 0.614, 0.200, 0.030, 0.450, 0.640, 0.200),
           'wu2015': (0.150, 0.760, 0.220, 0.045, 0.555, 0.870, 0.185)}


@pytest.fixture
def lengths(model):
    for name, values in LENGTHS.items():
        if np.allclose(model.dh.a[[0, 1, 2, 4]], values[:4]):
            return values
    raise AssertionError('unknown arm')


def test_zero_pose_by_hand(model, lengths):
    # Link 2 vertical (d1 + a2 + a3 high), forearm forward (a1 + d4), the a5 offset up, the
    # flange d6 further forward; tool z forward, tool x up.
    a1, a2, a3, a5, d1, d4, d6 = lengths
    T = model.fk(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [a1 + d4 + d6, 0.0, d1 + a2 + a3 + a5], atol=1e-15)
    np.testing.assert_allclose(T[:3, :3], [[0, 0, 1], [0, -1, 0], [1, 0, 0]], atol=1e-15)


def test_joint1_turns_the_arm_about_z(model, lengths):
    a1, a2, a3, a5, d1, d4, d6 = lengths
    T = model.fk([math.pi / 2, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(T[:3, 3], [0.0, a1 + d4 + d6, d1 + a2 + a3 + a5], atol=1e-15)


def test_joint2_forward_by_90_deg_lays_link_2_flat(model, lengths):
    # L = +90 deg: link 2 points forward; the forearm then points down.
    a1, a2, a3, a5, d1, d4, d6 = lengths
    T = model.fk([0, math.pi / 2, 0, 0, 0, 0])
    np.testing.assert_allclose(T[:3, 3], [a1 + a2 + a3 + a5, 0.0, d1 - d4 - d6], atol=1e-15)


def test_batch_matches_single(model):
    Q = np.random.default_rng(3).uniform(-3, 3, size=(20, 6))
    T = model.fk(Q)
    assert T.shape == (20, 4, 4)
    for q, Ti in zip(Q, T):
        np.testing.assert_allclose(model.fk(q), Ti, atol=1e-15)


def test_plain_python_fk_matches_numpy(model):
    theta = np.random.default_rng(4).uniform(-3, 3, size=6)
    m = model.dh.fk_list(theta.tolist())
    T = model.dh.fk(theta)
    np.testing.assert_allclose(np.reshape(m[:9], (3, 3)), T[:3, :3], atol=1e-15)
    np.testing.assert_allclose(m[9:], T[:3, 3], atol=1e-15)


def test_joint_sign_and_offset_map_onto_dh_angles():
    params = dict(DEFAULTS)
    params['joint_sign'] = [1.0, 1.0, -1.0, 1.0, -1.0, 1.0]
    params['joint_offset'] = [0.0, 0.1, 0.0, 0.0, 0.2, 0.0]
    flipped = RobotModel.from_parameters(params)
    plain = RobotModel.from_parameters(dict(DEFAULTS, joint_sign=[1.0] * 6))
    q = np.array([0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    q_plain = q * np.array(params['joint_sign']) + np.array(params['joint_offset'])
    np.testing.assert_allclose(flipped.fk(q), plain.fk(q_plain), atol=1e-15)


def test_tool_and_base_compose():
    model = RobotModel.ma1400()
    params = dict(DEFAULTS)
    params['tool.xyz'] = [0.01, 0.02, 0.3]
    params['tool.quat_xyzw'] = [0.0, math.sin(0.2), 0.0, math.cos(0.2)]
    params['base.xyz'] = [1.0, -2.0, 0.5]
    params['base.quat_xyzw'] = [0.0, 0.0, math.sin(0.5), math.cos(0.5)]
    tooled = RobotModel.from_parameters(params)
    q = np.array([0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    tool = make_transform(params['tool.xyz'], quat_xyzw_to_matrix(params['tool.quat_xyzw']))
    base = make_transform(params['base.xyz'], quat_xyzw_to_matrix(params['base.quat_xyzw']))
    np.testing.assert_allclose(tooled.fk(q), base @ model.fk(q) @ tool, atol=1e-14)


@pytest.mark.parametrize('bad', [np.zeros(5), np.zeros((2, 7)), np.zeros((2, 3, 6))])
def test_fk_rejects_wrong_shapes(model, bad):
    with pytest.raises(ValueError, match='shape'):
        model.fk(bad)


def test_one_step_pose_matrix_matches_make_transform():
    rng = np.random.default_rng(5)
    for _ in range(50):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        xyz = rng.uniform(-2.0, 2.0, 3)
        np.testing.assert_array_equal(pose_matrix(xyz, quat),
                                      make_transform(xyz, quat_xyzw_to_matrix(quat)))
