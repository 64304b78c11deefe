"""
Benchmark of the kinematics core: median and p99 per call, one process, on both built-in arms.

Per call means per pose: each pose's fastest of three passes over all poses (see per_call).

Prints ours beside the peers on the same poses when they are installed
(``pip install -r requirements-bench.txt``): Robotics Toolbox's compiled Levenberg-Marquardt
(``ETS.ik_LM``), ``ssik`` (analytic, general 6R) and the two IK-Geo packages
(``py-ikgeo-kinematics``, ``ik-geo``), each with its solution counts against ours. Then the
goal rows of issue 12 with their ratios against the peer measured in the same run.

``--ab`` instead measures the warm path A/B in one run, in child processes taking turns:
the compiled kernels, the same kernels uncompiled (MA1400_IK_NO_JIT=1), this tree's Python
warm path (``kernels.ENABLED = False``) and main's commit.

Run: ``python tools/bench.py`` in a built, sourced workspace (``./run.sh bench`` does it all).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings

from ma1400_ik.demo import seam
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np

# ik-geo's Rust code panics on some poses (reported in its row); keep the panic to one line.
os.environ['RUST_BACKTRACE'] = '0'


PASSES = 3
#: A peer's solution counts as exact when its FK residual is below this (m and rad).
PEER_EXACT = 1e-9
ARMS = ('ma1400', 'wu2015')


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


def targets(model, n):
    """Seeded random poses within the limits, their source q and warm seeds 0.05 rad away."""
    rng = np.random.default_rng(1)
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    Q = lo + (hi - lo) * rng.uniform(size=(n, 6))
    Ts = model.fk(Q)
    seeds = Q + rng.uniform(-0.05, 0.05, size=Q.shape)
    return Q, Ts, seeds


def path_rate(model, repeats=3):
    """ik_path on the 10,000-pose weld seam: (best poses/s of ``repeats``, Q, ok, path)."""
    path = seam(model, 5000, 5000)
    seed = model.ik(path[0]).q
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        Qp, ok = model.ik_path(path, seed=seed)
        best = max(best, len(path) / (time.perf_counter() - t))
    return best, Qp, ok, path


def trap_poses(model, per_family=60):
    """
    Poses of the families where the enumeration works hardest (issue 12's trap poses).

    theta5 = 0 and pi, the elbow at full stretch and fold (0 .. 1e-3 rad off), the wrist
    centre C on axis 1, close pairs (small theta5 with a near-stretched elbow), and a vertical
    tool over the vertical plane of axis 1 (the xz plane). :return: ndarray (M, 4, 4).
    """
    rng = np.random.default_rng(7)
    g = model.geometry
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    theta = model.q_to_theta(lo + (hi - lo) * rng.uniform(size=(5 * per_family, 6)))
    k = per_family
    theta[:k, 4] = rng.choice([0.0, np.pi], size=k)
    off = rng.choice([0.0, 1e-7, 1e-5, 1e-3], size=k) * rng.choice([-1.0, 1.0], size=k)
    theta[k:2 * k, 2] = off - g.beta
    theta[2 * k:3 * k, 2] = np.pi + off - g.beta
    theta[3 * k:4 * k, 4] = rng.uniform(-1e-3, 1e-3, size=k)
    theta[3 * k:4 * k, 2] = rng.uniform(-1e-3, 1e-3, size=k) - g.beta
    # C on axis 1: the radial coordinate a1 + a2 cos t2 + L cos(t2 + t3 + beta) is zero.
    for row in theta[4 * k:]:
        while True:
            c = -(g.a1 + g.a2 * np.cos(row[1])) / g.L
            if abs(c) < 0.98:
                break
            row[1] = rng.uniform(-np.pi, np.pi)
        row[2] = rng.choice([-1.0, 1.0]) * np.arccos(c) - g.beta - row[1]
    Ts = list(model.fk(model.theta_to_q(theta)))
    down = np.diag([1.0, -1.0, -1.0])
    for x in np.linspace(-1.2, 1.2, 2 * per_family // 6):
        for z in np.linspace(0.0, 1.8, 6):
            T = np.eye(4)
            T[:3, :3], T[0, 3], T[2, 3] = down, x, z
            Ts.append(T)
    return np.array(Ts)


#: trap_poses' families, in its order (per_family poses each; the vertical tools last).
FAMILIES = ('theta5 = 0 or pi', 'full stretch (0 .. 1e-3 rad off)', 'fold (0 .. 1e-3 rad off)',
            'close pairs (small theta5, near stretch)', 'C on axis 1',
            'vertical tool over the xz plane')


def print_families(trap_times, random_median, per_family=60):
    """Print each trap family's median and worst ik_all time (us), the worst against random."""
    print('    %-42s median / worst (us), worst against the random median of %.1f us (the '
          'fastest of %d passes each)' % ('per trap family:', random_median, PASSES))
    for k, name in enumerate(FAMILIES):
        last = k == len(FAMILIES) - 1
        t = trap_times[k * per_family:None if last else (k + 1) * per_family]
        print('    %-42s %6.0f / %4.0f us (%4.1fx)'
              % (name, np.median(t), t.max(), t.max() / random_median))


def every_times(model, Ts):
    """ik_all (no limits) time per pose, fastest of PASSES (us)."""
    times = np.full(len(Ts), np.inf)
    for _ in range(PASSES):
        for k, T in enumerate(Ts):
            t = time.perf_counter()
            model.ik_all(T, within_limits=False)
            times[k] = min(times[k], time.perf_counter() - t)
    return times * 1e6


def batch_rate(model, n=20000):
    """ik_all_many on n random poses: (best poses/s of 3, equal to ik_all pose by pose)."""
    rng = np.random.default_rng(3)
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    Ts = model.fk(lo + (hi - lo) * rng.uniform(size=(n, 6)))
    model.ik_all_many(Ts[:4])
    best = 0.0
    for _ in range(3):
        t = time.perf_counter()
        S, counts = model.ik_all_many(Ts)
        best = max(best, n / (time.perf_counter() - t))
    parts = np.split(S, np.cumsum(counts)[:-1])
    same = all(np.array_equal(parts[i], model.ik_all(Ts[i])) for i in range(0, n, 50))
    return best, same


def core(model, n):
    """Measure the A/B figures: dict of warm median/p99 (us) and the ik_path rate."""
    Q, Ts, seeds = targets(model, n)
    model.ik(Ts[0], seeds[0])
    warm = per_call(lambda i: model.ik(Ts[i], seeds[i]), range(n))
    rate, _, ok, _ = path_rate(model)
    return {'warm_median_us': warm[0], 'warm_p99_us': warm[1], 'path_poses_per_s': rate,
            'path_ok': int(ok.sum())}


def bench_arm(name, n):
    """Print the core benchmark of one arm with its peers; return the goal figures."""
    from ma1400_ik.kinematics import kernels
    model = RobotModel.builtin(name)
    Q, Ts, seeds = targets(model, n)
    print('\n[%s] %d random poses within the limits; per pose the fastest of %d passes; '
          'kernels %s' % (name, n, PASSES, 'compiled (numba)' if kernels.JIT else
                          'NOT compiled (MA1400_IK_NO_JIT=1 or numba missing)'))
    figures = {}
    model.ik(Ts[0], seeds[0])
    warm = per_call(lambda i: model.ik(Ts[i], seeds[i]), range(n))
    fast = sum('warm start' in r.message for r in warm[2])
    exact = sum(r.success and np.max(np.abs(r.q - Q[i])) < 1e-9 for i, r in enumerate(warm[2]))
    row('ik warm (seed within 0.05 rad)', warm[0], warm[1],
        '%d/%d returned the source q; %d by the certified fast path'
        % (exact, n, fast))
    figures['warm'] = warm[:2]
    # The floor of the warm path: the compiled kernel alone, and what ik() adds around it.
    prm, q, out = model._kernel_params, np.empty(6), np.empty(4)
    Fs = [model.flange_pose(T) for T in Ts]
    kern = per_call(lambda i: kernels.warm_solve(prm, Fs[i], Ts[i], seeds[i], q, out), range(n))
    row('  of which kernels.warm_solve alone', kern[0], kern[1], 'the compiled warm path')
    print('  %-44s median %9.1f us   (ik warm minus the kernel: argument checks, rigid '
          'check, IKResult)' % ('  of which the Python wrapper', warm[0] - kern[0]))
    cold = per_call(lambda i: model.ik(Ts[i]), range(n))
    row('ik cold (nearest to home)', cold[0], cold[1],
        '%d/%d solved' % (sum(r.success for r in cold[2]), n))
    figures['cold'] = cold[:2]
    every = per_call(lambda i: model.ik_all(Ts[i], within_limits=False), range(n))
    counts = np.array([len(S) for S in every[2]])
    row('ik_all (every solution, no limits)', every[0], every[1],
        '%d-%d solutions, mean %.2f' % (counts.min(), counts.max(), counts.mean()))
    figures['every'] = every[:2]
    traps = trap_poses(model)
    trap = per_call(lambda T: model.ik_all(T, within_limits=False), traps)
    random_times, trap_times = every_times(model, Ts), every_times(model, traps)
    worst = float(max(random_times.max(), trap_times.max()))
    print('  %-44s median %9.1f us   p99 %9.1f us   worst of these and the random poses %.0f '
          'us = %.1fx our random median' % ('ik_all on %d trap poses' % len(traps), trap[0],
                                            trap[1], worst, worst / every[0]))
    figures['worst'] = worst
    print_families(trap_times, float(np.median(random_times)))
    many_rate, many_ok = batch_rate(model)
    print('  %-44s %9.0f poses/s   (20,000 random poses; %s ik_all pose by pose on every '
          '50th)' % ('ik_all_many (batch, one core)', many_rate,
                     'equal to' if many_ok else 'DIFFERENT FROM'))
    figures['many'] = many_rate
    rate, Qp, ok, path = path_rate(model)
    pe, oe = pose_errors(model.fk(Qp[ok]), path[ok])
    print('  %-44s %9.0f poses/s   (%d/%d ok, worst FK error %.1e m, %.1e rad; best of 3)'
          % ('ik_path (10,000-pose weld seam)', rate, ok.sum(), len(path), pe.max(), oe.max()))
    figures['path'] = rate
    figures['rtb'] = compare_rtb(model, Ts, seeds, warm, cold)
    figures['ssik'] = compare_ssik(model, Ts, counts, every)
    compare_ikgeo(model, Ts, counts, every)
    return figures


def compare_rtb(model, Ts, seeds, warm, cold):
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print('  (roboticstoolbox-python not installed: no Levenberg-Marquardt comparison)')
        return None
    links = [rtb.RevoluteDH(d=model.dh.d[i], a=model.dh.a[i], alpha=model.dh.alpha[i],
                            offset=model.dh.theta_offset[i]) for i in range(6)]
    ets = rtb.DHRobot(links).ets()
    # rtb works in DH angles: give it the flange pose and the seed's DH angles.
    Fs = [model.flange_pose(T) for T in Ts]
    th_seeds = model.q_to_theta(seeds)
    n = min(len(Ts), 300)
    w = per_call(lambda i: ets.ik_LM(Fs[i], q0=th_seeds[i], tol=1e-20), range(n))
    ok = sum(bool(r.success) for r in w[2])
    row('rtb ETS.ik_LM warm (compiled, tol 1e-20)', w[0], w[1],
        '%d/%d converged; ours is %.2fx its median' % (ok, n, warm[0] / w[0]))
    c = per_call(lambda i: ets.ik_LM(Fs[i], tol=1e-20), range(n))
    ok = sum(bool(r.success) for r in c[2])
    row('rtb ETS.ik_LM cold', c[0], c[1],
        '%d/%d converged; ours is %.2fx its median' % (ok, n, cold[0] / c[0]))
    return w[:2], c[:2]


def compare_ssik(model, Ts, counts, every):
    try:
        import ssik
    except ImportError:
        print('  (ssik not installed: no analytic all-solutions comparison)')
        return None
    arm = ssik.Manipulator.from_dh(model.dh.alpha, model.dh.a, model.dh.d)
    Fs = [model.flange_pose(T) for T in Ts]
    n = min(len(Ts), 200)
    res = per_call(lambda i: arm.solve(Fs[i], respect_limits=False), range(n))
    theirs = np.array([len(s) for s in res[2]])
    agree = int(np.sum(theirs == counts[:n]))
    row('ssik Manipulator.solve (all solutions)', res[0], res[1],
        'same count as ours on %d/%d poses; ours is %.2fx its median'
        % (agree, n, every[0] / res[0]))
    return res[:2]


def _dh_frames(model, theta):
    """Frames 0..6 of the DH chain at DH angles ``theta`` (7 arrays (4, 4))."""
    dh, T, out = model.dh, np.eye(4), [np.eye(4)]
    for i in range(6):
        ct, st = np.cos(theta[i]), np.sin(theta[i])
        ca, sa = np.cos(dh.alpha[i]), np.sin(dh.alpha[i])
        T = T @ np.array([[ct, -st * ca, st * sa, dh.a[i] * ct],
                          [st, ct * ca, -ct * sa, dh.a[i] * st],
                          [0.0, sa, ca, dh.d[i]], [0.0, 0.0, 0.0, 1.0]])
        out.append(T)
    return out


def poe_of(model):
    """
    Express the DH chain as a product of exponentials (the IK-Geo packages' input).

    :return: (h (3, 6) axis directions, p (3, 7) offsets base -> J1 -> ... -> flange), both at
        DH angles 0, and the flange frame there (4, 4).
    """
    F = _dh_frames(model, np.zeros(6))
    h = np.array([F[i][:3, 2] for i in range(6)]).T
    o = np.array([F[i][:3, 3] for i in range(7)]).T
    return h, np.concatenate([np.zeros((3, 1)), np.diff(o, axis=1)], axis=1), F[6]


def _peer_counts(model, sols_theta, F_target):
    """Count a peer's solutions (DH angles) and how many are exact by our FK."""
    exact = 0
    for th in sols_theta:
        pe, oe = pose_errors(model.dh.fk(np.asarray(th, dtype=float)), F_target)
        exact += bool(pe <= PEER_EXACT and oe <= PEER_EXACT)
    return len(sols_theta), exact


def compare_ikgeo(model, Ts, counts, every):
    """Run the two IK-Geo packages on the same flange poses: solution counts, time per pose."""
    h, p, F0 = poe_of(model)
    Fs = [model.flange_pose(T) for T in Ts]
    try:
        import py_ikgeo_kinematics as pik
        from scipy.spatial.transform import RigidTransform
    except ImportError:
        print('  (py-ikgeo-kinematics not installed: no comparison with it)')
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            robot = pik.Robot(pik.KinematicModel(h, p), degrees=False)
        # Its flange frame at zero differs from the DH one by a fixed X: theirs = ours @ X.
        X = np.linalg.inv(F0) @ robot.forward(tuple(np.zeros(6))).as_matrix()
        n = min(len(Ts), 200)
        poses = [RigidTransform.from_matrix(F @ X) for F in Fs[:n]]
        res = per_call(lambda i: robot.inverse(poses[i]), range(n))
        found = [_peer_counts(model, s, Fs[i]) for i, s in enumerate(res[2])]
        own = sum(len(robot.inverse(robot.forward(tuple(model.q_to_theta(q)))))
                  for q in np.zeros((10, 6)) + np.linspace(-0.5, 0.5, 10)[:, None])
        row('py-ikgeo-kinematics Robot.inverse', res[0], res[1],
            'family %s%s; %d solutions on %d poses (%d exact), ours %d; %d on 10 poses of its '
            'own FK; ours is %.3fx its median'
            % (robot.family, ' (warned: %s)' % caught[0].message if caught else '',
               sum(f[0] for f in found), n, sum(f[1] for f in found), int(counts[:n].sum()),
               own, every[0] / res[0]))
    try:
        import ik_geo
    except ImportError:
        print('  (ik-geo not installed: no comparison with it)')
        return
    robot = ik_geo.Robot.two_parallel(h.T.tolist(), p.T.tolist())
    R0, t0 = robot.forward_kinematics([0.0] * 6)
    X = np.linalg.inv(F0) @ np.block([[np.array(R0), np.array(t0)[:, None]],
                                      [np.zeros((1, 3)), np.ones((1, 1))]])
    n = min(len(Ts), 20)                         # milliseconds per pose: fewer poses
    targets_Rt = [((F @ X)[:3, :3].tolist(), (F @ X)[:3, 3].tolist()) for F in Fs[:n]]
    panics = []

    def guarded(R, t):
        try:
            return robot.get_ik(R, t)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as e:       # a Rust panic is a BaseException (pyo3)
            panics.append(type(e).__name__)
            return []

    res = per_call(lambda i: guarded(*targets_Rt[i]), range(n), passes=1)
    # Its own FK, to tell a convention mismatch of h, p from a solver that finds nothing.
    thetas = model.q_to_theta(np.zeros((5, 6)) + np.linspace(-0.5, 0.5, 5)[:, None])
    own = sum(len(guarded(*robot.forward_kinematics(th.tolist()))) for th in thetas)
    R1, t1 = robot.forward_kinematics(thetas[0].tolist())
    fk_gap = float(np.max(np.abs(_dh_frames(model, thetas[0])[6] @ X - np.block(
        [[np.array(R1), np.array(t1)[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))))
    found = [_peer_counts(model, [q for q, _ in s], Fs[i]) for i, s in enumerate(res[2])]
    ls = sum(bool(flag) for s in res[2] for _, flag in s)
    row('ik-geo Robot.two_parallel get_ik', res[0], res[1],
        '%d solutions on %d poses (%d exact by our FK, %d flagged least-squares; %d Rust '
        'panics in all), ours %d; %d on 5 poses of its own FK (its FK differs from ours by '
        '%.2g); one pass; ours is %.4fx its median'
        % (sum(f[0] for f in found), n, sum(f[1] for f in found), ls, len(panics),
           int(counts[:n].sum()), own, fk_gap, every[0] / res[0]))


def goal_rows(name, f):
    """Print issue 12's goals with this run's ratios (peer measured in the same run)."""
    print('\n[%s] issue 12 goals, this run (shared machine: medians and ratios)' % name)
    print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
          % ('metric', 'ours', 'peer (same run)', 'ratio', 'goal', 'met'))

    def line(metric, ours, peer_name, peer, goal, ok_fn):
        if peer is None:
            print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
                  % (metric, ours, peer_name + ': not installed', '-', goal, '-'))
            return
        ratio = float(ours.split()[0]) / peer
        print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
              % (metric, ours, '%s %.1f us' % (peer_name, peer), '%.3fx' % ratio, goal,
                 'yes' if ok_fn(ratio) else 'NO'))

    rtb, ssik = f['rtb'], f['ssik']
    line('warm ik median', '%.1f us' % f['warm'][0], 'ik_LM warm',
         None if rtb is None else rtb[0][0], '<= 0.25x', lambda r: r <= 0.25)
    print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
          % ('warm ik p99 / our median', '%.1f us' % f['warm'][1], 'ours', '%.2fx'
             % (f['warm'][1] / f['warm'][0]), '<= 3x',
             'yes' if f['warm'][1] <= 3.0 * f['warm'][0] else 'NO'))
    line('cold ik median', '%.1f us' % f['cold'][0], 'ik_LM cold',
         None if rtb is None else rtb[1][0], '<= 0.5x', lambda r: r <= 0.5)
    line('ik_all median', '%.1f us' % f['every'][0], 'ssik', None if ssik is None else ssik[0],
         '<= 0.02x', lambda r: r <= 0.02)
    print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
          % ('ik_all worst (random + traps)', '%.0f us' % f['worst'], 'our ik_all median',
             '%.1fx' % (f['worst'] / f['every'][0]), '<= 20x',
             'yes' if f['worst'] <= 20.0 * f['every'][0] else 'NO'))
    print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
          % ('ik_all_many (batch)', '%.0f/s' % f['many'], '-', '%.2fx' % (f['many'] / 30000.0),
             '>= 30k/s', 'yes' if f['many'] >= 3e4 else 'NO'))
    print('  | %-34s | %-12s | %-26s | %-8s | %-10s | %-6s |'
          % ('ik_path, 10,000-pose seam', '%.0f/s' % f['path'], '-',
             '%.2fx' % (f['path'] / 500000.0), '>= 500k/s', 'yes' if f['path'] >= 5e5 else 'NO'))


def ab_main(args):
    """Warm ik and ik_path A/B in one run: child processes, in turns, ``args.rounds`` rounds."""
    here = os.path.dirname(os.path.abspath(__file__))
    tree = os.path.dirname(here)
    main_tree, rev = args.main_tree, None
    cleanup = None
    if main_tree is None:
        rev = subprocess.run(['git', '-C', tree, 'merge-base', 'HEAD', 'main'],
                             capture_output=True, text=True, check=True).stdout.strip()
        cleanup = tempfile.TemporaryDirectory(prefix='ma1400_ik_main_')
        main_tree = cleanup.name
        archive = subprocess.run(['git', '-C', tree, 'archive', rev, 'ma1400_ik'],
                                 capture_output=True, check=True).stdout
        subprocess.run(['tar', '-x', '-C', main_tree], input=archive, check=True)
    variants = [('kernels (numba)', tree, {}, []),
                ('kernels uncompiled (MA1400_IK_NO_JIT=1)', tree, {'MA1400_IK_NO_JIT': '1'}, []),
                ('this tree, kernels.ENABLED = False', tree, {}, ['--no-kernels']),
                ('main %s' % (rev[:7] if rev else main_tree), main_tree, {}, [])]
    print('A/B of the warm path, one run, %d rounds taking turns (shared 2-core machine: '
          'medians over rounds, and ratios)' % args.rounds)
    for name in args.robots:
        results = {v[0]: [] for v in variants}
        for _ in range(args.rounds):
            for label, root, env, extra in variants:
                child_env = dict(os.environ, PYTHONPATH=root, **env)
                out = subprocess.run(
                    [sys.executable, os.path.abspath(__file__), '--json-core', '--robot', name,
                     '--poses', str(args.poses)] + extra,
                    env=child_env, capture_output=True, text=True, check=True, cwd=here)
                results[label].append(json.loads(out.stdout.strip().splitlines()[-1]))
        print('\n[%s] %d poses, seeds 0.05 rad away; ik_path on the 10,000-pose seam' %
              (name, args.poses))
        base = None
        for label, *_ in variants:
            med = {k: float(np.median([r[k] for r in results[label]]))
                   for k in ('warm_median_us', 'warm_p99_us', 'path_poses_per_s')}
            base = base or med
            print('  %-42s warm median %8.1f us (%5.2fx)  p99 %8.1f us  ik_path %9.0f poses/s '
                  '(%5.2fx)  ok %s'
                  % (label, med['warm_median_us'], med['warm_median_us'] / base['warm_median_us'],
                     med['warm_p99_us'], med['path_poses_per_s'],
                     med['path_poses_per_s'] / base['path_poses_per_s'],
                     sorted({r['path_ok'] for r in results[label]})))
    if cleanup is not None:
        cleanup.cleanup()
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description='ma1400_ik solver benchmark')
    parser.add_argument('--poses', type=int, default=1000)
    parser.add_argument('--robot', choices=ARMS + ('both',), default='both')
    parser.add_argument('--ab', action='store_true', help='A/B of the warm path (see above)')
    parser.add_argument('--rounds', type=int, default=3, help='A/B rounds')
    parser.add_argument('--main-tree', help='A/B: a checkout of main (default: git archive '
                        'of the merge base with main)')
    parser.add_argument('--json-core', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--no-kernels', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    args.robots = ARMS if args.robot == 'both' else (args.robot,)
    if args.json_core:
        if args.no_kernels:
            from ma1400_ik.kinematics import kernels
            kernels.ENABLED = False
        print(json.dumps(core(RobotModel.builtin(args.robots[0]), args.poses)))
        return 0
    if args.ab:
        return ab_main(args)
    print('ma1400_ik benchmark: one process, this machine (shared: quote medians and ratios)')
    for name in args.robots:
        goal_rows(name, bench_arm(name, args.poses))
    print('\n  the node rows: tools/bench_node.py')
    return 0


if __name__ == '__main__':
    sys.exit(main())
