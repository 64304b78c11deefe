"""Property tests (hypothesis): round trips and 'never raise on data, never lie'."""

import math

from conftest import FK_TOL
from hypothesis import given, HealthCheck, settings, strategies as st
from ma1400_ik.kinematics import RobotModel, STATUSES
from ma1400_ik.kinematics.transforms import make_transform, pose_errors, quat_xyzw_to_matrix
from ma1400_ik.kinematics.transforms import rigid_mask, rigid_problem
import numpy as np

MODEL = RobotModel.ma1400()
angle = st.floats(-math.pi, math.pi, allow_nan=False)
joints = st.lists(angle, min_size=6, max_size=6).map(np.array)
anything = st.floats(allow_nan=True, allow_infinity=True, width=64)
unit = st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=4).filter(
    lambda v: sum(c * c for c in v) > 1e-6)
coordinate = st.floats(-3.0, 3.0, allow_nan=False)
SETTINGS = settings(max_examples=300, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def assert_path_agrees_with_ik(Q, ok, T, r):
    """Check that a one-pose ik_path from a seed succeeds exactly when ik does, FK-true."""
    assert ok[0] == r.success, r.status
    if ok[0]:
        pe, oe = pose_errors(MODEL.fk(Q[0]), T)
        assert pe <= FK_TOL and oe <= FK_TOL and MODEL.within_limits(Q[0])
    else:
        assert np.all(np.isnan(Q[0]))


@SETTINGS
@given(joints)
def test_every_configuration_is_among_all_solutions(q):
    T = MODEL.fk(q)
    S = MODEL.ik_all(T, within_limits=False)
    d = np.min(np.max(np.abs((S - q + math.pi) % (2 * math.pi) - math.pi), axis=1))
    phi = MODEL.q_to_theta(q)[2] + MODEL.geometry.beta
    assert d <= (1e-9 if abs(math.sin(phi)) > 1e-3 else 1e-6)


@SETTINGS
@given(unit, st.lists(coordinate, min_size=3, max_size=3), st.none() | joints)
def test_random_rigid_poses_never_raise_and_never_lie(quat, xyz, seed):
    quat = np.array(quat) / np.linalg.norm(quat)
    T = make_transform(xyz, quat_xyzw_to_matrix(quat))
    r = MODEL.ik(T, seed=seed)
    assert r.status in STATUSES and r.message
    if r.success:
        pe, oe = pose_errors(MODEL.fk(r.q), T)
        assert pe <= FK_TOL and oe <= FK_TOL and MODEL.within_limits(r.q)
    S = MODEL.ik_all(T)
    if len(S):
        pe, oe = pose_errors(MODEL.fk(S), T)
        assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
    if seed is None:
        # Unseeded, ik picks among exactly the solutions ik_all lists.
        assert r.success == (len(S) > 0), (r.status, len(S))
    else:
        # A seed can add a solution (the local solve competes with the enumeration), but a
        # seeded failure means there is none within the limits.
        assert r.success or len(S) == 0, (r.status, len(S))


@SETTINGS
@given(st.lists(anything, min_size=16, max_size=16))
def test_garbage_matrices_are_reported_not_raised(values):
    T = np.array(values).reshape(4, 4)
    r = MODEL.ik(T)
    assert r.status in STATUSES
    if r.success:
        pe, oe = pose_errors(MODEL.fk(r.q), T)
        assert pe <= FK_TOL and oe <= FK_TOL
    zero = np.zeros(6)
    Q, ok = MODEL.ik_path(T[None], zero)
    assert_path_agrees_with_ik(Q, ok, T, MODEL.ik(T, seed=zero))


@SETTINGS
@given(st.lists(anything, min_size=16, max_size=16), st.lists(anything, min_size=6, max_size=6))
def test_garbage_seeds_are_reported_not_raised(values, seed):
    T = MODEL.fk(np.array([0.2, 0.4, -0.1, 0.3, 0.9, -0.5]))
    for target in (T, np.array(values).reshape(4, 4)):
        r = MODEL.ik(target, seed=np.array(seed))
        assert r.status in STATUSES and r.message
        if r.success:
            pe, oe = pose_errors(MODEL.fk(r.q), target)
            assert pe <= FK_TOL and oe <= FK_TOL and np.all(np.isfinite(seed))
        S = MODEL.ik_all(target, seed=np.array(seed))
        if len(S):
            pe, oe = pose_errors(MODEL.fk(S), target)
            assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
        Q, ok = MODEL.ik_path(target[None], np.array(seed))
        assert_path_agrees_with_ik(Q, ok, target, r)


@SETTINGS
@given(st.lists(anything, min_size=16, max_size=16), unit, st.floats(0.0, 1e-5))
def test_batched_rigid_check_agrees_with_the_single_one(values, quat, noise):
    quat = np.array(quat) / np.linalg.norm(quat)
    near = make_transform([0.1, 0.2, 0.3], quat_xyzw_to_matrix(quat))
    near[:3, :3] += noise * np.sin(np.arange(9.0)).reshape(3, 3)   # on both sides of 1e-6
    Ts = np.stack([np.array(values).reshape(4, 4), near])
    assert rigid_mask(Ts).tolist() == [rigid_problem(T) is None for T in Ts]
