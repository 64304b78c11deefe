"""
The main job: run the installed ``ik_node`` and stream a weld seam through it.

It starts the node with a parameter file, streams the seam as a client would, and reports.

The seam is a 0.3 m line and a half circle of 0.1 m radius at fixed tool orientation,
streamed on ``/ma1400_ik/target_pose`` at 250 Hz; the solutions come back on
``/ma1400_ik/joint_solution``. One ``/ma1400_ik/solve_ik`` call with ``all_solutions`` shows
every solution of a seam pose. Run it with ``./run.sh demo`` (or ``python -m
ma1400_ik.demo`` in a built, sourced workspace).
"""

import argparse
import math
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np

from .client import default_config, find_executable, pose_msg, SOLVE_SERVICE, Streamer
from .kinematics import RobotModel
from .kinematics.transforms import pose_errors

START_Q = np.array([0.0, 0.35, -0.25, 0.0, -1.2, 0.0])  # rad: torch down, seam in front


def seam(model, n_line, n_arc):
    """Tool poses (n_line + n_arc, 4, 4): a line along +y, then a half circle, fixed R."""
    T0 = model.fk(START_Q)
    Ts = np.repeat(T0[None], n_line + n_arc, axis=0)
    s = np.linspace(0.0, 1.0, n_line)
    Ts[:n_line, :3, 3] += np.outer(s, [0.0, 0.3, 0.0])
    end = Ts[n_line - 1, :3, 3]
    centre = end + np.array([0.1, 0.0, 0.0])
    angle = math.pi + np.linspace(0.0, math.pi, n_arc + 1)[1:]
    Ts[n_line:, :3, 3] = centre + 0.1 * np.stack(
        [np.cos(angle), -np.sin(angle), np.zeros_like(angle)], axis=-1)
    return Ts


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--config', default=None, help='node parameter file')
    parser.add_argument('--rate', type=float, default=250.0, help='targets per second')
    parser.add_argument('--seconds', type=float, default=4.0, help='length of the seam')
    args = parser.parse_args(argv)
    config = args.config or default_config()
    if config is None:
        raise SystemExit('no config/ma1400.yaml found; pass --config')
    model = RobotModel.from_yaml(config)
    n = max(2, int(args.rate * args.seconds))
    Ts = seam(model, n // 2, n - n // 2)

    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    node_proc = subprocess.Popen([find_executable(), '--ros-args', '--params-file', config])
    try:
        report = stream(model, Ts, args.rate)
        report += '\n' + plan_demo(model)
    finally:
        node_proc.send_signal(signal.SIGINT)
        try:
            code = node_proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node_proc.kill()
            code = 'killed'
    print(report)
    print('node stopped with SIGINT, exit code %s' % code)
    return 0 if code == 0 else 1


def stream(model, Ts, rate):
    """Send every pose at ``rate`` Hz, collect the answers, call the service; a report."""
    import rclpy
    from ma1400_ik_interfaces.srv import SolveIK
    from rclpy.node import Node

    rclpy.init()
    client = Node('ma1400_ik_demo_client')
    streamer = Streamer(client, lambda t: rclpy.spin_once(client, timeout_sec=t),
                        [pose_msg(T) for T in Ts])
    srv = client.create_client(SolveIK, SOLVE_SERVICE)
    try:
        if not srv.wait_for_service(timeout_sec=20.0):
            return 'the node did not come up within 20 s'
        # One answered target before streaming, or the first answers can be lost.
        streamer.connect()
        sent = streamer.run(rate, len(Ts))
        answers = {i: (streamer.got[i][0] - streamer.sent[i], np.array(streamer.got[i][1]))
                   for i in streamer.answered(sent)}
        # The node's seed is now the end of the seam: ask for every solution there.
        request = SolveIK.Request(all_solutions=True)
        request.target = streamer.messages[-1]
        future = srv.call_async(request)
        rclpy.spin_until_future_complete(client, future, timeout_sec=10.0)
        response = future.result()
    finally:
        client.destroy_node()
        rclpy.try_shutdown()
    return format_report(model, Ts, answers, response)


def format_report(model, Ts, answers, response):
    lines = ['ma1400_ik demo: a weld seam (0.3 m line + 0.1 m half circle, fixed tool '
             'orientation) streamed through the node']
    solved = sorted(answers)
    lines.append('  targets sent %d, solved %d' % (len(Ts), len(solved)))
    if solved:
        Q = np.array([answers[i][1] for i in solved])
        pe, oe = pose_errors(model.fk(Q), Ts[solved])
        rtt = np.array([answers[i][0] for i in solved]) * 1e3
        steps = np.max(np.abs(np.diff(Q, axis=0)), axis=1) if len(Q) > 1 else np.zeros(1)
        lines.append('  worst FK error (our own FK): %.2e m, %.2e rad' % (pe.max(), oe.max()))
        lines.append('  largest joint step between consecutive solutions: %.4f rad'
                     % steps.max())
        lines.append('  round trip (publish -> solution received): p50 %.2f ms, p99 %.2f ms'
                     % (np.percentile(rtt, 50), np.percentile(rtt, 99)))
    if response is None:
        lines.append('  solve_ik: no answer')
        return '\n'.join(lines)
    lines.append('  solve_ik(all_solutions) on the last seam pose: %s (code %d), %d solutions '
                 'within the limits:' % (response.message, response.error_code,
                                         len(response.solutions)))
    header = '    %-3s %-22s' % ('#', 'shoulder/elbow/wrist') + ''.join(
        '%9s' % n.replace('joint_', '') for n in model.joint_names) + '   FK err (m)'
    lines.append(header)
    for k, js in enumerate(response.solutions):
        q = np.array(js.position)
        b = model.branch_of(q)
        pe, _ = pose_errors(model.fk(q), Ts[-1])
        lines.append('    %-3d %-22s' % (k, '%s/%s/%s' % (b['shoulder'], b['elbow'], b['wrist']))
                     + ''.join('%9.2f' % math.degrees(v) for v in q) + '   %.1e' % pe)
    lines.append("    (joint values in degrees, nearest to the node's seed first)")
    return '\n'.join(lines)


def plan_demo(model, degrees=300.0, n=301, max_step=0.1):
    """
    Plan a torch turn the greedy chain cannot follow through ``~/plan_path``; a report.

    The torch turns ``degrees`` about its own axis, starting 10 deg below the T limit: the
    chain (``ik_path`` from there) runs into the limit, the planner starts T a winding lower.
    """
    import rclpy
    from ma1400_ik_interfaces.srv import PlanPath
    from rclpy.node import Node

    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, model.qlim[5, 1] - math.radians(10.0)])
    Q = np.repeat(q0[None], n, axis=0)
    Q[:, 5] += np.radians(np.linspace(0.0, degrees, n))
    Ts = model.fk(Q)
    _, ok = model.ik_path(Ts, q0, max_step=max_step)
    chain = int(np.argmin(ok)) if not ok.all() else n
    request = PlanPath.Request(max_joint_step=max_step, free_start=True)
    request.path.header.frame_id = 'base_link'
    request.path.poses = [pose_msg(T) for T in Ts]
    for i, msg in enumerate(request.path.poses):        # 100 deg/s of T
        msg.header.stamp.sec, msg.header.stamp.nanosec = i // 100, (i % 100) * 10000000
    rclpy.init()
    client = Node('ma1400_ik_demo_planner')
    try:
        srv = client.create_client(PlanPath, '/ma1400_ik/plan_path')
        if not srv.wait_for_service(timeout_sec=10.0):
            return '  plan_path: the service did not come up'
        start = time.perf_counter()
        future = srv.call_async(request)
        rclpy.spin_until_future_complete(client, future, timeout_sec=60.0)
        seconds = time.perf_counter() - start
        r = future.result()
    finally:
        client.destroy_node()
        rclpy.try_shutdown()
    if r is None:
        return '  plan_path: no answer'
    lines = ['ma1400_ik demo: a %g deg torch turn about the tool axis, from T = %.0f deg (10 '
             'deg below its limit), max_joint_step %g rad'
             % (degrees, math.degrees(q0[5]), max_step),
             '  greedy chain (ik_path from the start): fraction %.3f (%d of %d poses)'
             % (chain / n, chain, n),
             '  plan_path service: fraction %.3f, %d break(s), code %d, %.2f s round trip'
             % (r.fraction, len(r.breaks), r.error_code, seconds),
             '    %s' % r.message]
    if r.trajectory.points:
        t_first = math.degrees(r.trajectory.points[0].positions[5])
        lines.append('    T runs from %.1f to %.1f deg%s'
                     % (t_first, math.degrees(r.trajectory.points[-1].positions[5]),
                        ': the plan starts it a winding lower'
                        if t_first < math.degrees(q0[5]) - 180.0 else ''))
    return '\n'.join(lines)


if __name__ == '__main__':
    sys.exit(main())
