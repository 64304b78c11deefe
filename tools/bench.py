"""
Benchmark of the kinematics core: median and p99 per call, one process, pure Python + numpy.

Per call means per pose: each pose's fastest of three passes over all poses (see per_call).

Prints ours beside Robotics Toolbox's compiled Levenberg-Marquardt (``ETS.ik_LM``) and
``ssik`` (analytic, general 6R) on the same poses when those packages are installed
(``pip install -r requirements-bench.txt``). Run: ``python tools/bench.py`` in a built, sourced
workspace (``./run.sh bench`` does it all).
"""

import argparse
import sys
import time

from ma1400_ik.demo import seam
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np


PASSES = 3


def per_call(fn, items, passes=PASSES):
    """
    Time fn on every item, ``passes`` times over the whole list; return (median, p99, results).

    Each item's time is its fastest pass (us): on a shared machine that removes interruptions
    by other work while each call still follows calls on other items. Peers are timed the
    same way.
    """
    items = list(items)
    times = np.full(len(items), np.inf)
    for _ in range(passes):
        results = []
        for k, item in enumerate(items):
            t = time.perf_counter()
            results.append(fn(item))
            times[k] = min(times[k], time.perf_counter() - t)
    times = times * 1e6
    return float(np.median(times)), float(np.percentile(times, 99)), results


def row(name, median, p99, note=''):
    print('  %-44s median %9.1f us   p99 %9.1f us   %s' % (name, median, p99, note))


def main(argv=None):
    parser = argparse.ArgumentParser(description='ma1400_ik solver benchmark')
    parser.add_argument('--poses', type=int, default=1000)
    args = parser.parse_args(argv)
    model = RobotModel.ma1400()
    rng = np.random.default_rng(1)
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    Q = lo + (hi - lo) * rng.uniform(size=(args.poses, 6))
    Ts = model.fk(Q)
    seeds = Q + rng.uniform(-0.05, 0.05, size=Q.shape)
    print('ma1400_ik benchmark: %d random poses within the limits, one process, this machine; '
          'per pose the fastest of %d passes' % (args.poses, PASSES))

    warm = per_call(lambda i: model.ik(Ts[i], seeds[i]), range(args.poses))
    fast = sum('warm start' in r.message for r in warm[2])
    exact = sum(r.success and np.max(np.abs(r.q - Q[i])) < 1e-9 for i, r in enumerate(warm[2]))
    row('ik warm (seed within 0.05 rad)', warm[0], warm[1],
        '%d/%d returned the source q; %d by the certified fast path'
        % (exact, args.poses, fast))
    cold = per_call(lambda i: model.ik(Ts[i]), range(args.poses))
    row('ik cold (nearest to home)', cold[0], cold[1],
        '%d/%d solved' % (sum(r.success for r in cold[2]), args.poses))
    every = per_call(lambda i: model.ik_all(Ts[i], within_limits=False), range(args.poses))
    counts = np.array([len(S) for S in every[2]])
    row('ik_all (every solution, no limits)', every[0], every[1],
        '%d-%d solutions, mean %.2f' % (counts.min(), counts.max(), counts.mean()))

    path = seam(model, 5000, 5000)
    t = time.perf_counter()
    Qp, ok = model.ik_path(path, seed=model.ik(path[0]).q)
    dt = time.perf_counter() - t
    pe, oe = pose_errors(model.fk(Qp[ok]), path[ok])
    print('  %-44s %9.0f poses/s   (%d/%d ok, worst FK error %.1e m, %.1e rad)'
          % ('ik_path (10,000-pose weld seam)', len(path) / dt, ok.sum(), len(path),
             pe.max(), oe.max()))

    compare_rtb(model, Ts, Q, seeds, warm, cold)
    compare_ssik(model, Ts, counts, every)
    return 0


def compare_rtb(model, Ts, Q, seeds, warm, cold):
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print('  (roboticstoolbox-python not installed: no Levenberg-Marquardt comparison)')
        return
    links = [rtb.RevoluteDH(d=model.dh.d[i], a=model.dh.a[i], alpha=model.dh.alpha[i],
                            offset=model.dh.theta_offset[i]) for i in range(6)]
    ets = rtb.DHRobot(links).ets()
    n = min(len(Ts), 300)
    w = per_call(lambda i: ets.ik_LM(Ts[i], q0=seeds[i], tol=1e-20), range(n))
    ok = sum(bool(r.success) for r in w[2])
    row('rtb ETS.ik_LM warm (compiled, tol 1e-20)', w[0], w[1],
        '%d/%d converged; ours is %.1fx its median' % (ok, n, warm[0] / w[0]))
    c = per_call(lambda i: ets.ik_LM(Ts[i], tol=1e-20), range(n))
    ok = sum(bool(r.success) for r in c[2])
    row('rtb ETS.ik_LM cold', c[0], c[1],
        '%d/%d converged; ours is %.1fx its median' % (ok, n, cold[0] / c[0]))


def compare_ssik(model, Ts, counts, every):
    try:
        import ssik
    except ImportError:
        print('  (ssik not installed: no analytic all-solutions comparison)')
        return
    arm = ssik.Manipulator.from_dh(model.dh.alpha, model.dh.a, model.dh.d)
    n = min(len(Ts), 200)
    res = per_call(lambda i: arm.solve(Ts[i], respect_limits=False), range(n))
    theirs = np.array([len(s) for s in res[2]])
    agree = int(np.sum(theirs == counts[:n]))
    row('ssik Manipulator.solve (all solutions)', res[0], res[1],
        'same count as ours on %d/%d poses; ours is %.2fx its median'
        % (agree, n, every[0] / res[0]))


if __name__ == '__main__':
    sys.exit(main())
