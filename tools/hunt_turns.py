"""
Hunt for misses of ``ik_all`` at singular poses without a reference: turn each about axis 1.

Turning a pose about axis 1 by an angle turns every solution's theta1 by that angle and
leaves its other joints alone, so ``ik_all`` of the turned pose must be ``ik_all`` of the
pose with theta1 turned. The grids of the search are fixed in theta1 and theta6, so a turn
moves a solution against them: a miss that depends on where a root falls in a grid cell
shows as a difference. Each pose (the singular families of test_kinematics_singular: full
stretch with C near axis 1, C near axis 1, full stretch, fold) is turned by two random
angles and by angles that put up to three of its roots within 3e-3 rad of theta1 = +-pi,
where the theta1 grid wraps.

With ``--spin`` the flange turns about axis 6 instead, which turns theta6 alone: a probe of
the theta6 search's grids, with seam angles that put a root's theta6 near 0, where its
range [0, 2 pi) wraps.

Prints each turn whose rows differ (by more than ``--tol`` rad, or in number) with what
reproduces it: the arm, the family, the DH angles and the turn (T = Rz(turn) @ fk(theta),
or ``turned(model, fk(theta), turn, spin=True)`` of test_kinematics_singular).
Judge one with the tests' ``judge(model, theta_turned, T=T)`` before calling it a defect:
near full stretch with C on the axis the joints are determined only to about 1e-5 rad, and
a close pair can come and go with the rounding of the pose.

    python tools/hunt_turns.py --seed 330000 --count 3000        # about 30 s on the kernels
"""

import argparse
import math
import os
import sys

# The pose generators and the wrap are the tests' own (test/ is not a package).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'test'))

from conftest import wrap  # noqa: E402
from ma1400_ik.kinematics import kernels  # noqa: E402
import numpy as np  # noqa: E402
from test_kinematics_singular import (centre_on_axis, elbow_at, geometry,  # noqa: E402
                                      stretch_on_axis, turned)

FAMILIES = ('stretch_on_axis', 'axis', 'stretch', 'fold')
OFFSETS = (0.0, 1e-12, 1e-9, 1e-7, 1e-5, 1e-3)     # m from axis 1, or rad from stretch/fold
THETA5 = (None, 0.0, math.pi, 1e-9)
PHI = (0.0, 1e-9, -1e-7, 1e-5)                       # elbow angle with C near the axis


def solutions(model, T):
    """Return ik_all of T as DH angles, shape (k, 6)."""
    S = model.ik_all(T, within_limits=False)
    return model.q_to_theta(S).reshape(-1, 6)


def distances(A, B):
    """Return each row of A's max-joint distance (rad, wrapped) to the nearest row of B."""
    if len(B) == 0:
        return np.full(len(A), math.inf)
    return np.array([np.min(np.max(np.abs(wrap(B - a)), axis=1)) for a in A])


def pose_of(model, rng):
    """Draw a family, its offsets and DH angles: (family, offset, theta (6,))."""
    family = FAMILIES[rng.integers(len(FAMILIES))]
    offset = OFFSETS[rng.integers(len(OFFSETS))] * rng.choice([-1.0, 1.0])
    theta5 = THETA5[rng.integers(len(THETA5))]
    if family == 'stretch_on_axis':
        theta = stretch_on_axis(model, rng, offset, PHI[rng.integers(len(PHI))])
    elif family == 'axis':
        theta = centre_on_axis(model, rng, offset, theta5)
    elif family == 'stretch':
        theta = elbow_at(model, rng, offset, theta5)
    else:
        theta = elbow_at(model, rng, math.pi + offset, theta5)
    return family, offset, theta


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seed', type=int, default=330000, help='first seed')
    parser.add_argument('--count', type=int, default=300, help='seeds (one pose per arm)')
    parser.add_argument('--tol', type=float, default=1e-6,
                        help='rows further apart than this (rad) differ')
    parser.add_argument('--numpy', action='store_true', help='the numpy path, not the kernels')
    parser.add_argument('--spin', action='store_true',
                        help='turn the flange about axis 6 (theta6), not the pose about axis 1')
    args = parser.parse_args(argv)
    kernels.ENABLED = not args.numpy
    turns = differ = 0
    for seed in range(args.seed, args.seed + args.count):
        rng = np.random.default_rng(seed)
        for name in ('paper', 'real'):
            model = geometry(name)
            family, offset, theta = pose_of(model, rng)
            T = model.fk(model.theta_to_q(theta))
            S = solutions(model, T)
            joint = 5 if args.spin else 0
            seam = 0.0 if args.spin else -math.pi
            angles = list(rng.uniform(-math.pi, math.pi, 2))
            for row in S[rng.permutation(len(S))[:3]]:
                angles.append(float(wrap(seam - row[joint] + rng.uniform(-3e-3, 3e-3))))
            for angle in angles:
                S2 = solutions(model, turned(model, T, angle, args.spin))
                S2[:, joint] -= angle
                d1, d2 = distances(S, S2), distances(S2, S)
                turns += 1
                if len(S) != len(S2) or np.any(d1 > args.tol) or np.any(d2 > args.tol):
                    differ += 1
                    print('seed %d %s %s offset %g: turn %r gives %d rows, %d unturned; '
                          'furthest %.2g rad; theta %r'
                          % (seed, name, family, offset, float(angle), len(S2), len(S),
                             max(d1.max(initial=0.0), d2.max(initial=0.0)),
                             [float(t) for t in theta]), flush=True)
    print('turns %d differ %d' % (turns, differ))
    return 0


if __name__ == '__main__':
    sys.exit(main())
