"""
ma1400_ik: inverse kinematics for the Yaskawa MA1400 (offset wrist), as a ROS 2 node.

- ``ma1400_ik.kinematics``: the ROS-free numpy core (FK, every IK solution, the paper's method).
- ``ma1400_ik.node``: the rclpy node (``ik_node``); ``ma1400_ik.conversions``: message helpers.
- ``ma1400_ik.demo``: the end-to-end weld-seam run; ``ma1400_ik.client``: what a client of the
  node needs (pose messages, a rate-paced streamer, the round-trip wait).
- ``ma1400_ik.paper_reproduction``: the paper's experiments (``ma1400-ik report``, ``figures``).

The benchmarks and stress runs are developer tools in ``tools/`` (not installed).
"""
