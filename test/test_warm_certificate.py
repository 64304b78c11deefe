"""
The warm path near the singular families: ``ik`` from a seed is the nearest solution.

The compiled warm path certifies an answer by cheap bounds, or where they fail (near full
stretch or fold, theta5 near 0, C near axis 1) by g's roots within the answer's step of the
seed (``enumeration.warm_nearest``). Either way the answer must be the solution nearest the
seed that the dense-search reference finds, at its winding nearest the seed within limits.
"""

import math

from ma1400_ik.kinematics import kernels, RobotModel
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np
import pytest
from reference_ik import reference_solutions
from test_kinematics_singular import geometry

ARMS = ('ma1400', 'wu2015')
WARM = 'Solved by a warm start from the seed.'
#: The answer may move at most this much (rad) further than the nearest reference row: the
#: reference rows are accurate to about 1e-9 rad.
NEAREST_TOL = 1e-8
needs_jit = pytest.mark.skipif(not kernels.ENABLED, reason='the compiled path is off')


def _forearm_angle(model):
    return math.atan2(model.dh.d[3], model.dh.a[2])


def _family(model, name, rng):
    """DH angles of one pose of the family (from the DH table only, no solver code)."""
    theta = rng.uniform(-math.pi, math.pi, 6)
    beta = _forearm_angle(model)
    if name == 'stretch':
        theta[2] = rng.choice([-1.0, 1.0]) * rng.uniform(1e-6, 0.25) - beta
    elif name == 'fold':
        theta[2] = math.pi + rng.choice([-1.0, 1.0]) * rng.uniform(1e-6, 0.25) - beta
    elif name == 'wrist':
        theta[4] = rng.choice([0.0, math.pi]) + rng.uniform(-0.05, 0.05)
    return theta


def _within_limits(model, Q):
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    return np.all((Q >= lo - 1e-12) & (Q <= hi + 1e-12), axis=1)


def _nearest_reference(model, T, seed):
    """Max-joint move (rad) from seed to the nearest reference solution within the limits."""
    ref = model.theta_to_q(reference_solutions(model, model.flange_pose(T), singular=True))
    if len(ref) == 0:
        return math.inf
    best = math.inf
    for shift in (-1.0, 0.0, 1.0):
        wound = ref + 2.0 * math.pi * (np.round((seed - ref) / (2.0 * math.pi)) + shift)
        ok = _within_limits(model, wound)
        if ok.any():
            best = min(best, float(np.min(np.max(np.abs(wound[ok] - seed), axis=1))))
    return best


@needs_jit
@pytest.mark.parametrize('family', ['stretch', 'fold', 'wrist'])
@pytest.mark.parametrize('name', ['real', 'paper'])
def test_warm_answer_is_the_nearest_solution_near_the_singular_families(name, family):
    """Both geometries with wide limits (the MA1400's own exclude the fold)."""
    model = geometry(name)
    rng = np.random.default_rng(['stretch', 'fold', 'wrist'].index(family) + 10 * (name == 'real'))
    warm = 0
    for _ in range(12):
        q = model.theta_to_q(_family(model, family, rng))
        T = model.fk(q)
        seed = q + rng.uniform(-0.05, 0.05, 6)
        r = model.ik(T, seed)
        assert r.success, (q.tolist(), seed.tolist(), r.status)
        pe, oe = pose_errors(model.fk(r.q), T)
        assert pe <= model.tolerance and oe <= model.tolerance
        got = float(np.max(np.abs(r.q - seed)))
        best = _nearest_reference(model, T, seed)
        assert got <= best + NEAREST_TOL, (q.tolist(), seed.tolist(), got, best, r.message)
        warm += r.message == WARM
    # The warm certificate, not the enumeration, answers most of these.
    assert warm >= 9, warm


@needs_jit
@pytest.mark.parametrize('name', ARMS)
def test_warm_path_certifies_nearly_every_near_seed(name):
    """Seeds 0.05 rad from random configurations: at most 1 % go to the enumeration."""
    model = RobotModel.builtin(name)
    rng = np.random.default_rng(5)
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    Q = lo + (hi - lo) * rng.uniform(size=(400, 6))
    seeds = Q + rng.uniform(-0.05, 0.05, size=Q.shape)
    warm = 0
    for q, seed in zip(Q, seeds):
        T = model.fk(q)
        r = model.ik(T, seed)
        assert r.success
        warm += r.message == WARM
        if r.message == WARM:
            # Certified nearest: no solution of the enumeration (every winding within
            # the limits) is nearer the seed.
            S = model.ik_all(T)
            assert np.max(np.abs(r.q - seed)) <= np.min(np.max(np.abs(S - seed), axis=1)) + 1e-9
    assert warm >= 0.99 * len(Q), warm
