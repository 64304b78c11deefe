"""
``ma1400-ik``: the kinematics on the command line, no ROS graph needed.

    ma1400-ik fk J1 J2 J3 J4 J5 J6 [--deg]
    ma1400-ik solve X Y Z QX QY QZ QW [--seed J1..J6] [--all] [--method paper|robust] [--json]
    ma1400-ik solve X Y Z --rpy-deg R P Y ...
    ma1400-ik plot-error --case N | --all-cases      (the paper's Figures 2-11)
    ma1400-ik sweep --joint theta1|theta4|theta6|theta5 [--case 1|2] [--guess a5zero|near]
    ma1400-ik figures [--out docs/figures]           (every figure of docs/reproduction.md)
    ma1400-ik report                                 (the table of docs/reproduction.md)
    ma1400-ik urdf [--config F] [-o FILE]            (the URDF of a config, base to tool0)
    ma1400-ik plan seam.csv [--seed J1..J6] [--max-step RAD] [--cost max_abs|sum_sq]
                  [--plot out.png] [--json]
    ma1400-ik reach --plane xz|xy|yz [--offset M] --step 0.02 --rpy-deg R P Y --plot out.png

Exit codes: 0 done, 1 unreachable (or no solution), 2 bad input (one line on stderr).
Positions in metres, joint values in radians unless ``--deg``; quaternions x, y, z, w.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

from .client import default_config
from .kinematics import RobotModel
from .kinematics.config import parameters_from_yaml
from .kinematics.parameters import QUATERNION_NORM_TOLERANCE, validate_parameters
from .kinematics.transforms import make_transform, matrix_to_quat_xyzw, matrix_to_rpy
from .kinematics.transforms import quat_xyzw_to_matrix, rpy_to_matrix


class InputError(Exception):
    """Bad command-line input: exit code 2 and one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise InputError(message)


def numbers(values, count, what):
    """Parse ``count`` finite floats, or raise InputError naming ``what``."""
    if len(values) != count:
        raise InputError('%s needs %d numbers, got %d' % (what, count, len(values)))
    out = []
    for v in values:
        try:
            x = float(v)
        except ValueError:
            raise InputError('%s: %r is not a number' % (what, v)) from None
        if not math.isfinite(x):
            raise InputError('%s: %r is not finite' % (what, v))
        out.append(x)
    return np.array(out)


def build_parser():
    common = _Parser(add_help=False)
    common.add_argument('--config', default=argparse.SUPPRESS,
                        help='parameter file (default: the installed config/ma1400.yaml; for '
                        'plot-error, sweep, figures and report the paper arm, wu2015)')
    parser = _Parser(prog='ma1400-ik', description='MA1400 kinematics without ROS.',
                     parents=[common])
    sub = parser.add_subparsers(dest='command', parser_class=_Parser)
    add = sub.add_parser

    def add_parser(name, **kwargs):
        return add(name, parents=[common], **kwargs)
    sub.add_parser = add_parser
    fk = sub.add_parser('fk', help='tool pose of joint values')
    fk.add_argument('joints', nargs='*')
    fk.add_argument('--deg', action='store_true', help='joint values in degrees')
    fk.add_argument('--json', action='store_true')
    solve = sub.add_parser('solve', help='IK of a tool pose')
    solve.add_argument('pose', nargs='*', help='X Y Z QX QY QZ QW (or X Y Z with --rpy-deg)')
    solve.add_argument('--rpy-deg', nargs=3, metavar=('R', 'P', 'Y'), default=None)
    solve.add_argument('--seed', nargs=6, metavar='J', default=None, help='rad (or --deg)')
    solve.add_argument('--deg', action='store_true', help='seed and output in degrees')
    solve.add_argument('--all', action='store_true', help='every solution, nearest first')
    solve.add_argument('--method', choices=('robust', 'paper'), default='robust')
    solve.add_argument('--json', action='store_true')
    plot = sub.add_parser('plot-error', help="the paper's Figures 2-11")
    plot.add_argument('--case', type=int, choices=range(1, 11))
    plot.add_argument('--all-cases', action='store_true')
    plot.add_argument('--out', default='docs/figures')
    sw = sub.add_parser('sweep', help="the paper's Figures 12-19")
    sw.add_argument('--joint', choices=('theta1', 'theta4', 'theta6', 'theta5'),
                    required=True)
    sw.add_argument('--case', type=int, choices=(1, 2), default=1)
    sw.add_argument('--guess', choices=('a5zero', 'near'), default='a5zero')
    sw.add_argument('--out', default='docs/figures')
    figs = sub.add_parser('figures', help='every figure of docs/reproduction.md')
    figs.add_argument('--out', default='docs/figures')
    sub.add_parser('report', help='the claims table of docs/reproduction.md')
    urdf = sub.add_parser('urdf', help='the URDF of the config (base_frame to tool0)')
    urdf.add_argument('--name', default=None, help='robot name (default: the file name)')
    urdf.add_argument('--output', '-o', default=None, help='write here instead of stdout')
    plan = sub.add_parser('plan', help='plan a whole seam over every solution')
    plan.add_argument('csv', help='one pose per row: x y z qx qy qz qw [t] (m, s; # comments)')
    plan.add_argument('--seed', nargs=6, metavar='J', default=None,
                      help='where the arm starts (rad); default: a free start')
    plan.add_argument('--max-step', default=None,
                      help='largest joint move between waypoints (rad; default: max_joint_step '
                      'of the config, 0 = no limit)')
    plan.add_argument('--cost', choices=('max_abs', 'sum_sq'), default='max_abs',
                      help='per step: largest joint move, or sum of squares')
    plan.add_argument('--plot', default=None, help='write the joint curves to this PNG')
    plan.add_argument('--json', action='store_true')
    reach = sub.add_parser('reach', help='map of the solutions within the limits over a plane')
    reach.add_argument('--plane', choices=('xz', 'xy', 'yz'), default='xz')
    reach.add_argument('--offset', default='0.0',
                       help='coordinate of the plane along its normal (m)')
    reach.add_argument('--step', default='0.02', help='grid step (m)')
    reach.add_argument('--rpy-deg', nargs=3, metavar=('R', 'P', 'Y'), default=['180', '0', '0'],
                       help='tool orientation (deg, default: pointing down)')
    reach.add_argument('--plot', required=True, help='PNG to write')
    reach.add_argument('--json', action='store_true', help='also print the counts as JSON')
    return parser


#: Commands that reproduce the paper: without --config they use the paper's arm (wu2015).
PAPER_COMMANDS = ('plot-error', 'sweep', 'figures', 'report')


def load_model(path, command=None):
    """Load ``--config``; without it the paper's arm for the paper's commands, else MA1400."""
    if path is None and command in PAPER_COMMANDS:
        return RobotModel.wu2015()
    path = path or default_config()
    if path is None:
        raise InputError('no config/ma1400.yaml found; pass --config')
    try:
        return RobotModel.from_yaml(path)
    except ValueError as e:
        raise InputError('invalid config: %s' % e) from None


def cmd_urdf(model, args):
    from .urdf import urdf_text
    path = getattr(args, 'config', None) or default_config()
    try:
        params = validate_parameters(parameters_from_yaml(path) if path else {})
    except ValueError as e:
        raise InputError('invalid config: %s' % e) from None
    name = args.name or (os.path.splitext(os.path.basename(path))[0] if path else 'ma1400')
    text = urdf_text(model, robot_name=name, base_frame=params['base_frame'],
                     velocity=params['joint_limits.velocity'])
    if args.output is None:
        sys.stdout.write(text)
    else:
        try:
            with open(args.output, 'w', encoding='utf-8') as f:
                f.write(text)
        except OSError as e:
            raise InputError('cannot write %s: %s' % (args.output, e.strerror)) from None
        print(args.output)
    return 0


def config_max_step(path):
    """Read max_joint_step (rad; 0 = no limit) from the parameter file."""
    try:
        return validate_parameters(parameters_from_yaml(path or default_config()))[
            'max_joint_step']
    except ValueError as e:
        raise InputError('invalid config: %s' % e) from None


def cmd_fk(model, args):
    q = numbers(args.joints, 6, 'fk')
    if args.deg:
        q = np.radians(q)
    T = model.fk(q)
    quat = matrix_to_quat_xyzw(T[:3, :3])
    rpy = np.degrees(matrix_to_rpy(T[:3, :3]))
    if args.json:
        print(json.dumps({'xyz': T[:3, 3].tolist(), 'quat_xyzw': quat.tolist(),
                          'rpy_deg': rpy.tolist()}))
    else:
        print('xyz (m)        %12.6f %12.6f %12.6f' % tuple(T[:3, 3]))
        print('quat (xyzw)    %12.9f %12.9f %12.9f %12.9f' % tuple(quat))
        print('rpy (deg)      %12.6f %12.6f %12.6f' % tuple(rpy))
    return 0


def cmd_solve(model, args):
    if args.rpy_deg is not None:
        xyz = numbers(args.pose, 3, 'solve with --rpy-deg (X Y Z)')
        R = rpy_to_matrix(*np.radians(numbers(args.rpy_deg, 3, '--rpy-deg')))
    else:
        values = numbers(args.pose, 7, 'solve (X Y Z QX QY QZ QW)')
        xyz, quat = values[:3], values[3:]
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise InputError('the quaternion must have unit length, got norm %.9g' % norm)
        R = quat_xyzw_to_matrix(quat / norm)
    T = make_transform(xyz, R)
    seed = None
    if args.seed is not None:
        seed = numbers(args.seed, 6, '--seed')
        if args.deg:
            seed = np.radians(seed)
    r = model.ik(T, seed=seed, method=args.method)
    ref = model.home if seed is None else seed
    rows = model.ik_all(T, seed=ref) if args.all else ([r.q] if r.success else [])
    scale = 180.0 / math.pi if args.deg else 1.0
    entries = []
    for q in rows:
        pe, oe = model.residual(q, T)
        entries.append({'q': (np.asarray(q) * scale).tolist(), 'branch': model.branch_of(q),
                        'position_error': pe, 'orientation_error': oe})
    if args.json:
        print(json.dumps({'success': r.success, 'status': r.status, 'message': r.message,
                          'iterations': r.iterations, 'unit': 'deg' if args.deg else 'rad',
                          'solutions': entries}))
    else:
        print('%s: %s (iterations %d)' % (r.status, r.message, r.iterations))
        if entries:
            print('%-3s %-20s' % ('#', 'shoulder/elbow/wrist')
                  + ''.join('%11s' % n for n in model.joint_names)
                  + '   pos err (m)  rot err (rad)')
        for k, e in enumerate(entries):
            b = e['branch']
            print('%-3d %-20s' % (k, '%s/%s/%s' % (b['shoulder'], b['elbow'], b['wrist']))
                  + ''.join('%11.5f' % v for v in e['q'])
                  + '   %.1e      %.1e' % (e['position_error'], e['orientation_error']))
    if r.status in ('unreachable', 'not_converged') and not entries:
        return 1
    return 0 if entries else 1


def progress_printer(label):
    """Make a progress callback that draws on a terminal only (stderr)."""
    if not sys.stderr.isatty():
        return None

    def show(done, total):
        sys.stderr.write('\r%s %d/%d' % (label, done, total))
        if done == total:
            sys.stderr.write('\n')
        sys.stderr.flush()
    return show


def read_seam(path):
    """
    Read a seam CSV: one pose per row, ``x y z qx qy qz qw [t]`` (commas or spaces).

    :return: (Ts (N, 4, 4) m, t (N,) s or None).
    :raises InputError: naming the file and line of a bad row.
    """
    try:
        with open(path, 'r', encoding='utf-8') as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise InputError('cannot read %s: %s' % (path, e.strerror)) from None
    rows = []
    for k, line in enumerate(lines, 1):
        text = line.split('#', 1)[0].replace(',', ' ').split()
        if not text:
            continue
        if len(text) not in (7, 8) or (rows and len(text) != len(rows[0])):
            raise InputError('%s line %d: expected x y z qx qy qz qw [t] (7 or 8 numbers, the '
                             'same on every row), got %d' % (path, k, len(text)))
        values = numbers(text, len(text), '%s line %d' % (path, k))
        norm = float(np.linalg.norm(values[3:7]))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise InputError('%s line %d: the quaternion must have unit length, got norm %.9g'
                             % (path, k, norm))
        rows.append(values)
    if not rows:
        raise InputError('%s holds no poses' % path)
    data = np.array(rows)
    Ts = np.array([make_transform(r[:3], quat_xyzw_to_matrix(r[3:7] / np.linalg.norm(r[3:7])))
                   for r in data])
    return Ts, (data[:, 7] if data.shape[1] == 8 else None)


def cmd_plan(model, args, max_joint_step):
    import time
    Ts, t = read_seam(args.csv)
    seed = None if args.seed is None else numbers(args.seed, 6, '--seed')
    step = max_joint_step
    if args.max_step is not None:
        step = numbers([args.max_step], 1, '--max-step')[0]
    if step < 0.0:
        raise InputError('--max-step must be >= 0 rad (0 = no limit), got %r' % step)
    start = time.perf_counter()
    plan = model.plan_path(Ts, seed=seed, max_step=step if step > 0.0 else None,
                           cost=args.cost)
    seconds = time.perf_counter() - start
    solved = int(plan.ok.sum())
    summary = {'status': plan.status, 'message': plan.message, 'waypoints': len(Ts),
               'solved': solved, 'solved_fraction': solved / len(Ts),
               'continuous_prefix': plan.continuous_prefix(), 'breaks': plan.breaks.tolist(),
               'largest_joint_step': plan.largest_step(), 'cost': plan.cost,
               'plan_seconds': seconds,
               'seam_seconds': None if t is None else float(t[-1] - t[0])}
    if args.plot:
        from .plan_plots import plan_figure
        plan_figure(model, plan, args.plot, title=os.path.basename(args.csv))
    if args.json:
        summary['q'] = [q.tolist() if ok else None for q, ok in zip(plan.q, plan.ok)]
        print(json.dumps(summary))
    else:
        print('%s: %s' % (plan.status, plan.message))
        print('  solved %d of %d waypoints (%.1f %%), continuous from waypoint 0: %d'
              % (solved, len(Ts), 100.0 * solved / len(Ts), summary['continuous_prefix']))
        print('  breaks: %d%s' % (plan.breaks.size, (' at ' + ', '.join(
            str(b) for b in plan.breaks[:20].tolist())) if plan.breaks.size else ''))
        print('  largest joint step %.4f rad, cost %.4f, planned in %.2f s'
              % (summary['largest_joint_step'], plan.cost, seconds)
              + ('' if t is None else ', seam %.2f s long' % summary['seam_seconds']))
        if args.plot:
            print('  plot: %s' % args.plot)
    return 0 if plan.success else 1


def cmd_reach(model, args):
    from .plan_plots import reach_figure, reach_grid
    step = numbers([args.step], 1, '--step')[0]
    if not 0.001 <= step <= 1.0:
        raise InputError('--step must be in [0.001, 1] m, got %r' % step)
    offset = numbers([args.offset], 1, '--offset')[0]
    rpy = numbers(args.rpy_deg, 3, '--rpy-deg')
    R = rpy_to_matrix(*np.radians(rpy))
    try:
        from tqdm import tqdm

        def progress(items, total):
            return tqdm(items, total=total, desc='reach', unit='pose', file=sys.stderr,
                        disable=None)
    except ImportError:
        progress = None
    u, v, counts = reach_grid(model, args.plane, step, R, offset, progress)
    title = ('solutions within the limits, plane %s at %g m, tool rpy (%g, %g, %g) deg, '
             'step %g m' % (args.plane, offset, rpy[0], rpy[1], rpy[2], step))
    reach_figure(u, v, counts, args.plane, args.plot, title)
    if args.json:
        print(json.dumps({'plane': args.plane, 'u': u.tolist(), 'v': v.tolist(),
                          'counts': counts.tolist()}))
    else:
        print('%d of %d grid points reachable (up to %d solutions); plot: %s'
              % (int(np.count_nonzero(counts)), counts.size, int(counts.max()), args.plot))
    return 0


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            raise InputError('a command is required: fk, solve, urdf, plan, reach, '
                             'plot-error, sweep, figures or report')
        model = load_model(getattr(args, 'config', None), args.command)
        if args.command == 'fk':
            return cmd_fk(model, args)
        if args.command == 'solve':
            return cmd_solve(model, args)
        if args.command == 'urdf':
            return cmd_urdf(model, args)
        if args.command == 'plan':
            return cmd_plan(model, args, config_max_step(getattr(args, 'config', None)))
        if args.command == 'reach':
            return cmd_reach(model, args)
        from .paper_reproduction import figures
        if args.command == 'plot-error':
            if not args.all_cases and args.case is None:
                raise InputError('plot-error needs --case N or --all-cases')
            cases = range(1, 11) if args.all_cases else [args.case]
            for path in figures.error_figures(model, cases, args.out):
                print(path)
        elif args.command == 'sweep':
            print(figures.sweep_figure(model, args.joint, args.case, args.guess, args.out,
                                       progress_printer('sweep')))
        elif args.command == 'figures':
            for path in figures.all_figures(model, args.out, progress_printer):
                print(path)
        elif args.command == 'report':
            from .paper_reproduction.reproduce import claims, report_table
            print(report_table(claims(model, progress_printer('report'))))
        return 0
    except InputError as e:
        print('ma1400-ik: %s' % e, file=sys.stderr)
        return 2
    except ImportError as e:
        print('ma1400-ik: %s (figures need matplotlib: pip install .[plots])' % e,
              file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
