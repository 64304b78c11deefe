"""
Every IK solution: round trips, completeness, the known traps, limits and windings.

Seeded round trips, an independent dense-search completeness check, the known traps as
pinned poses, joint limits and windings.
"""

import math

from conftest import FK_TOL, Q_TOL, random_q_within_limits, wrap
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.config import DEFAULTS
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np
import pytest
from reference_ik import reference_solutions

DEG = math.pi / 180.0


def assert_all_verified(model, T, S):
    pe, oe = pose_errors(model.fk(S), T)
    assert np.all(pe <= FK_TOL) and np.all(oe <= FK_TOL), (pe.max(), oe.max())


def assert_distinct(S):
    for i in range(len(S)):
        for j in range(i + 1, len(S)):
            assert np.max(np.abs(wrap(S[i] - S[j]))) > 1e-7, (i, j)


def contains(S, q, tol=Q_TOL):
    return len(S) > 0 and np.min(np.max(np.abs(wrap(S - q)), axis=1)) <= tol


def conditioning_tolerance(model, q):
    """
    Q_TOL, or looser within 1e-3 rad of the elbow singularity (full stretch / folded).

    There the map from joints to pose is singular: a pose exact to rounding (1e-16) only
    pins the joints to about sqrt(1e-16) / |sin phi|; the FK residual stays below FK_TOL.
    """
    phi = model.q_to_theta(q)[2] + model.geometry.beta
    return Q_TOL if abs(math.sin(phi)) > 1e-3 else 1e-6


def test_random_round_trips_find_the_source_and_only_true_solutions(model):
    rng = np.random.default_rng(20261213)
    counts = []
    for q in rng.uniform(-math.pi, math.pi, size=(400, 6)):
        T = model.fk(q)
        S = model.ik_all(T, within_limits=False)
        assert contains(S, q, conditioning_tolerance(model, q))
        assert_all_verified(model, T, S)
        assert_distinct(S)
        counts.append(len(S))
    counts = np.array(counts)
    assert counts.min() >= 2 and counts.max() <= 16
    assert 6.0 <= counts.mean() <= 8.5, counts.mean()


def test_matches_an_independent_dense_search(model):
    rng = np.random.default_rng(11)
    for q in rng.uniform(-math.pi, math.pi, size=(25, 6)):
        T = model.fk(q)
        ours = model.ik_all(T, within_limits=False)
        ref = model.theta_to_q(reference_solutions(model, T))
        assert len(ref) == len(ours), (q.tolist(), len(ref), len(ours))
        for r in ref:
            assert contains(ours, r, 1e-7)


# Pinned poses: each names the trap it holds. Joint values in radians.
CLOSE_PAIR_0_05_DEG = [-2.597849, 1.859386, 1.108211, 0.296144, 0.740868, -2.510882]
CLOSE_PAIR_0_19_DEG = [2.213178, -0.589626, -1.31316, -1.55382, -1.833922, -1.928472]
# theta4 near 0 / 180 deg: several branches vanish together and g is tiny over a stretch.
THETA4_NEAR_ZERO = [x * DEG for x in (-139.99, -28.97, -37.15, 0.01, -90.26, -62.56)]
THETA4_NEAR_180 = [x * DEG for x in (96.26, -62.4, 128.37, -179.93, 47.56, -71.63)]
THREE_BRANCH_CLUSTER = [x * DEG for x in (-11.77, 38.31, -70.76, 0.65, -169.22, 20.96)]


def _pair_gap(S):
    gaps = [abs(wrap(S[i, 5] - S[j, 5])) for i in range(len(S)) for j in range(i + 1, len(S))]
    return min(gaps)


# Close pairs on the real MA1400 (found by a seeded search over random poses): two
# solutions, on different branches, whose theta6 differ by about 0.001 and 0.0002 deg.
MA1400_CLOSE_PAIR_0_001_DEG = [x * DEG for x in (-138.35, 167.8, 27.48, 50.58, 15.76, -132.03)]
MA1400_CLOSE_PAIR_0_0002_DEG = [x * DEG for x in (-101.37, 75.02, -144.6, 176.32, -103.08,
                                                  -172.55)]


@pytest.mark.parametrize('arm, q, max_gap_deg', [
    ('wu2015', CLOSE_PAIR_0_05_DEG, 0.1),
    ('wu2015', CLOSE_PAIR_0_19_DEG, 0.3),
    ('ma1400', MA1400_CLOSE_PAIR_0_001_DEG, 0.002),
    ('ma1400', MA1400_CLOSE_PAIR_0_0002_DEG, 0.0004),
])
def test_close_pairs_in_theta6_are_both_found(arm, q, max_gap_deg):
    model = RobotModel.builtin(arm)
    T = model.fk(np.array(q))
    S = model.ik_all(T, within_limits=False)
    assert contains(S, np.array(q))
    assert _pair_gap(S) < max_gap_deg * DEG
    ref = model.theta_to_q(reference_solutions(model, T, n=200000))
    assert len(ref) == len(S)
    assert_all_verified(model, T, S)


@pytest.mark.parametrize('q', [THETA4_NEAR_ZERO, THETA4_NEAR_180, THREE_BRANCH_CLUSTER])
def test_clusters_where_the_branch_product_is_tiny(model, q):
    T = model.fk(np.array(q))
    S = model.ik_all(T, within_limits=False)
    assert contains(S, np.array(q))
    assert_all_verified(model, T, S)
    assert_distinct(S)


@pytest.mark.parametrize('margin', [1e-3, 1e-6, 1e-9, 0.0])
def test_reach_boundary_where_the_two_elbows_meet(model, margin):
    # The elbow is straight when theta3 + beta = 0 (K = 1): the arm at full stretch.
    beta = model.geometry.beta
    q = np.array([0.4, 0.3, -beta + margin, 0.7, 0.9, -1.1])
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    assert contains(S, q, 1e-7 if margin == 0.0 else Q_TOL)
    assert_all_verified(model, T, S)
    assert_distinct(S)


@pytest.mark.parametrize('theta5', [0.0, 1e-12, -1e-9, 1e-6, -2.5 * DEG])
def test_theta5_zero_and_near_it(model, theta5):
    q = np.array([45.1 * DEG, 23.6 * DEG, 12.7 * DEG, 56.7 * DEG, theta5, 78.9 * DEG])
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    assert contains(S, q)
    assert_all_verified(model, T, S)
    assert_distinct(S)


@pytest.mark.parametrize('offset', [0.0, 1e-3, 0.02, 0.05])
def test_wrist_centre_close_to_axis_1(model, offset):
    # Choose theta2, theta3 so that the origin of frame 4 sits `offset` from axis 1.
    g = model.geometry
    q = np.array([0.3, 0.0, 0.0, 0.5, 0.8, -0.4])
    best = None
    for t2 in np.linspace(-1.5, 1.5, 3001):
        theta = model.q_to_theta(np.array([0.3, t2, 0.0, 0.0, 0.0, 0.0]))
        t23 = theta[1] + theta[2]
        radial = g.a1 + g.a2 * math.cos(theta[1]) + g.a3 * math.cos(t23) - g.d4 * math.sin(t23)
        if best is None or abs(radial - offset) < abs(best[1] - offset):
            best = (t2, radial)
    q[1] = best[0]
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    assert contains(S, q)
    assert_all_verified(model, T, S)
    ref = model.theta_to_q(reference_solutions(model, T, n=100000))
    assert len(ref) == len(S)


def test_within_limits_keeps_only_legal_rows_and_adds_windings(model):
    q = np.array([0.2, 0.3, 0.1, 0.4, 0.5, 190 * DEG])       # T = 190 deg: also -170 deg
    T = model.fk(q)
    S = model.ik_all(T)
    assert np.all(model.within_limits(S))
    assert contains(S, q, Q_TOL) and np.min(np.max(np.abs(S - q), axis=1)) <= Q_TOL
    other = q.copy()
    other[5] -= 2 * math.pi
    assert np.min(np.max(np.abs(S - other), axis=1)) <= Q_TOL
    unlimited = model.ik_all(T, within_limits=False)
    assert len(S) >= 1 and len(unlimited) >= 1


def test_random_poses_within_limits_are_found(model):
    rng = np.random.default_rng(5)
    for q in random_q_within_limits(model, rng, 150):
        S = model.ik_all(model.fk(q))
        assert np.min(np.max(np.abs(S - q), axis=1)) <= Q_TOL


def test_sorted_nearest_to_the_seed_first(model):
    q = np.array([0.2, 0.3, 0.1, 0.4, 0.5, 0.6])
    S = model.ik_all(model.fk(q), seed=q)
    np.testing.assert_allclose(S[0], q, atol=Q_TOL)
    d = np.max(np.abs(S - q), axis=1)
    assert np.all(np.diff(d) >= 0.0)


def test_spherical_wrist_closed_form():
    params = dict(DEFAULTS)
    params['dh.a'] = [0.150, 0.760, 0.220, 0.0, 0.0, 0.0]
    sph = RobotModel.from_parameters(params)
    assert sph.geometry.spherical
    rng = np.random.default_rng(8)
    for q in rng.uniform(-math.pi, math.pi, size=(100, 6)):
        T = sph.fk(q)
        S = sph.ik_all(T, within_limits=False)
        assert contains(S, q)
        assert_all_verified(sph, T, S)
        assert len(S) <= 8


def test_other_lengths_of_the_family_just_work():
    params = dict(DEFAULTS)
    params['dh.a'] = [0.100, 0.614, 0.200, 0.0, 0.030, 0.0]
    params['dh.d'] = [0.450, 0.0, 0.0, 0.640, 0.0, 0.100]
    other = RobotModel.from_parameters(params)
    rng = np.random.default_rng(9)
    for q in rng.uniform(-math.pi, math.pi, size=(100, 6)):
        T = other.fk(q)
        S = other.ik_all(T, within_limits=False)
        assert contains(S, q)
        assert_all_verified(other, T, S)


def test_tool_and_base_round_trip():
    params = dict(DEFAULTS)
    params['tool.xyz'] = [0.0, 0.05, 0.25]
    params['tool.quat_xyzw'] = [math.sin(0.3), 0.0, 0.0, math.cos(0.3)]
    params['base.xyz'] = [0.5, 0.2, 0.8]
    params['base.quat_xyzw'] = [0.0, 0.0, 1.0, 0.0]
    tooled = RobotModel.from_parameters(params)
    rng = np.random.default_rng(10)
    for q in random_q_within_limits(tooled, rng, 50):
        T = tooled.fk(q)
        S = tooled.ik_all(T)
        assert np.min(np.max(np.abs(S - q), axis=1)) <= Q_TOL
        assert_all_verified(tooled, T, S)


def test_one_pass_branch_values_match_the_scalar_branch_function():
    """The enumeration's shared four-branch pass computes what branch_scalar computes."""
    from ma1400_ik.kinematics import branch
    model = RobotModel.ma1400()
    g = model.geometry
    rng = np.random.default_rng(11)
    for _ in range(100):
        P = branch.pose_floats(model.fk(rng.uniform(-3.0, 3.0, 6)), g)
        t6 = float(rng.uniform(-4.0, 4.0))
        values = branch._abs_branch_values(g, P, t6)
        for (s, e), v in zip(branch.BRANCHES, values):
            f, _, K = branch.branch_scalar(g, P, t6, s, e, angles=True)
            if abs(K) <= 1.0 + 1e-12:
                assert abs(v - abs(f)) <= 1e-15
            else:
                assert v == math.inf
