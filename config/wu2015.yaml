# The arm of Wu, Kung, Lee, Chen, "Inverse Kinematics of Robot Manipulators with Offset
# Wrist" (IEEE 2015): its Table I in the paper's joint convention (DH angles, theta2 =
# q2 - 90 deg). Not the real MA1400: these are the lengths of RoboDK's MA1800
# (SaltworkerMLU/robotkinematicscatalogue, Motoman_MA1800.py), reach 1807 mm. For the paper's
# cases and figures, and RobotModel.wu2015(). SI units: metres and radians; every number a
# float (ROS rejects 1 where a double is declared).
# '/**' (any node name, any namespace): a file keyed 'ma1400_ik:' would match only the node
# /ma1400_ik, and rcl would silently skip it for a node started in a namespace.
/**:
  ros__parameters:
    base_frame: base_link
    joint_names: [joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]
    # Standard DH, A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i): the paper's Table I.
    # alpha = (-90, 0, -90, 90, -90, 0) deg; joint 2 is zero with link 2 vertical.
    dh:
      a: [0.150, 0.760, 0.220, 0.0, 0.045, 0.0]
      alpha: [-1.5707963267948966, 0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0.0]
      d: [0.555, 0.0, 0.0, 0.870, 0.0, 0.185]
      theta_offset: [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 0.0]
    # The paper gives no limits or speeds: the MA1400 specification's limits (S +-170,
    # L -90..155, U -175..190, R +-150, B -45..180, T +-200 deg, in the paper's angles) and
    # the MA1400's joint speeds (robots.py: S 220, L 200, U 220, R 185, B 164, T 610 deg/s).
    joint_limits:
      lower: [-2.9670597283903604, -1.5707963267948966, -3.0543261909900767, -2.6179938779914944, -0.7853981633974483, -3.490658503988659]
      upper: [2.9670597283903604, 2.705260340591211, 3.3161255787892263, 2.6179938779914944, 3.141592653589793, 3.490658503988659]
      velocity: [3.839724354387525, 3.490658503988659, 3.839724354387525, 3.2288591161895095, 2.8623399732707004, 10.64650843716541]
    # DH angle = joint_sign * joint + joint_offset + theta_offset.
    joint_sign: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    joint_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    # The tool point in the flange frame, and the DH base frame in base_frame.
    tool:
      xyz: [0.0, 0.0, 0.0]
      quat_xyzw: [0.0, 0.0, 0.0, 1.0]
    base:
      xyz: [0.0, 0.0, 0.0]
      quat_xyzw: [0.0, 0.0, 0.0, 1.0]
    home: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    solver:
      method: robust        # robust | paper
      tolerance: 1.0e-10    # FK acceptance of every solution, m and rad
    max_joint_step: 0.5     # rad; refuse larger moves from the seed (0.0 = no limit)
    seed_source: last_solution   # last_solution | joint_states
    qos_depth: 50            # reliable keep-last queue of the topics (newest wins on overload)
