"""
joint_states from the robot reach the installed node whatever their reliability.

MotoROS2 publishes joint_states best effort (the sensor-data profile); other drivers and
``joint_state_publisher`` publish reliable. Either must seed an unseeded ``solve_ik`` call on
the real executable, talked to over DDS from this (another) process.
"""

import os
import subprocess
import time

from ma1400_ik.client import find_executable, pose_msg
from ma1400_ik.kinematics import RobotModel
from ma1400_ik_interfaces.srv import SolveIK
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG = os.path.join(HERE, '..', 'config', 'ma1400.yaml')
MODEL = RobotModel.ma1400()
#: The robot's joint state (wrist flipped); the target is its own pose, so seeded from it
#: the answer is it, while a cold start answers the unflipped wrist, nearer home.
Q_ROBOT = np.array([0.4, 0.6, -0.3, 2.2, 0.8, -1.5])


@pytest.mark.slow
@pytest.mark.parametrize('reliability', [ReliabilityPolicy.BEST_EFFORT,
                                         ReliabilityPolicy.RELIABLE],
                         ids=['best_effort', 'reliable'])
def test_a_joint_states_publisher_seeds_an_unseeded_call(reliability):
    T = MODEL.fk(Q_ROBOT)
    # Without the joint_states seed the node would not answer Q_ROBOT: the test can fail.
    for unseeded in (MODEL.ik(T), MODEL.ik(T, seed=MODEL.home, max_step=0.5)):
        assert not (unseeded.success and np.allclose(unseeded.q, Q_ROBOT, atol=1e-6))

    # seed_source joint_states: every unseeded call takes the newest joint_states received.
    proc = subprocess.Popen([find_executable(), '--ros-args', '--params-file', CONFIG,
                             '-p', 'seed_source:=joint_states'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('joint_states_qos_test', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        pub = node.create_publisher(JointState, 'joint_states',
                                    QoSProfile(depth=10, reliability=reliability))
        client = node.create_client(SolveIK, '/ma1400_ik/solve_ik')
        assert client.wait_for_service(timeout_sec=20.0), 'solve_ik never appeared'
        state = JointState(name=list(MODEL.joint_names), position=Q_ROBOT.tolist())
        request = SolveIK.Request(target=pose_msg(T))
        answer, deadline = None, time.monotonic() + 15.0
        while time.monotonic() < deadline:
            state.header.stamp = node.get_clock().now().to_msg()
            pub.publish(state)
            executor.spin_once(timeout_sec=0.05)
            future = client.call_async(request)
            executor.spin_until_future_complete(future, timeout_sec=2.0)
            answer = future.result()
            if answer is not None and answer.success and np.allclose(
                    answer.solution.position, Q_ROBOT, atol=1e-9):
                break
        assert answer is not None and answer.success, answer
        np.testing.assert_allclose(answer.solution.position, Q_ROBOT, atol=1e-9)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        proc.terminate()
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
