"""ik() and ik_path(): nearest-solution selection, warm and cold starts, statuses, bad input."""

import math
import os
import warnings

from conftest import FK_TOL, Q_TOL, random_q_within_limits
from ma1400_ik.kinematics import IKResult, RobotModel, STATUSES
from ma1400_ik.kinematics.config import DEFAULTS
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np
import pytest

DEG = math.pi / 180.0


def nearest_by_enumeration(model, T, seed):
    S = model.ik_all(T, seed=seed)
    return S[0], np.max(np.abs(S[0] - seed))


def assert_verified(model, T, r):
    assert r.success and r.status == 'success'
    pe, oe = pose_errors(model.fk(r.q), T)
    assert pe <= FK_TOL and oe <= FK_TOL
    assert r.position_error == pytest.approx(float(pe), abs=1e-15)
    assert r.orientation_error == pytest.approx(float(oe), abs=1e-15)


def test_warm_start_returns_the_source_configuration(model):
    rng = np.random.default_rng(1)
    for q in random_q_within_limits(model, rng, 200):
        T = model.fk(q)
        r = model.ik(T, seed=q + rng.uniform(-0.05, 0.05, 6))
        assert_verified(model, T, r)
        np.testing.assert_allclose(r.q, q, atol=Q_TOL)


def test_any_seed_gets_the_nearest_solution(model):
    # Seeds anywhere in the limits: the answer must be the enumeration's nearest.
    rng = np.random.default_rng(2)
    qs = random_q_within_limits(model, rng, 150)
    seeds = random_q_within_limits(model, rng, 150)
    for q, seed in zip(qs, seeds):
        T = model.fk(q)
        r = model.ik(T, seed=seed)
        assert_verified(model, T, r)
        _, best = nearest_by_enumeration(model, T, seed)
        assert np.max(np.abs(r.q - seed)) <= best + 1e-12


@pytest.mark.parametrize('phi', [0.02, 0.08, 0.15, 0.25, math.pi - 0.1])
def test_near_stretch_or_fold_warm_answers_are_the_nearest(model, phi):
    # The elbow angle phi = theta3 + beta near 0 (stretch) or pi (fold): the other elbow's
    # solution is close, which the fast path's certificate must exclude or leave alone.
    rng = np.random.default_rng(int(phi * 1000))
    beta = model.geometry.beta
    for q in random_q_within_limits(model, rng, 40):
        q[2] = (model.theta_to_q(np.r_[0, 0, phi * rng.choice([-1, 1]) - beta, 0, 0, 0]))[2]
        T = model.fk(q)
        seed = q + rng.uniform(-0.1, 0.1, 6)
        r = model.ik(T, seed=seed)
        if not r.success:            # q[2] moved outside the limits: nothing to compare
            assert not model.within_limits(q)
            continue
        assert_verified(model, T, r)
        _, best = nearest_by_enumeration(model, T, seed)
        assert np.max(np.abs(r.q - seed)) <= best + 1e-12


def test_seeds_next_to_a_close_pair_pick_the_nearer_one(model):
    # Two solutions 0.05 deg apart in theta6: from a seed between them the fast path must
    # not settle for the farther one.
    q = np.array([-2.597849, 1.859386, 1.108211, 0.296144, 0.740868, -2.510882])
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    for seed in (q, q + 0.0004, q - 0.0004, q + np.array([0, 0, 0, 0, 0, 0.0009])):
        r = model.ik(T, seed=seed)
        best = np.min(np.max(np.abs(S - seed), axis=1))
        assert np.max(np.abs(r.q - seed)) <= best + 1e-12


def test_cold_start_is_nearest_to_home():
    params = dict(DEFAULTS)
    params['home'] = [0.1, 0.5, -0.3, 0.2, 1.0, -0.4]
    model = RobotModel.from_parameters(params)
    rng = np.random.default_rng(3)
    for q in random_q_within_limits(model, rng, 30):
        T = model.fk(q)
        r = model.ik(T)
        assert_verified(model, T, r)
        _, best = nearest_by_enumeration(model, T, model.home)
        assert np.max(np.abs(r.q - model.home)) == pytest.approx(best, abs=1e-12)


def test_max_step_refuses_a_jump(model):
    q = np.array([0.2, 0.3, 0.1, 0.4, 0.5, 0.6])
    T = model.fk(q)
    far_seed = q + 0.4
    r = model.ik(T, seed=far_seed, max_step=0.1)
    assert not r.success and r.status == 'no_continuous' and r.q is None
    assert 'max_step' in r.message
    assert model.ik(T, seed=far_seed, max_step=0.5).success


def test_unreachable_pose(model):
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]
    r = model.ik(T)
    assert r.status == 'unreachable' and not r.success and r.q is None and r.message
    assert model.ik_all(T).shape == (0, 6)


def test_joint_limits_status():
    params = dict(DEFAULTS)
    params['joint_limits.lower'] = [-0.1] * 6
    params['joint_limits.upper'] = [0.1] * 6
    narrow = RobotModel.from_parameters(params)
    T = narrow.fk([1.0, 0.5, 0.2, 0.3, 0.8, 0.1])
    r = narrow.ik(T)
    assert r.status == 'joint_limits' and 'limits' in r.message
    assert narrow.ik_all(T, within_limits=False).shape[0] > 0


@pytest.mark.parametrize('poison', [np.nan, np.inf, -np.inf])
def test_non_finite_pose_is_invalid_pose(model, poison):
    T = model.fk(np.zeros(6))
    T[1, 3] = poison
    r = model.ik(T)
    assert r.status == 'invalid_pose' and 'NaN' in r.message
    assert model.ik_all(T).shape == (0, 6)


def test_non_rigid_rotation_is_invalid_pose(model):
    T = model.fk(np.zeros(6))
    T[:3, :3] *= 1.001
    r = model.ik(T)
    assert r.status == 'invalid_pose' and 'orthonormal' in r.message
    T = model.fk(np.zeros(6))
    T[:3, 0] *= -1.0
    assert model.ik(T).status == 'invalid_pose'


def test_tiny_non_orthonormality_is_tolerated(model):
    q = np.array([0.2, 0.3, 0.1, 0.4, 0.5, 0.6])
    T = model.fk(q)
    T[:3, :3] *= 1 + 1e-12
    r = model.ik(T, seed=q)
    assert r.success


@pytest.mark.parametrize('call', [
    lambda m: m.ik(np.eye(3)),
    lambda m: m.ik(np.eye(4), seed=np.zeros(5)),
    lambda m: m.ik_all(np.zeros((4, 4, 1))),
    lambda m: m.ik_path(np.zeros((4, 4)), np.zeros(6)),
    lambda m: m.ik_path(np.zeros((3, 4, 4)), np.zeros(7)),
])
def test_wrong_shapes_are_value_errors_naming_the_shape(model, call):
    with pytest.raises(ValueError, match='shape'):
        call(model)


@pytest.mark.parametrize('poison', [np.nan, np.inf, -np.inf])
def test_non_finite_seed_is_a_status_not_an_exception(model, poison):
    T = model.fk(np.array([0.2, 0.4, -0.1, 0.3, 0.9, -0.5]))
    seed = np.zeros(6)
    seed[3] = poison
    r = model.ik(T, seed=seed)
    assert r.status == 'invalid_seed' and not r.success and 'finite' in r.message
    assert model.ik(T, seed=seed, method='paper').status == 'invalid_seed'
    assert model.ik_all(T, seed=seed).shape == (0, 6)
    Q, ok = model.ik_path(T[None].repeat(3, axis=0), seed)
    assert not ok.any() and np.isnan(Q).all()


def test_bad_arguments_are_value_errors(model):
    with pytest.raises(ValueError, match='method'):
        model.ik(np.eye(4), method='newton')
    with pytest.raises(ValueError, match='max_step'):
        model.ik(np.eye(4), seed=np.zeros(6), max_step=-1.0)


def test_every_status_is_documented():
    readme = open(os.path.join(os.path.dirname(__file__), '..', 'README.md')).read()
    assert [s for s in STATUSES if '`%s`' % s not in readme] == []
    with pytest.raises(ValueError):
        IKResult(False, None, 'oops')


def weld_path(model, n=400):
    """Make a line then an arc at fixed tool orientation, shape (n, 4, 4)."""
    start = model.fk(np.array([0.1, 0.4, 0.1, 0.3, 0.8, 0.2]))
    Ts = np.repeat(start[None], n, axis=0)
    s = np.linspace(0.0, 1.0, n)
    half = n // 2
    Ts[:half, :3, 3] += np.outer(s[:half] * 2, [0.0, 0.3, 0.0])
    angle = (s[half:] - s[half]) * 2 * math.pi / 2
    centre = Ts[half - 1, :3, 3] + np.array([-0.1, 0.0, 0.0])
    Ts[half:, :3, 3] = centre + 0.1 * np.stack([np.cos(angle), np.sin(angle),
                                                np.zeros_like(angle)], axis=-1)
    return Ts


def test_ik_path_is_continuous_and_verified(model):
    Ts = weld_path(model)
    Q, ok = model.ik_path(Ts, seed=np.array([0.1, 0.4, 0.1, 0.3, 0.8, 0.2]), max_step=0.2)
    assert ok.all()
    pe, oe = pose_errors(model.fk(Q), Ts)
    assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
    assert np.max(np.abs(np.diff(Q, axis=0))) < 0.2


def test_ik_path_marks_failures_and_carries_on(model):
    Ts = weld_path(model, 50)
    Ts[20, :3, 3] = [5.0, 0.0, 0.0]
    Ts[30, 0, 0] = np.nan
    Q, ok = model.ik_path(Ts, seed=np.array([0.1, 0.4, 0.1, 0.3, 0.8, 0.2]))
    assert not ok[20] and not ok[30] and ok.sum() == 48
    assert np.isnan(Q[20]).all() and np.isfinite(Q[21]).all()


def test_ik_path_never_jumps_branch_silently(model):
    # Poses that cross from one arm branch's reach into another: with max_step the chain
    # refuses instead of flipping.
    q0 = np.array([0.0, 0.2, 0.0, 0.0, 0.6, 0.0])
    Ts = np.stack([model.fk(q0), model.fk(q0 + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.1])),
                   model.fk(np.array([2.5, 1.2, -2.0, 1.0, 1.0, 1.0]))])
    Q, ok = model.ik_path(Ts, seed=q0, max_step=0.3)
    assert ok[0] and ok[1] and not ok[2]


def chain_of_single_solves(model, Ts, seed, max_step=None):
    """ik_path's definition, one ik() call per pose (the reference for the batched path)."""
    prev, Q, ok = seed, np.full((len(Ts), 6), np.nan), np.zeros(len(Ts), dtype=bool)
    for i, T in enumerate(Ts):
        r = model.ik(T, seed=prev, max_step=max_step)
        if r.success:
            Q[i], ok[i], prev = r.q, True, r.q
    return Q, ok


def random_smooth_path(model, rng, n):
    """Make a random joint-space curve through the limits; return its poses (n, 4, 4), q0."""
    q0 = random_q_within_limits(model, rng, 1)[0]
    q1 = q0 + rng.uniform(-0.6, 0.6, 6)
    s = np.linspace(0.0, 1.0, n)[:, None]
    return model.fk(q0 + s * (q1 - q0) + 0.1 * np.sin(3.0 * s) * rng.uniform(-1, 1, 6)), q0


@pytest.mark.parametrize('case', range(12))
def test_ik_path_equals_the_chain_of_single_solves(model, case):
    # ik_path solves smooth stretches in blocks; every answer must be the one the
    # pose-by-pose chain gives (also across limits, near singularities, with max_step).
    rng = np.random.default_rng(100 + case)
    Ts, q0 = random_smooth_path(model, rng, 300)
    if case % 3 == 1:
        Ts[150] = model.fk(q0 + 2.0)                 # a jump the chain must refuse
    if case % 3 == 2:
        Ts[77, 0, 0] = np.nan                        # an invalid pose mid-path
    max_step = 0.3 if case % 2 else None
    Q, ok = model.ik_path(Ts, q0, max_step=max_step)
    Q_ref, ok_ref = chain_of_single_solves(model, Ts, q0, max_step=max_step)
    np.testing.assert_array_equal(ok, ok_ref)
    np.testing.assert_allclose(Q[ok], Q_ref[ok], atol=1e-9)


@pytest.mark.parametrize('through', ['close_pair', 'elbow_stretch', 'wrist_flip'])
def test_ik_path_through_hard_regions_equals_the_chain(model, through):
    # Paths through a close pair of solutions (0.05 deg apart in theta6), through full
    # stretch of the elbow and through theta5 = 0: there the nearest solution is not always
    # the root Newton finds first, so the batch must defer to the chain's certificate.
    beta = model.geometry.beta
    if through == 'close_pair':
        q0 = np.array([-2.597849, 1.859386, 1.108211, 0.296144, 0.740868, -2.510882])
        dq = np.array([0.002, -0.003, 0.004, 0.01, -0.02, 0.03])
    elif through == 'elbow_stretch':
        q0 = np.array([0.3, 0.2, -beta - 0.08, 0.4, 0.9, 0.2])
        dq = np.array([0.0, 0.0, 0.16, 0.05, -0.05, 0.1])
    else:
        q0 = np.array([0.3, 0.5, -0.2, 0.6, -0.1, 0.4])
        dq = np.array([0.0, 0.0, 0.0, 0.1, 0.2, -0.1])
    s = np.linspace(-1.0, 1.0, 150)[:, None]
    Ts = model.fk(q0 + s * dq)
    for seed in (q0 - dq, q0 - dq + 0.01):
        Q, ok = model.ik_path(Ts, seed)
        Q_ref, ok_ref = chain_of_single_solves(model, Ts, seed)
        np.testing.assert_array_equal(ok, ok_ref)
        np.testing.assert_allclose(Q[ok], Q_ref[ok], atol=1e-9)


def test_ik_path_with_tool_and_base_equals_the_chain():
    params = dict(DEFAULTS)
    params.update({'tool.xyz': [0.02, -0.01, 0.15],
                   'tool.quat_xyzw': [0.0, 0.0, math.sin(0.4), math.cos(0.4)],
                   'base.xyz': [0.5, 0.2, 0.1],
                   'base.quat_xyzw': [0.0, math.sin(0.1), 0.0, math.cos(0.1)]})
    model = RobotModel.from_parameters(params)
    rng = np.random.default_rng(7)
    Ts, q0 = random_smooth_path(model, rng, 200)
    Q, ok = model.ik_path(Ts, q0)
    Q_ref, ok_ref = chain_of_single_solves(model, Ts, q0)
    np.testing.assert_array_equal(ok, ok_ref)
    np.testing.assert_allclose(Q[ok], Q_ref[ok], atol=1e-9)


@pytest.mark.parametrize('x', [1e3, 1e150, 1e300])
def test_ik_path_through_huge_coordinates_warns_nothing_and_carries_on(model, x):
    Ts = weld_path(model, 100)
    Ts[40:50, 0, 3] = x
    with warnings.catch_warnings():
        warnings.simplefilter('error')              # numpy overflow warnings would raise
        Q, ok = model.ik_path(Ts, seed=np.array([0.1, 0.4, 0.1, 0.3, 0.8, 0.2]))
    assert not ok[40:50].any() and ok[:40].all() and ok[50:].all()


def test_ik_path_blocks_on_the_weld_path_match_single_solves(model):
    Ts = weld_path(model)
    seed = np.array([0.1, 0.4, 0.1, 0.3, 0.8, 0.2])
    Q, ok = model.ik_path(Ts, seed, max_step=0.2)
    Q_ref, ok_ref = chain_of_single_solves(model, Ts, seed, max_step=0.2)
    assert ok.all() and ok_ref.all()
    np.testing.assert_allclose(Q, Q_ref, atol=1e-12)


def test_results_carry_branch_flags():
    # 'wrist' is the sign of the DH angle theta5: + on the paper's arm is + on its B, while
    # the MA1400's B turns the other way (joint_sign -1).
    q = np.array([0.2, 0.3, 0.1, 0.4, 0.5, 0.6])
    for name, wrist in (('wu2015', 'noflip'), ('ma1400', 'flip')):
        model = RobotModel.builtin(name)
        r = model.ik(model.fk(q))
        assert r.branch == {'shoulder': 'front', 'elbow': 'up', 'wrist': wrist}, name


@pytest.mark.parametrize('x', [1e300, -1e308, 1e30, 50.0])
def test_huge_coordinates_are_unreachable_without_overflow(model, x):
    # Regression: these overflowed inside the solver (RuntimeWarnings) before the reach bound.
    import warnings
    T = np.eye(4)
    T[0, 3], T[2, 3] = x, x
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert model.ik(T).status == 'unreachable'
        assert model.ik_all(T).shape == (0, 6)
