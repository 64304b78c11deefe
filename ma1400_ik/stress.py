"""
Reliability runs against the real ``ik_node`` over DDS: fuzz, flood and soak.

- ``fuzz``: SolveIK requests drawn from valid, unreachable and malformed ones; every request
  must be answered with the error code this module's oracle expects, every success must
  pass our own FK, and the node must stay up.
- ``flood``: targets at a high rate mixed with service calls and live parameter changes;
  reports the service round trip during the flood and checks the published solutions.
- ``soak``: a long 250 Hz stream plus 10 Hz service calls; reports losses, unanswered calls,
  latency per minute and the node's resident memory growth.

``python -m ma1400_ik.stress fuzz|flood|soak [...]`` prints figures; the test suite runs
short versions of each and asserts the invariants (never the timings).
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

from .demo import find_executable, pose_msg, wait_for_round_trip
from .kinematics import RobotModel
from .kinematics.transforms import pose_errors

CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'config',
                      'ma1400.yaml')
FK_TOL = 1e-10


class NodeUnderTest:
    """The installed ik_node in its own process, and a client node in this one."""

    def __init__(self, config=CONFIG, start_node=True, client_name='stress_client'):
        import rclpy
        from ma1400_ik_interfaces.srv import SolveIK
        from .node import make_executor
        self.proc = None
        if start_node:
            self.proc = subprocess.Popen([find_executable(), '--ros-args', '--params-file',
                                          config], stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE, text=True)
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.client = rclpy.create_node(client_name, context=self.context)
        self.executor = make_executor(self.context)      # what the node spins
        self.executor.add_node(self.client)
        self.srv = self.client.create_client(SolveIK, '/ma1400_ik/solve_ik')
        if not self.srv.wait_for_service(timeout_sec=30.0):
            raise RuntimeError('ik_node did not come up')

    def call(self, request, timeout=10.0):
        """One service call; returns (response or None, seconds)."""
        t = time.perf_counter()
        future = self.srv.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return (future.result() if future.done() else None), time.perf_counter() - t

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def rss_mb(self):
        """Resident memory of the node process (MB), from /proc."""
        with open('/proc/%d/status' % self.proc.pid) as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
        return float('nan')

    def set_parameters(self, params):
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        if not hasattr(self, '_params_client'):
            self._params_client = self.client.create_client(
                SetParameters, '/ma1400_ik/set_parameters')
            self._params_client.wait_for_service(timeout_sec=10.0)
        request = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in params.items()])
        future = self._params_client.call_async(request)
        end = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def stop(self, sig=signal.SIGINT):
        """Stop the node with ``sig``; returns (exit code, stderr)."""
        import rclpy
        self.executor.shutdown()
        self.client.destroy_node()
        rclpy.try_shutdown(context=self.context)
        if self.proc is None:
            return 0, ''
        if self.alive():
            self.proc.send_signal(sig)
        try:
            _, err = self.proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
            return 'killed', err
        return self.proc.returncode, err


# ------------------------------------------------------------------------------ fuzz

def fuzz_request(model, rng):
    """
    Draw one SolveIK request and the error code the node must answer it with.

    :return: (request, expected_code, category).
    """
    from geometry_msgs.msg import PoseStamped
    from ma1400_ik_interfaces.srv import SolveIK
    from sensor_msgs.msg import JointState
    R = SolveIK.Response
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    q = lo + (hi - lo) * rng.uniform(size=6)
    request = SolveIK.Request(target=pose_msg(PoseStamped, model.fk(q)),
                              all_solutions=bool(rng.uniform() < 0.2))
    kind = rng.choice(['valid', 'valid_seed', 'far_seed', 'unreachable', 'huge', 'nan_pose',
                       'zero_quat', 'nonunit_quat', 'frame', 'seed_names', 'seed_length',
                       'seed_nan', 'seed_duplicate', 'empty'])
    seed = None
    p, o = request.target.pose.position, request.target.pose.orientation
    if kind == 'valid_seed':
        seed = q + rng.uniform(-0.05, 0.05, 6)
        names = list(model.joint_names)
        order = rng.permutation(6)
        request.seed = JointState(name=[names[i] for i in order] + ['gripper'],
                                  position=[float(seed[i]) for i in order] + [0.0])
    elif kind == 'far_seed':
        seed = q + 1.0
        request.seed = JointState(name=model.joint_names, position=[float(v) for v in seed])
    elif kind == 'unreachable':
        p.x, p.y, p.z = (float(v) for v in rng.uniform(3.0, 100.0, 3))
    elif kind == 'huge':
        p.x = float(rng.choice([1e300, -1e308, 1e30]))
    elif kind == 'nan_pose':
        setattr(p if rng.uniform() < 0.5 else o, rng.choice(['x', 'y', 'z']),
                float(rng.choice([math.nan, math.inf, -math.inf])))
        return request, R.INVALID_POSE, kind
    elif kind == 'zero_quat':
        o.x = o.y = o.z = o.w = 0.0
        return request, R.INVALID_POSE, kind
    elif kind == 'nonunit_quat':
        k = float(rng.choice([0.5, 0.99, 1.01, 2.0]))
        o.x, o.y, o.z, o.w = o.x * k, o.y * k, o.z * k, o.w * k
        return request, R.INVALID_POSE, kind
    elif kind == 'frame':
        request.target.header.frame_id = str(rng.choice(['tool0', 'world', 'base']))
        return request, R.INVALID_FRAME, kind
    elif kind in ('seed_names', 'seed_length', 'seed_nan', 'seed_duplicate'):
        names, pos = list(model.joint_names), [0.1] * 6
        if kind == 'seed_names':
            names[int(rng.integers(6))] = 'elbow'
        elif kind == 'seed_length':
            pos = pos[:int(rng.integers(1, 6))]
        elif kind == 'seed_nan':
            pos[int(rng.integers(6))] = float(rng.choice([math.nan, math.inf]))
        else:
            names[1] = names[0]
        request.seed = JointState(name=names, position=pos)
        return request, R.INVALID_SEED, kind
    elif kind == 'empty':
        request = SolveIK.Request()
    T, _ = _pose_matrix(request.target.pose)
    step = 0.5 if seed is not None else None
    result = model.ik(T, seed=seed, max_step=step)
    codes = {'success': R.SUCCESS, 'unreachable': R.NO_SOLUTION,
             'joint_limits': R.JOINT_LIMITS, 'no_continuous': R.NO_CONTINUOUS,
             'invalid_pose': R.INVALID_POSE, 'not_converged': R.NO_SOLUTION}
    return request, codes[result.status], kind


def _pose_matrix(pose):
    from .conversions import transform_from_pose_msg
    return transform_from_pose_msg(pose)


def fuzz(node, model, count, seed=7, progress=None):
    """
    Send ``count`` fuzzed requests; returns a dict of counts and the failures found.

    A failure is a request left unanswered, a wrong error code, or a success whose solution
    misses the target by more than FK_TOL by our own FK.
    """
    from ma1400_ik_interfaces.srv import SolveIK
    rng = np.random.default_rng(seed)
    stats = {'sent': 0, 'answered': 0, 'successes': 0, 'by_code': {}, 'failures': []}
    for i in range(count):
        request, expected, kind = fuzz_request(model, rng)
        response, _ = node.call(request)
        stats['sent'] += 1
        if response is None:
            stats['failures'].append((i, kind, 'no answer'))
            if not node.alive():
                stats['failures'].append((i, kind, 'node died'))
                break
            continue
        stats['answered'] += 1
        code = int(response.error_code)
        stats['by_code'][code] = stats['by_code'].get(code, 0) + 1
        if code != expected:
            stats['failures'].append((i, kind, 'code %d, expected %d: %s'
                                      % (code, expected, response.message)))
        if not response.message:
            stats['failures'].append((i, kind, 'empty message'))
        if response.success != (code == SolveIK.Response.SUCCESS):
            stats['failures'].append((i, kind, 'success flag disagrees with the code'))
        if response.success:
            stats['successes'] += 1
            T, _ = _pose_matrix(request.target.pose)
            names = list(response.solution.name)
            q = np.array([response.solution.position[names.index(n)]
                          for n in model.joint_names])
            pe, oe = pose_errors(model.fk(q), T)
            if not (pe <= FK_TOL and oe <= FK_TOL):
                stats['failures'].append((i, kind, 'success misses by %.3g m %.3g rad'
                                          % (pe, oe)))
        if progress is not None:
            progress(i + 1, count)
    return stats


# ------------------------------------------------------------------------------ streams

class Streamer:
    """Publishes targets along a back-and-forth seam and collects the solutions."""

    def __init__(self, node, model):
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from .demo import seam
        Ts = seam(model, 500, 500)
        self.Ts = np.concatenate([Ts, Ts[::-1]])
        self.msgs = [pose_msg(PoseStamped, T) for T in self.Ts]
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.node, self.model = node, model
        self.sent, self.got = {}, {}
        self.answers = 0
        sub = node.client.create_subscription(JointState, '/ma1400_ik/joint_solution',
                                              self._on_solution, qos)
        self.pub = node.client.create_publisher(PoseStamped, '/ma1400_ik/target_pose', qos)
        if not wait_for_round_trip(lambda t: node.executor.spin_once(timeout_sec=t), self.pub,
                                   sub, self.msgs[0], lambda: self.answers > 0):
            raise RuntimeError('no target was answered within 10 s')
        self.index = 0

    def _on_solution(self, msg):
        self.answers += 1
        key = msg.header.stamp.nanosec + 1000000000 * msg.header.stamp.sec
        if key in self.sent:
            self.got[key] = (time.perf_counter(), np.array(msg.position))

    def publish_next(self):
        i = self.index
        msg = self.msgs[i % len(self.msgs)]
        msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + i // 1000000000, i % 1000000000
        self.sent[i + 100 * 1000000000] = (time.perf_counter(), i % len(self.msgs))
        self.pub.publish(msg)
        self.index += 1

    def run(self, rate, seconds, every=None):
        """Stream at ``rate`` Hz; ``every`` = (period_s, callback) runs between targets."""
        period = 1.0 / rate
        t_next = t_other = time.perf_counter()
        end = t_next + seconds
        while time.perf_counter() < end:
            now = time.perf_counter()
            if now >= t_next:
                self.publish_next()
                t_next += period
            elif every is not None and now >= t_other:
                every[1]()
                t_other += every[0]
            else:
                self.node.executor.spin_once(timeout_sec=min(t_next - now, 0.001))
        end = time.monotonic() + 2.0
        while len(self.got) < len(self.sent) and time.monotonic() < end:
            self.node.executor.spin_once(timeout_sec=0.05)

    def check(self):
        """FK-verify every received solution; continuity in arrival order."""
        keys = sorted(self.got)
        worst = 0.0
        for k in keys:
            q = self.got[k][1]
            T = self.Ts[self.sent[k][1]]
            pe, oe = pose_errors(self.model.fk(q), T)
            worst = max(worst, float(pe), float(oe))
        Q = np.array([self.got[k][1] for k in keys])
        jump = float(np.max(np.abs(np.diff(Q, axis=0)))) if len(Q) > 1 else 0.0
        rtt = np.array([(self.got[k][0] - self.sent[k][0]) * 1e3 for k in keys])
        return {'sent': len(self.sent), 'received': len(keys), 'worst_fk': worst,
                'largest_step': jump, 'rtt_ms': rtt}


def flood(node, model, rate, seconds, service_period=0.05, parameter_period=1.0):
    """
    Flood the node with targets at ``rate`` Hz and live parameter changes.

    Meanwhile a second client process calls the service every ``service_period`` s, so the
    stream's own client, busy with 2 kHz of traffic, does not slow down the calls it measures.
    """
    import json
    s = Streamer(node, model)
    caller = subprocess.Popen([sys.executable, '-m', 'ma1400_ik.stress', 'caller',
                               '--seconds', str(seconds + 1.0),
                               '--period', str(service_period)],
                              stdout=subprocess.PIPE, text=True)
    time.sleep(1.0)                        # the caller's discovery, before the flood starts
    changes = [0]
    t_params = [time.perf_counter()]
    values = [{'solver.tolerance': 1e-10}, {'max_joint_step': 0.6}, {'max_joint_step': 0.5},
              {'tool.xyz': [0.0, 0.0, 0.0]}, {'solver.tolerance': 2e-10}]

    def between():
        if time.perf_counter() - t_params[0] > parameter_period:
            node.set_parameters(values[changes[0] % len(values)])
            changes[0] += 1
            t_params[0] = time.perf_counter()

    s.run(rate, seconds, every=(0.01, between))
    out_caller, _ = caller.communicate(timeout=60)
    calls = json.loads(out_caller.strip().splitlines()[-1])
    out = s.check()
    out.update(service_ms=np.array(calls['ms']['seeded'] + calls['ms']['unseeded']),
               service_ms_by_kind={k: np.array(v) for k, v in calls['ms'].items()},
               unanswered=calls['unanswered'], parameter_changes=changes[0])
    return out


def caller_main(seconds, period):
    """
    Call solve_ik every ``period`` s for ``seconds``; print the latencies as JSON.

    The calls alternate between two kinds of one-shot request for a pose away from the
    stream: 'seeded' (the caller's own seed, 0.01 rad off: the warm path) and 'unseeded'
    (the node's seed, the stream's last solution: a full enumeration, then NO_CONTINUOUS).
    """
    import json
    from geometry_msgs.msg import PoseStamped
    from ma1400_ik_interfaces.srv import SolveIK
    from sensor_msgs.msg import JointState
    model = RobotModel.from_yaml(CONFIG)
    node = NodeUnderTest(start_node=False, client_name='stress_caller')
    q = np.array([0.2, 0.4, -0.1, 0.3, 0.9, -0.5])
    target = pose_msg(PoseStamped, model.fk(q))
    requests = {'unseeded': SolveIK.Request(target=target),
                'seeded': SolveIK.Request(target=target, seed=JointState(
                    name=model.joint_names, position=[float(v) for v in q + 0.01]))}
    times = {kind: [] for kind in requests}
    unanswered = 0
    end = time.perf_counter() + seconds
    t_next = time.perf_counter()
    k = 0
    while time.perf_counter() < end:
        kind = ('unseeded', 'seeded')[k % 2]
        k += 1
        response, dt = node.call(requests[kind])
        if response is None:
            unanswered += 1
        else:
            times[kind].append(dt * 1e3)
        t_next += period
        while time.perf_counter() < t_next:
            node.executor.spin_once(timeout_sec=max(0.0, t_next - time.perf_counter()))
    print(json.dumps({'ms': times, 'unanswered': unanswered}))
    node.stop()


def soak(node, model, seconds, rate=250.0, service_rate=10.0, report=None):
    """Stream for long with service calls; report per-window figures and memory growth."""
    from ma1400_ik_interfaces.srv import SolveIK
    s = Streamer(node, model)
    request = SolveIK.Request(target=s.msgs[0])
    unanswered = [0]
    calls = [0]

    def between():
        calls[0] += 1
        if node.call(request)[0] is None:
            unanswered[0] += 1

    rss = [node.rss_mb()]
    windows = []
    window = min(60.0, seconds)
    done = 0.0
    while done < seconds - 1e-9:
        n_before = len(s.sent)
        span = min(window, seconds - done)
        s.run(rate, span, every=(1.0 / service_rate, between))
        done += span
        rss.append(node.rss_mb())
        keys = sorted(k for k in list(s.sent)[n_before:] if k in s.got)
        rtt = np.array([(s.got[k][0] - s.sent[k][0]) * 1e3 for k in keys])
        windows.append((done, np.percentile(rtt, 50), np.percentile(rtt, 99)))
        if report is not None:
            report('  t = %5.0f s: round trip p50 %.2f ms, p99 %.2f ms, node RSS %.1f MB'
                   % (done, windows[-1][1], windows[-1][2], rss[-1]))
    out = s.check()
    out.update(unanswered=unanswered[0], calls=calls[0], rss_mb=rss, windows=windows)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description='ma1400_ik reliability runs')
    parser.add_argument('run', choices=('fuzz', 'flood', 'soak', 'caller'))
    parser.add_argument('--period', type=float, default=0.05, help=argparse.SUPPRESS)
    parser.add_argument('--count', type=int, default=10000, help='fuzz requests')
    parser.add_argument('--seconds', type=float, default=None)
    parser.add_argument('--rate', type=float, default=None)
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if args.run == 'caller':
        caller_main(args.seconds or 10.0, args.period)
        return 0
    model = RobotModel.from_yaml(CONFIG)
    node = NodeUnderTest()
    try:
        if args.run == 'fuzz':
            t = time.perf_counter()
            st = fuzz(node, model, args.count)
            print('fuzz: %d requests in %.1f s, %d answered, %d successes (all FK-checked), '
                  'codes %s, %d failures, node alive: %s'
                  % (st['sent'], time.perf_counter() - t, st['answered'], st['successes'],
                     dict(sorted(st['by_code'].items())), len(st['failures']), node.alive()))
            for f in st['failures'][:20]:
                print('  ', f)
        elif args.run == 'flood':
            out = flood(node, model, args.rate or 2000.0, args.seconds or 30.0)
            print('flood: %d targets at %.0f Hz, %d solutions received (%.1f %%), worst FK '
                  '%.1e, largest joint step %.4f rad; %d service calls during the flood: p50 '
                  '%.2f ms, p99 %.2f ms, %d unanswered; %d live parameter changes'
                  % (out['sent'], args.rate or 2000.0, out['received'],
                     100.0 * out['received'] / out['sent'], out['worst_fk'],
                     out['largest_step'], len(out['service_ms']),
                     np.percentile(out['service_ms'], 50), np.percentile(out['service_ms'], 99),
                     out['unanswered'], out['parameter_changes']))
            for kind, ms in sorted(out['service_ms_by_kind'].items()):
                print('  %-8s calls: %d, round trip p50 %.2f ms, p99 %.2f ms'
                      % (kind, len(ms), np.percentile(ms, 50), np.percentile(ms, 99)))
        else:
            seconds = args.seconds or 600.0
            print('soak: %.0f s at 250 Hz plus 10 Hz service calls' % seconds)
            out = soak(node, model, seconds, report=print)
            print('soak: %d targets, %d solutions (%d lost), %d service calls, %d unanswered, '
                  'worst FK %.1e, node RSS %.1f -> %.1f MB (growth %.1f MB)'
                  % (out['sent'], out['received'], out['sent'] - out['received'],
                     out['calls'], out['unanswered'], out['worst_fk'], out['rss_mb'][0],
                     out['rss_mb'][-1], out['rss_mb'][-1] - out['rss_mb'][0]))
    finally:
        code, err = node.stop()
    print('node stopped with SIGINT: exit code %s' % code)
    return 0


if __name__ == '__main__':
    sys.exit(main())
