"""
Draw the README's two pictures with the installed command line, on the built-in MA1400.

    python tools/readme_figures.py [--out docs/figures] [--step 0.03]

- ``plan_torch_two_turns.png``: ``ma1400-ik plan`` on a seam made here by FK (a 720 deg torch
  turn about the tool axis while S sweeps 40 deg), which no single continuous path covers;
- ``reach_xz.png``: ``ma1400-ik reach`` over the xz plane with the tool pointing down.
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.transforms import matrix_to_quat_xyzw
import numpy as np


def torch_seam(model, n=721):
    """Make the seam's poses (n, 4, 4): T turns 720 deg while S sweeps 40 deg."""
    q0 = np.array([-0.35, 0.5, -0.2, 0.2, -1.0, model.qlim[5, 0] + math.radians(20.0)])
    Q = np.repeat(q0[None], n, axis=0)
    s = np.linspace(0.0, 1.0, n)
    Q[:, 5] += math.radians(720.0) * s
    Q[:, 0] += math.radians(40.0) * s
    return model.fk(Q)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--out', default=os.path.join(os.path.dirname(__file__), '..', 'docs',
                                                      'figures'))
    parser.add_argument('--step', default='0.03', help='reach grid step (m)')
    args = parser.parse_args(argv)
    model = RobotModel.ma1400()
    with tempfile.TemporaryDirectory() as tmp:
        csv = os.path.join(tmp, 'torch_two_turns.csv')
        with open(csv, 'w', encoding='utf-8') as f:
            f.write('# x y z qx qy qz qw (m): a 720 deg torch turn while S sweeps 40 deg\n')
            for T in torch_seam(model):
                f.write(' '.join('%.12f' % v for v in list(T[:3, 3])
                                 + list(matrix_to_quat_xyzw(T[:3, :3]))) + '\n')
        cli = [sys.executable, '-m', 'ma1400_ik.cli']
        subprocess.run(cli + ['plan', csv, '--max-step', '0.1', '--plot',
                              os.path.join(args.out, 'plan_torch_two_turns.png')], check=False)
    subprocess.run(cli + ['reach', '--plane', 'xz', '--step', args.step, '--rpy-deg', '180',
                          '0', '0', '--plot', os.path.join(args.out, 'reach_xz.png')],
                   check=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
