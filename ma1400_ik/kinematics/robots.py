"""
The two built-in arms, as parameter sets (dotted names, SI units: metres and radians).

- :data:`MA1400`: the real Yaskawa MA1400, in the joint convention of its ROS 2 driver
  (MotoROS2, which follows the ROS-Industrial Motoman URDFs). The node's default and
  ``config/ma1400.yaml``.
- :data:`WU2015`: Table I of Wu, Kung, Lee, Chen, "Inverse Kinematics of Robot Manipulators
  with Offset Wrist" (IEEE 2015), in the paper's own joint convention (its DH angles, with
  theta2 = q2 - 90 deg). The paper's cases, sweeps and figures use it;
  ``config/wu2015.yaml``. Its lengths are not the MA1400's (reach 150 + 760 +
  sqrt(220^2 + 870^2) = 1807 mm); they are those of RoboDK's MA1800 as modified DH in
  SaltworkerMLU/robotkinematicscatalogue (``Motoman_MA1800.py``).

Both use this project's DH family: standard DH, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i)
Rx(alpha_i)``, alpha = (-90, 0, -90, 90, -90, 0) deg, and
``theta = joint_sign * q + joint_offset + theta_offset``.
"""

import math

_D2R = math.pi / 180.0

#: The DH twist of the family (rad); both arms share it.
ALPHA = [-90 * _D2R, 0.0, -90 * _D2R, 90 * _D2R, -90 * _D2R, 0.0]
#: Joint 2 is zero with link 2 vertical: theta2 = q2 - 90 deg.
THETA_OFFSET = [0.0, -90 * _D2R, 0.0, 0.0, 0.0, 0.0]

# The real MA1400. Lengths (mm): a1 150, a2 614, a3 200, a5 30, d1 450 (mounting surface to
# axis 2), d4 640, d6 200 (axis 5 to the flange along axis 6); reach 150 + 614 +
# sqrt(200^2 + 640^2) = 1434 mm, Yaskawa's published MA1400 reach. Sources, which agree:
# - RoboDK's MA1400 model as modified DH in SaltworkerMLU/robotkinematicscatalogue,
#   robotkinematicscatalogue/inversekinematics/__6DOF/__industrialRobots/Motoman_MA1400.py
#   (its d1 is written 450 - 450: base at axis 2 height; 450 mm is the column height);
# - CloPeMa's clopema_ma1400_kinematics (CTU Prague, 2013; real MA1400 arms under ROS);
# - the MA1400 URDF of kleinma/ma1400_sim (urdf/ma1400/ma1400.urdf.xacro): its joint
#   origins are 450, 150, 614, 200, 640 (571 + 69), 30 and 200 mm apart.
# Joint convention: ROS-Industrial Motoman (ros-industrial/motoman, e.g.
# motoman_ma2010_support/urdf/ma2010_macro.xacro): at zero the arm stands upright, forearm
# horizontal, wrist straight; axes S +z, L +y, U -y, R -x, B -y, T -x, hence
# joint_sign (1, 1, -1, -1, -1, -1) against the DH angles. B = 0 is the straight wrist (the
# ROS-I convention); RoboDK and CloPeMa count B from the flange perpendicular to the
# forearm, which is B_robodk = B + 90 deg (test/test_kinematics_real.py checks this against
# RoboDK's model). To use their zero, set joint_offset to (0, 0, 0, 0, +pi/2, 0) and shift
# the B limits by +90 deg (test_kinematics_real.py checks this recipe too).
MA1400 = {
    'joint_names': ['joint_1_s', 'joint_2_l', 'joint_3_u', 'joint_4_r', 'joint_5_b',
                    'joint_6_t'],
    'dh.a': [0.150, 0.614, 0.200, 0.0, 0.030, 0.0],
    'dh.alpha': list(ALPHA),
    'dh.d': [0.450, 0.0, 0.0, 0.640, 0.0, 0.200],
    'dh.theta_offset': list(THETA_OFFSET),
    # Limits (deg) in the same convention as the joint values:
    # S +-170, L -90..+155, R +-150, T +-200: Yaskawa's MA1400 specification (as in RoboDK's
    #   model above).
    # U -83..+92: relative to L, as CloPeMa used on real MA1400s. Yaskawa's -175..+190 deg
    #   is measured against the ground (L and U combined), not against L (Yaskawa's
    #   engineer in ros-industrial/motoman issue 282 and PR 477).
    # B -135..+90: the specification's -45..+180 from the perpendicular flange, counted from
    #   the straight wrist (the same shift as motoman_ma2010_support's -135..+90 for the
    #   MA2010, whose specification gives the same B range).
    'joint_limits.lower': [-170 * _D2R, -90 * _D2R, -83 * _D2R, -150 * _D2R, -135 * _D2R,
                           -200 * _D2R],
    'joint_limits.upper': [170 * _D2R, 155 * _D2R, 92 * _D2R, 150 * _D2R, 90 * _D2R,
                           200 * _D2R],
    # Largest joint speeds (rad/s) of planned trajectories: S 220, L 200, U 220, R 185,
    # B 164, T 610 deg/s, from the MA1400 model of kleinma/ma1400_sim
    # (urdf/ma1400/ma1400.urdf.xacro, whose link offsets also give the lengths above:
    # 450, 150, 614, 200, 640, 30, 200 mm). Not yet checked against Yaskawa's datasheet.
    'joint_limits.velocity': [220 * _D2R, 200 * _D2R, 220 * _D2R, 185 * _D2R, 164 * _D2R,
                              610 * _D2R],
    'joint_sign': [1.0, 1.0, -1.0, -1.0, -1.0, -1.0],
    'joint_offset': [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}

# The paper's Table I (mm: a1 150, a2 760, a3 220, a5 45, d1 555, d4 870, d6 185) in the
# paper's convention (every joint_sign +1; theta2 = q2 - 90 deg). The paper gives no joint
# limits; these are the MA1400 specification's degrees applied to the paper's angles (the
# limits this project used for it from the start).
WU2015 = {
    'joint_names': ['joint_1_s', 'joint_2_l', 'joint_3_u', 'joint_4_r', 'joint_5_b',
                    'joint_6_t'],
    'dh.a': [0.150, 0.760, 0.220, 0.0, 0.045, 0.0],
    'dh.alpha': list(ALPHA),
    'dh.d': [0.555, 0.0, 0.0, 0.870, 0.0, 0.185],
    'dh.theta_offset': list(THETA_OFFSET),
    'joint_limits.lower': [-170 * _D2R, -90 * _D2R, -175 * _D2R, -150 * _D2R, -45 * _D2R,
                           -200 * _D2R],
    'joint_limits.upper': [170 * _D2R, 155 * _D2R, 190 * _D2R, 150 * _D2R, 180 * _D2R,
                           200 * _D2R],
    # The paper gives no speeds either: the MA1400's above.
    'joint_limits.velocity': [220 * _D2R, 200 * _D2R, 220 * _D2R, 185 * _D2R, 164 * _D2R,
                              610 * _D2R],
    'joint_sign': [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    'joint_offset': [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
}

#: The built-in arms by name (``RobotModel.builtin(name)``, ``ma1400-ik --robot``).
BUILTIN = {'ma1400': MA1400, 'wu2015': WU2015}
