"""
ma1400_ik: inverse kinematics for the Yaskawa MA1400 (offset wrist), as a ROS 2 node.

- ``ma1400_ik.kinematics``: the ROS-free numpy core (FK, every IK solution, the paper's method).
- ``ma1400_ik.node``: the rclpy node (``ik_node``); ``ma1400_ik.conversions``: message helpers.
- ``ma1400_ik.demo``: the end-to-end weld-seam run; ``ma1400_ik.bench``: the benchmarks.
"""
