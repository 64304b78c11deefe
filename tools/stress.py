"""
Reliability runs against the real ``ik_node`` over DDS: fuzz, flood and soak.

- ``fuzz``: SolveIK requests drawn from valid, unreachable and malformed ones; every request
  must be answered with the error code this module's oracle expects, every success must
  pass our own FK, and the node must stay up.
- ``flood``: targets at a high rate mixed with service calls and live parameter changes;
  reports the service round trip during the flood and checks the published solutions.
- ``soak``: a long 250 Hz stream plus 10 Hz service calls; reports losses, unanswered calls,
  latency per minute and the node's resident memory growth.

``python tools/stress.py fuzz|flood|soak [...]`` (in a built, sourced workspace) prints figures;
the test suite runs short versions of each and asserts the invariants (never the timings).
"""

import argparse
import math
import os
import random
import subprocess
import sys
import time

from harness import NodeUnderTest, seam_targets
from ma1400_ik.client import default_config, matrix_of_pose, pose_msg
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np

FK_TOL = 1e-10


# ------------------------------------------------------------------------------ fuzz

def fuzz_request(model, rng):
    """
    Draw one SolveIK request and the error code the node must answer it with.

    :return: (request, expected_code, category).
    """
    from ma1400_ik_interfaces.srv import SolveIK
    from sensor_msgs.msg import JointState
    R = SolveIK.Response
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    q = lo + (hi - lo) * rng.uniform(size=6)
    request = SolveIK.Request(target=pose_msg(model.fk(q)),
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
    T = matrix_of_pose(request.target)
    step = 0.5 if seed is not None else None
    result = model.ik(T, seed=seed, max_step=step)
    from ma1400_ik.node import ERROR_CODES       # the node's own status -> code table
    return request, ERROR_CODES[result.status], kind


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
            T = matrix_of_pose(request.target)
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

def seam_stream(node, model):
    """
    Return a connected streamer of the back-and-forth seam on ``node``'s client, and its poses.

    :return: (ma1400_ik.client.Streamer, Ts (2000, 4, 4), metres).
    """
    Ts = seam_targets(model)
    return node.streamer(Ts), Ts


def check_stream(s, Ts, model, indices=None):
    """
    FK-verify every solution received; the continuity of the solutions in publish order.

    Two steps: between consecutive solutions received (across any targets lost between
    them, the arm's move as the stream's consumer sees it), and between the solutions of
    consecutive targets (both received: the solver's own continuity along the seam).

    :param s: ma1400_ik.client.Streamer.
    :param Ts: ndarray (M, 4, 4), metres: its poses.
    :param indices: the targets to check (every one published by default).
    :return: dict: sent, received, worst_fk (m or rad), largest_step (rad, received in
        order), largest_adjacent_step (rad, consecutive targets), longest_loss (targets in
        a row without an answer), rtt_ms ndarray.
    """
    indices = list(range(s.index) if indices is None else indices)
    keys = s.answered(indices)
    Q = s.positions(keys)
    worst = 0.0
    if keys:
        pe, oe = pose_errors(model.fk(Q), Ts[[i % len(Ts) for i in keys]])
        worst = max(float(pe.max()), float(oe.max()))
    steps = np.max(np.abs(np.diff(Q, axis=0)), axis=1) if len(Q) > 1 else np.zeros(0)
    gaps = np.diff(np.array(keys)) if len(keys) > 1 else np.zeros(0, dtype=int)
    adjacent = steps[gaps == 1]
    got = set(keys)
    longest = run = 0
    for i in indices:
        run = 0 if i in got else run + 1
        longest = max(longest, run)
    return {'sent': len(indices), 'received': len(keys), 'worst_fk': worst,
            'largest_step': float(steps.max()) if steps.size else 0.0,
            'largest_adjacent_step': float(adjacent.max()) if adjacent.size else 0.0,
            'longest_loss': longest, 'rtt_ms': s.round_trips_ms(keys)}


def flood(node, model, rate, seconds, service_period=0.05, parameter_period=1.0):
    """
    Flood the node with targets at ``rate`` Hz and live parameter changes.

    Meanwhile a second client process calls the service every ``service_period`` s, so the
    stream's own client, busy with 2 kHz of traffic, does not slow down the calls it measures.
    """
    import json
    s, Ts = seam_stream(node, model)
    caller = subprocess.Popen([sys.executable, os.path.abspath(__file__), 'caller',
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

    s.run(rate, int(rate * seconds), every=(0.01, between), max_seconds=seconds)
    out_caller, _ = caller.communicate(timeout=60)
    calls = json.loads(out_caller.strip().splitlines()[-1])
    out = check_stream(s, Ts, model)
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
    from ma1400_ik_interfaces.srv import SolveIK
    from sensor_msgs.msg import JointState
    model = RobotModel.from_yaml(default_config())
    node = NodeUnderTest(start_node=False, client_name='stress_caller')
    q = np.array([0.2, 0.4, -0.1, 0.3, 0.9, -0.5])
    target = pose_msg(model.fk(q))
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
    s, Ts = seam_stream(node, model)
    request = SolveIK.Request(target=s.messages[0])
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
        span = min(window, seconds - done)
        sent = s.run(rate, int(rate * span), every=(1.0 / service_rate, between),
                     max_seconds=span)
        done += span
        rss.append(node.rss_mb())
        rtt = s.round_trips_ms(sent)
        windows.append((done, np.percentile(rtt, 50), np.percentile(rtt, 99)))
        if report is not None:
            report('  t = %5.0f s: round trip p50 %.2f ms, p99 %.2f ms, node RSS %.1f MB'
                   % (done, windows[-1][1], windows[-1][2], rss[-1]))
    out = check_stream(s, Ts, model)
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
    model = RobotModel.from_yaml(default_config())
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
            print('flood: %d targets at %.0f Hz, %d solutions received (%.1f %%; at most %d '
                  'targets lost in a row), worst FK %.1e, largest joint step %.4f rad between '
                  'solutions received (%.4f rad between consecutive targets); %d service calls '
                  'during the flood: p50 %.2f ms, p99 %.2f ms, %d unanswered; %d live '
                  'parameter changes'
                  % (out['sent'], args.rate or 2000.0, out['received'],
                     100.0 * out['received'] / out['sent'], out['longest_loss'],
                     out['worst_fk'], out['largest_step'], out['largest_adjacent_step'],
                     len(out['service_ms']),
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
