"""
Benchmark of the running node over DDS, beside a do-nothing rclpy echo node as the baseline.

Each node runs in its own process; this process streams targets at 1 kHz and at 250 Hz
and measures the round trip (publish -> JointState received), losses, and sequential
``solve_ik`` calls per second. Run: ``python -m ma1400_ik.bench_node`` in a built, sourced
workspace (``./run.sh bench`` does it all).
"""

import argparse
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np

from .demo import find_executable, pose_msg, seam
from .kinematics import RobotModel


def echo_main():
    """Run a do-nothing node with the same topics and executor: PoseStamped in, JointState out."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node('ma1400_ik')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(JointState, '~/joint_solution', qos)
    names = ['joint_%d' % i for i in range(6)]

    def on_target(msg):
        out = JointState()
        out.header.stamp = msg.header.stamp
        out.name = names
        out.position = [0.0] * 6
        pub.publish(out)

    node.create_subscription(PoseStamped, '~/target_pose', on_target, qos)
    from .node import make_executor
    executor = make_executor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def stream(executor, pub, answers, messages, rate, seconds, start):
    """
    Publish messages[start:] (cyclically) at ``rate`` Hz for ``seconds``.

    :return: (sent, received, rtt_ms array, next start index).
    """
    answers.clear()
    sent = {}
    period = 1.0 / rate
    n = int(rate * seconds)
    t_next = time.perf_counter()
    for i in range(n):
        while True:
            wait = t_next - time.perf_counter()
            if wait <= 0.0:
                break
            executor.spin_once(timeout_sec=wait)
        msg = messages[(start + i) % len(messages)]
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + i // 1000000, i % 1000000
        sent[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = time.perf_counter()
        pub.publish(msg)
        t_next += period
    end = time.monotonic() + 2.0
    while len(answers) < n and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    rtt = np.array([answers[k] - sent[k] for k in answers if k in sent]) * 1e3
    return n, len(answers), rtt, start + n


def measure(label, cmd, messages, runs, service_calls, model):
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from ma1400_ik_interfaces.srv import SolveIK
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from .node import make_executor

    proc = subprocess.Popen(cmd)
    rclpy.init()
    client = rclpy.create_node('bench_client')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    answers = {}
    client.create_subscription(
        JointState, '/ma1400_ik/joint_solution',
        lambda m: answers.__setitem__((m.header.stamp.sec, m.header.stamp.nanosec),
                                      time.perf_counter()), qos)
    pub = client.create_publisher(PoseStamped, '/ma1400_ik/target_pose', qos)
    executor = make_executor()          # the client spins what the node spins
    executor.add_node(client)
    results = []
    try:
        end = time.monotonic() + 20.0
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        time.sleep(0.5)
        # Warm-up (seeds the node); then the stream continues along the seam without a jump.
        start = stream(executor, pub, answers, messages, 250.0, 1.0, 0)[3]
        for rate, seconds in runs:
            sent, got, rtt, start = stream(executor, pub, answers, messages, rate, seconds,
                                           start)
            results.append((rate, seconds, sent, got, rtt))
            print('  %-10s %6.0f Hz x %3.0f s: %6d sent, %6d answered (%.2f %%), round trip '
                  'p50 %.3f ms, p99 %.3f ms'
                  % (label, rate, seconds, sent, got, 100.0 * got / sent,
                     np.percentile(rtt, 50), np.percentile(rtt, 99)), flush=True)
        calls = None
        if service_calls:
            srv = client.create_client(SolveIK, '/ma1400_ik/solve_ik')
            srv.wait_for_service(timeout_sec=10.0)
            request = SolveIK.Request(target=messages[0])
            request.seed = JointState(name=model.joint_names, position=[
                float(v) for v in model.ik(_matrix(messages[0])).q])
            t = time.perf_counter()
            for _ in range(service_calls):
                # spin_once until done: spin_until_future_complete costs milliseconds per
                # call in rclpy 7.1.6 and would measure the client, not the node.
                future = srv.call_async(request)
                while not future.done():
                    executor.spin_once(timeout_sec=0.1)
            calls = service_calls / (time.perf_counter() - t)
            print('  %-10s sequential solve_ik calls: %.0f calls/s (%s)'
                  % (label, calls, future.result().message), flush=True)
    finally:
        executor.shutdown()
        client.destroy_node()
        rclpy.try_shutdown()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    return results, calls


def _matrix(msg):
    from .kinematics.transforms import make_transform, quat_xyzw_to_matrix
    p, o = msg.pose.position, msg.pose.orientation
    return make_transform((p.x, p.y, p.z), quat_xyzw_to_matrix((o.x, o.y, o.z, o.w)))


def main(argv=None):
    parser = argparse.ArgumentParser(description='ma1400_ik node benchmark')
    parser.add_argument('--echo', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--fast-seconds', type=float, default=10.0, help='1 kHz run length')
    parser.add_argument('--slow-seconds', type=float, default=60.0, help='250 Hz run length')
    parser.add_argument('--service-calls', type=int, default=2000)
    args = parser.parse_args(argv)
    if args.echo:
        return echo_main()
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    here = os.path.dirname(os.path.abspath(__file__))
    config = os.path.join(here, '..', 'config', 'ma1400.yaml')
    model = RobotModel.from_yaml(config)
    # A back-and-forth seam so the stream can run as long as asked.
    Ts = seam(model, 500, 500)
    Ts = np.concatenate([Ts, Ts[::-1]])
    from geometry_msgs.msg import PoseStamped
    messages = [pose_msg(PoseStamped, T) for T in Ts]
    runs = [(1000.0, args.fast_seconds), (250.0, args.slow_seconds)]
    print('node benchmark: round trip over DDS on this machine (client in its own process)')
    echo, _ = measure('echo node', [sys.executable, '-m', 'ma1400_ik.bench_node', '--echo'],
                      messages, runs, 0, model)
    ours, calls = measure('ik_node', [find_executable(), '--ros-args', '--params-file', config],
                          messages, runs, args.service_calls, model)
    for (rate, _, _, _, rtt_e), (_, _, sent, got, rtt_o) in zip(echo, ours):
        print("  at %4.0f Hz: ik_node round-trip p50 is %.2fx the echo node's"
              % (rate, np.percentile(rtt_o, 50) / np.percentile(rtt_e, 50)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
