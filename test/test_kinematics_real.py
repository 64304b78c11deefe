"""
The real MA1400: our FK against its published model, and the shipped URDFs against our FK.

The published model is RoboDK's MA1400 as modified (Craig) DH, in SaltworkerMLU/
robotkinematicscatalogue (``Motoman_MA1400.py``): rows (alpha_{i-1}, a_{i-1}, d_i,
theta_offset_i) in mm, joint inversions (1, 1, -1, -1, -1, -1), its base at axis-2 height
and B = 0 with the flange perpendicular to the forearm. It is written out here from those
numbers, sharing no code with the package.
"""

import math
import os

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.config import parameters_from_yaml, validate_parameters
from ma1400_ik.urdf import rpy_of, urdf_text
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
URDF_DIR = os.path.join(HERE, '..', 'urdf')

#: RoboDK's MA1400: alpha_{i-1} (rad), a_{i-1} (m), d_i (m), theta offset_i (rad).
ROBODK_MDH = [(0.0, 0.0, 0.0, 0.0),
              (-math.pi / 2, 0.150, 0.0, -math.pi / 2),
              (0.0, 0.614, 0.0, 0.0),
              (-math.pi / 2, 0.200, 0.640, 0.0),
              (math.pi / 2, 0.0, 0.0, math.pi / 2),
              (-math.pi / 2, 0.030, 0.200, 0.0)]
ROBODK_INVERSION = (1, 1, -1, -1, -1, -1)
#: Our B counts from the straight wrist, RoboDK's from the perpendicular flange.
ROBODK_B_SHIFT = math.pi / 2
FK_ATOL = 1e-12


def robodk_fk(q_robodk):
    """Craig's A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i), written out."""
    T = np.eye(4)
    for (alpha, a, d, offset), s, q in zip(ROBODK_MDH, ROBODK_INVERSION, q_robodk):
        th = s * q + offset
        ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(th), math.sin(th)
        A = np.array([[ct, -st, 0.0, a],
                      [st * ca, ct * ca, -sa, -sa * d],
                      [st * sa, ct * sa, ca, ca * d],
                      [0.0, 0.0, 0.0, 1.0]])
        T = T @ A
    return T


def test_fk_is_robodks_published_ma1400_up_to_base_height_and_tool_rotation():
    model = RobotModel.ma1400()
    rng = np.random.default_rng(9400)
    Q = rng.uniform(-math.pi, math.pi, (1000, 6))
    ours = model.fk(Q)
    theirs = np.array([robodk_fk(q + [0, 0, 0, 0, ROBODK_B_SHIFT, 0]) for q in Q])
    # One constant base offset and one constant flange rotation, fitted on the first pose
    # and then held fixed for the other 999.
    R_tool = theirs[0, :3, :3].T @ ours[0, :3, :3]
    offset = ours[0, :3, 3] - theirs[0, :3, 3]
    np.testing.assert_allclose(offset, [0.0, 0.0, 0.450], atol=FK_ATOL)   # d1: mount to axis 2
    np.testing.assert_allclose(R_tool, np.eye(3), atol=FK_ATOL)
    np.testing.assert_allclose(ours[:, :3, :3], theirs[:, :3, :3] @ R_tool, atol=FK_ATOL)
    np.testing.assert_allclose(ours[:, :3, 3], theirs[:, :3, 3] + offset, atol=FK_ATOL)


def test_zero_is_the_ros_industrial_home():
    # ROS-I Motoman convention: upright, forearm horizontal, wrist straight; the flange
    # 0.2 m beyond axis 5 along +x, the a5 offset 0.03 m up.
    T = RobotModel.ma1400().fk(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.150 + 0.640 + 0.200, 0.0,
                                          0.450 + 0.614 + 0.200 + 0.030], atol=1e-15)


@pytest.mark.parametrize('joint, axis', [
    # Small positive moves of U, R, B, T turn about -y, -x, -y, -x of the base at zero.
    (2, [0, -1, 0]), (3, [-1, 0, 0]), (4, [0, -1, 0]), (5, [-1, 0, 0]),
    (0, [0, 0, 1]), (1, [0, 1, 0])])
def test_axes_turn_as_the_driver_counts(joint, axis):
    model = RobotModel.ma1400()
    q = np.zeros(6)
    q[joint] = 1e-6
    R = model.fk(np.zeros(6))[:3, :3].T @ model.fk(q)[:3, :3]
    # The rotation vector of the small move, in the base frame.
    R_base = model.fk(np.zeros(6))[:3, :3] @ R @ model.fk(np.zeros(6))[:3, :3].T
    w = np.array([R_base[2, 1] - R_base[1, 2], R_base[0, 2] - R_base[2, 0],
                  R_base[1, 0] - R_base[0, 1]]) / 2e-6
    np.testing.assert_allclose(w, axis, atol=1e-6)


def test_rpy_round_trip_including_gimbal_lock():
    rng = np.random.default_rng(3)
    for pitch in list(rng.uniform(-1.5, 1.5, 50)) + [math.pi / 2, -math.pi / 2]:
        r, y = rng.uniform(-3, 3, 2)
        R = _rz(y) @ _ry(pitch) @ _rx(r)
        r2, p2, y2 = rpy_of(R)
        np.testing.assert_allclose(_rz(y2) @ _ry(p2) @ _rx(r2), R, atol=1e-12)


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.mark.parametrize('name', ['ma1400', 'wu2015'])
def test_shipped_urdf_is_generated_from_its_config(name):
    path = os.path.join(HERE, '..', 'config', name + '.yaml')
    velocity = validate_parameters(parameters_from_yaml(path))['joint_limits.velocity']
    with open(os.path.join(URDF_DIR, name + '.urdf'), encoding='utf-8') as f:
        assert f.read() == urdf_text(RobotModel.from_yaml(path), robot_name=name,
                                     velocity=velocity)


@pytest.mark.parametrize('name', ['ma1400', 'wu2015'])
def test_urdf_fk_equals_ours_in_an_independent_urdf_library(name):
    yourdfpy = pytest.importorskip('yourdfpy')
    model = RobotModel.from_yaml(os.path.join(HERE, '..', 'config', name + '.yaml'))
    robot = yourdfpy.URDF.load(os.path.join(URDF_DIR, name + '.urdf'),
                               load_meshes=False, build_collision_scene_graph=False)
    assert robot.actuated_joint_names == model.joint_names
    for joint, (lo, hi) in zip(model.joint_names, model.qlim):
        limit = robot.joint_map[joint].limit
        assert (limit.lower, limit.upper) == pytest.approx((lo, hi), abs=1e-15)
    rng = np.random.default_rng(11)
    Q = rng.uniform(model.qlim[:, 0], model.qlim[:, 1], (1000, 6))
    for q in Q:
        robot.update_cfg(q)
        T = robot.get_transform(frame_to='tool0', frame_from='base_link')
        np.testing.assert_allclose(T, model.fk(q), atol=1e-12)


def test_urdf_carries_a_tool_and_base():
    yourdfpy = pytest.importorskip('yourdfpy')
    from ma1400_ik.kinematics.config import DEFAULTS
    params = dict(DEFAULTS)
    params.update({'tool.xyz': [0.01, -0.02, 0.35], 'base.xyz': [0.5, 0.2, 0.8],
                   'tool.quat_xyzw': [0.0, math.sin(0.4), 0.0, math.cos(0.4)],
                   'base.quat_xyzw': [math.sin(0.3), 0.0, 0.0, math.cos(0.3)]})
    model = RobotModel.from_parameters(params)
    import io
    robot = yourdfpy.URDF.load(io.StringIO(urdf_text(model)), load_meshes=False,
                               build_collision_scene_graph=False)
    for q in np.random.default_rng(12).uniform(-2.0, 2.0, (100, 6)):
        robot.update_cfg(q)
        np.testing.assert_allclose(robot.get_transform('tool0', 'base_link'), model.fk(q),
                                   atol=1e-12)


def test_the_documented_switch_to_robodks_b_zero_is_robodks_model():
    # README and config/ma1400.yaml: joint_offset[4] = +pi/2 and B limits -45..+180 deg give
    # B counted from the perpendicular flange, RoboDK's (and the specification's) B.
    from ma1400_ik.kinematics.config import DEFAULTS
    params = dict(DEFAULTS, joint_offset=[0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0])
    params['joint_limits.lower'] = list(DEFAULTS['joint_limits.lower'])
    params['joint_limits.upper'] = list(DEFAULTS['joint_limits.upper'])
    params['joint_limits.lower'][4], params['joint_limits.upper'][4] = (math.radians(-45.0),
                                                                        math.radians(180.0))
    model = RobotModel.from_parameters(params)
    for q in np.random.default_rng(45).uniform(-math.pi, math.pi, (200, 6)):
        T = robodk_fk(q)
        T[2, 3] += 0.450                                   # RoboDK's base is at axis 2
        np.testing.assert_allclose(model.fk(q), T, atol=FK_ATOL)


def test_the_documented_tool_gives_ros_industrial_tool0_orientation():
    # README: tool.quat_xyzw (0.7071..., 0, 0.7071..., 0) turns our flange frame (z out of
    # the flange) into ROS-I's tool0 (x out of the flange): identity at zero.
    from ma1400_ik.kinematics.config import DEFAULTS
    h = 0.7071067811865476
    model = RobotModel.from_parameters(dict(DEFAULTS, **{'tool.quat_xyzw': [h, 0.0, h, 0.0]}))
    np.testing.assert_allclose(model.fk(np.zeros(6))[:3, :3], np.eye(3), atol=1e-15)
    q = np.zeros(6)
    q[5] = 0.3          # then T turns tool0 about its own x axis, -x of the base (axis -x)
    R = model.fk(q)[:3, :3]
    np.testing.assert_allclose(R[:, 0], [1.0, 0.0, 0.0], atol=1e-15)
