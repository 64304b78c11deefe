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
from .kinematics.parameters import QUATERNION_NORM_TOLERANCE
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
    base_frame, name = 'base_link', args.name
    if path is not None:
        base_frame = parameters_from_yaml(path).get('base_frame', base_frame)
        name = name or os.path.splitext(os.path.basename(path))[0]
    text = urdf_text(model, robot_name=name or 'ma1400', base_frame=base_frame,
                     velocity=getattr(model, 'qd_max', None))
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
        pe, oe = model._residual(np.asarray(q), T)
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


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            raise InputError('a command is required: fk, solve, urdf, plot-error, sweep, '
                             'figures or report')
        model = load_model(getattr(args, 'config', None), args.command)
        if args.command == 'fk':
            return cmd_fk(model, args)
        if args.command == 'solve':
            return cmd_solve(model, args)
        if args.command == 'urdf':
            return cmd_urdf(model, args)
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
