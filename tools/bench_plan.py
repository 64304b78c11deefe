"""
Benchmark of whole-seam planning: a 10,000-waypoint seam in one call, beside ``ik_path``.

Prints waypoints/s of ``RobotModel.plan_path`` (and of its two parts: ``ik_all_many`` and
the dynamic programme), of ``ik_path`` on the same seam, and the round trip of the node's
``~/plan_path`` service for it (``--no-node`` skips that). Run it in a built, sourced
workspace: ``python tools/bench_plan.py``. Figures from a shared machine are indicative only.
"""

import argparse
import datetime
import os
import platform
import random
import signal
import subprocess
import sys
import time

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.planning import solve_layers
import numpy as np


def seam(model, n):
    """Make a smooth seam of ``n`` poses from FK of joint vectors (every joint swinging)."""
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, 0.3])
    s = np.linspace(0.0, 1.0, n)[:, None]
    amplitude = np.array([0.4, 0.2, 0.2, 0.6, 0.3, 2.5])
    Q = q0 + amplitude * np.sin(2.0 * np.pi * s * np.array([1.0, 2.0, 1.5, 1.0, 2.5, 1.0]))
    return Q[0], model.fk(Q)


def best_of(repeats, fn):
    """Run ``fn`` ``repeats`` times; return the fastest wall time (s) and the last result."""
    best, out = float('inf'), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def node_round_trip(Ts, max_step):
    """Start the installed node, call ~/plan_path once with the seam; (seconds, response)."""
    import rclpy
    from ma1400_ik.client import default_config, find_executable, pose_msg
    from ma1400_ik_interfaces.srv import PlanPath
    from rclpy.node import Node

    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    proc = subprocess.Popen([find_executable(), '--ros-args', '--params-file',
                             default_config()], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    rclpy.init()
    client = Node('bench_plan_client')
    try:
        srv = client.create_client(PlanPath, '/ma1400_ik/plan_path')
        if not srv.wait_for_service(timeout_sec=20.0):
            return None, None
        request = PlanPath.Request(max_joint_step=max_step, free_start=True,
                                   cartesian_speed=0.1)
        request.path.header.frame_id = 'base_link'
        request.path.poses = [pose_msg(T) for T in Ts]
        start = time.perf_counter()
        future = srv.call_async(request)
        rclpy.spin_until_future_complete(client, future, timeout_sec=600.0)
        return time.perf_counter() - start, future.result()
    finally:
        client.destroy_node()
        rclpy.try_shutdown()
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--waypoints', type=int, default=10000)
    parser.add_argument('--max-step', type=float, default=0.1, help='rad')
    parser.add_argument('--repeats', type=int, default=1)
    parser.add_argument('--no-node', action='store_true', help='skip the service round trip')
    args = parser.parse_args(argv)
    model = RobotModel.ma1400()
    q_start, Ts = seam(model, args.waypoints)
    n = len(Ts)
    print('whole-seam planning, %d waypoints, max_step %g rad; %s, %s, Python %s'
          % (n, args.max_step, datetime.date.today().isoformat(), platform.machine(),
             platform.python_version()))
    print('(shared machine: figures are indicative only)')

    model.plan_path(Ts[:20], max_step=args.max_step)      # kernels loaded before timing
    t_plan, plan = best_of(args.repeats, lambda: model.plan_path(Ts, max_step=args.max_step))
    t_all, (S, counts) = best_of(args.repeats, lambda: model.ik_all_many(Ts))
    layers = np.split(S, np.cumsum(counts)[:-1])
    t_dp, _ = best_of(args.repeats, lambda: solve_layers(layers, None, args.max_step,
                                                         'max_abs', np.ones(6)))
    t_chain, (Q, ok) = best_of(args.repeats,
                               lambda: model.ik_path(Ts, q_start, max_step=args.max_step))
    k = np.array([L.shape[0] for L in layers])
    rows = [('plan_path (one call)', t_plan, '%s, %d breaks, largest step %.4f rad'
             % (plan.status, plan.breaks.size, plan.largest_step())),
            ('  of which ik_all_many', t_all, 'k = %d..%d nodes per waypoint, mean %.1f'
             % (k.min(), k.max(), k.mean())),
            ('  of which the DP', t_dp, 'O(N k^2), one compiled kernel'),
            ('ik_path (greedy chain)', t_chain, 'fraction solved %.3f' % ok.mean())]
    if not args.no_node:
        seconds, response = node_round_trip(Ts, args.max_step)
        if response is None:
            print('node: ~/plan_path did not answer')
        else:
            rows.append(('~/plan_path round trip', seconds, 'code %d, fraction %.3f, %d points'
                         % (response.error_code, response.fraction,
                            len(response.trajectory.points))))
    print('%-28s %10s %14s   %s' % ('', 'seconds', 'waypoints/s', ''))
    for name, seconds, note in rows:
        print('%-28s %10.3f %14.0f   %s' % (name, seconds, n / seconds, note))
    return 0


if __name__ == '__main__':
    sys.exit(main())
