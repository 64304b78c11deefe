# Parameters of the ma1400_ik node: the single source of truth, also read by
# RobotModel.from_yaml(). SI units: metres and radians. Every number is written as a float
# (ROS rejects 1 where a double is declared).
# '/**' (any node name, any namespace): a file keyed 'ma1400_ik:' would match only the node
# /ma1400_ik, and rcl would silently skip it for a node started in a namespace.
/**:
  ros__parameters:
    base_frame: base_link
    joint_names: [joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]
    # The real Yaskawa MA1400 (sources: ma1400_ik/kinematics/robots.py and the README's
    # "Driving a real MA1400"). Standard DH, A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),
    # alpha = (-90, 0, -90, 90, -90, 0) deg. Lengths (mm) a1 150, a2 614, a3 200, a5 30,
    # d1 450 (base_link = the mounting surface), d4 640, d6 200 (to the flange): reach
    # 1434 mm, as Yaskawa publishes; RoboDK's MA1400 model and CloPeMa's agree.
    dh:
      a: [0.15, 0.614, 0.2, 0.0, 0.03, 0.0]
      alpha: [-1.5707963267948966, 0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0.0]
      d: [0.45, 0.0, 0.0, 0.64, 0.0, 0.2]
      theta_offset: [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 0.0]
    # In the driver's convention (below): S +-170, L -90..+155, R +-150, T +-200 deg
    # (Yaskawa's MA1400 specification); U -83..+92 deg relative to L (CloPeMa's real
    # MA1400s; the specification's -175..+190 is against the ground, see ros-industrial/
    # motoman issue 282); B -135..+90 deg (the specification's -45..+180, counted from the
    # straight wrist, as motoman_ma2010_support does for the same wrist).
    joint_limits:
      lower: [-2.9670597283903604, -1.5707963267948966, -1.4486232791552935, -2.6179938779914944, -2.356194490192345, -3.490658503988659]
      upper: [2.9670597283903604, 2.705260340591211, 1.6057029118347832, 2.6179938779914944, 1.5707963267948966, 3.490658503988659]
      # Largest joint speeds (rad/s) of planned trajectories: S 220, L 200, U 220, R 185,
      # B 164, T 610 deg/s, from the MA1400 model of kleinma/ma1400_sim
      # (urdf/ma1400/ma1400.urdf.xacro); not yet checked against Yaskawa's datasheet.
      velocity: [3.839724354387525, 3.490658503988659, 3.839724354387525, 3.2288591161895095, 2.8623399732707004, 10.64650843716541]
    # DH angle = joint_sign * joint + joint_offset + theta_offset. The ROS-Industrial
    # Motoman convention that MotoROS2 reports: zero = upright, forearm horizontal, wrist
    # straight; axes S +z, L +y, U -y, R -x, B -y, T -x. For B = 0 at the flange
    # perpendicular to the forearm (RoboDK, CloPeMa, the specification's B range):
    # joint_offset [0, 0, 0, 0, +pi/2, 0] and B limits -45..+180 deg.
    joint_sign: [1.0, 1.0, -1.0, -1.0, -1.0, -1.0]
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
