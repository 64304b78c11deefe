"""
Benchmark of the running node over DDS, beside a do-nothing rclpy echo node as the baseline.

Each node runs in its own process; this process streams targets at 1 kHz and at 250 Hz
and measures the round trip (publish -> JointState received), losses, and sequential
``solve_ik`` calls per second. The echo node answers both the stream and ``solve_ik`` with a
fixed message, so its figures are the floor rclpy and DDS set on this machine. The two nodes
run in turns (echo, ours, echo, ours, ...), and each ratio is the median of the rounds'
ratios, so a change of the shared machine's speed during the run falls on both. Run:
``python tools/bench_node.py`` in a built, sourced workspace (``./run.sh bench`` does it
all). ``--echo`` runs the echo node itself (the benchmark starts it so).
"""

import argparse
import os
import random
import signal
import subprocess
import sys
import time

from harness import NodeUnderTest, seam_targets
from ma1400_ik.client import default_config, find_executable, matrix_of_pose
from ma1400_ik.client import SOLUTION_TOPIC, TARGET_TOPIC
from ma1400_ik.kinematics import RobotModel
import numpy as np

#: The echo node's name: not the real node's, so the two are never confused in the graph.
ECHO_NODE = 'ma1400_ik_echo'


def echo_main():
    """
    Run a do-nothing node with the same topics, service and executor as the real one.

    PoseStamped in, a fixed JointState out; ``solve_ik`` answers every request with a fixed
    success, without IK.
    """
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from ma1400_ik.client import SOLVE_SERVICE
    from ma1400_ik_interfaces.srv import SolveIK
    from ma1400_ik.node import make_executor
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node(ECHO_NODE)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(JointState, SOLUTION_TOPIC, qos)
    names = ['joint_%d' % i for i in range(6)]

    def on_target(msg):
        out = JointState()
        out.header.stamp = msg.header.stamp
        out.name = names
        out.position = [0.0] * 6
        pub.publish(out)

    def on_solve(request, response):
        response.success, response.error_code = True, SolveIK.Response.SUCCESS
        response.message = 'echo'
        response.solution.name = names
        response.solution.position = [0.0] * 6
        return response

    node.create_subscription(PoseStamped, TARGET_TOPIC, on_target, qos)
    node.create_service(SolveIK, SOLVE_SERVICE, on_solve)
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
    return 0


def measure(label, cmd, Ts, runs, service_calls, model):
    """
    Start the node ``cmd``, stream ``Ts`` (cyclically) for each (rate_hz, seconds) of ``runs``.

    :return: (list of (rate, seconds, sent, answered, rtt_ms ndarray), calls per second or
        None).
    """
    from ma1400_ik_interfaces.srv import SolveIK
    from sensor_msgs.msg import JointState

    t = time.perf_counter()
    node = NodeUnderTest(command=cmd, client_name='bench_client', service=service_calls > 0)
    results = []
    if service_calls:
        print('  %-10s process start to its solve_ik service seen by this client: %.2f s '
              '(with DDS discovery)' % (label, time.perf_counter() - t), flush=True)
    try:
        s = node.streamer(Ts, depth=10)
        # Warm-up (seeds the node); then the stream continues along the seam without a jump.
        s.run(250.0, 250)
        for rate, seconds in runs:
            sent = s.run(rate, int(rate * seconds))
            got, rtt = len(s.answered(sent)), s.round_trips_ms(sent)
            results.append((rate, seconds, len(sent), got, rtt))
            print('  %-10s %6.0f Hz x %3.0f s: %6d sent, %6d answered (%.2f %%), round trip '
                  'p50 %.3f ms, p99 %.3f ms'
                  % (label, rate, seconds, len(sent), got, 100.0 * got / len(sent),
                     np.percentile(rtt, 50), np.percentile(rtt, 99)), flush=True)
        calls = None
        if service_calls:
            request = SolveIK.Request(target=s.messages[0])
            request.seed = JointState(name=model.joint_names, position=[
                float(v) for v in model.ik(matrix_of_pose(s.messages[0])).q])
            t = time.perf_counter()
            for _ in range(service_calls):
                # Spun by hand (NodeUnderTest.call): spin_until_future_complete costs
                # milliseconds per call in rclpy 7.1.6 and would measure the client.
                response, _ = node.call(request)
            calls = service_calls / (time.perf_counter() - t)
            print('  %-10s sequential solve_ik calls: %.0f calls/s (%s)'
                  % (label, calls, response.message if response else 'no answer'), flush=True)
    finally:
        node.stop()
    return results, calls


def start_to_ready(cmd, runs=7):
    """
    Start the node ``runs`` times; return the seconds from process start to its 'ready' log.

    The node logs 'ready' once its interfaces exist and its numba kernels are loaded.
    """
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        try:
            for line in proc.stderr:
                if 'ready:' in line:
                    times.append(time.perf_counter() - t)
                    break
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.communicate(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
    return times


def main(argv=None):
    parser = argparse.ArgumentParser(description='ma1400_ik node benchmark')
    parser.add_argument('--echo', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--fast-seconds', type=float, default=5.0,
                        help='1 kHz run length per round')
    parser.add_argument('--slow-seconds', type=float, default=20.0,
                        help='250 Hz run length per round')
    parser.add_argument('--service-calls', type=int, default=2000, help='per round')
    parser.add_argument('--rounds', type=int, default=3, help='turns of each node')
    args = parser.parse_args(argv)
    if args.echo:
        return echo_main()
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    config = default_config()
    model = RobotModel.from_yaml(config)
    Ts = seam_targets(model)
    runs = [(1000.0, args.fast_seconds), (250.0, args.slow_seconds)]
    print('node benchmark: round trip over DDS on this machine (client in its own process); '
          '%d rounds of echo node then ik_node' % args.rounds)
    node_cmd = [find_executable(), '--ros-args', '--params-file', config]
    echo_cmd = [sys.executable, os.path.abspath(__file__), '--echo']
    ready = start_to_ready(node_cmd)
    print('  ik_node    start to ready (process start to its "ready" log, numba kernels loaded '
          'from the warm cache): median %.2f s of %d starts (%s s)'
          % (float(np.median(ready)) if ready else float('nan'), len(ready),
             ', '.join('%.2f' % r for r in ready)), flush=True)
    rounds = []
    for k in range(args.rounds):
        print('  round %d' % (k + 1), flush=True)
        rounds.append((measure('echo node', echo_cmd, Ts, runs, args.service_calls, model),
                       measure('ik_node', node_cmd, Ts, runs, args.service_calls, model)))
    print("  over the %d rounds (median of the per-round ratios; each round's in brackets):"
          % args.rounds)
    for i, (rate, _) in enumerate(runs):
        ratios = [np.percentile(ours[0][i][4], 50) / np.percentile(echo[0][i][4], 50)
                  for echo, ours in rounds]
        print("  at %4.0f Hz: ik_node round-trip p50 is %.2fx the echo node's (%s)"
              % (rate, float(np.median(ratios)), ', '.join('%.2f' % r for r in ratios)))
    ours_calls = [ours[1] for _, ours in rounds]
    echo_calls = [echo[1] for echo, _ in rounds]
    print('  sequential solve_ik calls: ik_node %.0f calls/s, echo node %.0f calls/s (medians); '
          "ik_node's rate is %.2fx the echo's (%s)"
          % (float(np.median(ours_calls)), float(np.median(echo_calls)),
             float(np.median([o / e for o, e in zip(ours_calls, echo_calls)])),
             ', '.join('%.2f' % (o / e) for o, e in zip(ours_calls, echo_calls))))
    return 0


if __name__ == '__main__':
    sys.exit(main())
