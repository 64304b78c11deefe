"""
The paper's method reproduces what the paper reports; the default is exact where it is not.

``method='paper'`` is checked against the paper's sweeps and failure region.
"""

import math

from conftest import FK_TOL
from ma1400_ik.kinematics import branch, paper, RobotModel
import numpy as np
import pytest

# The paper's cases 1 and 2 (degrees). OCR lost some minus signs; both readings are tested.
CASES = {
    'case1': (45.1, 23.6, 12.7, 56.7, 34.2, 78.9),
    'case1_neg_t4': (45.1, 23.6, 12.7, -56.7, 34.2, 78.9),
    'case2': (-67.8, 78.3, -95.6, 47.8, 27.8, 123.4),
    'case2_neg_t5_t6': (-67.8, 78.3, -95.6, 47.8, -27.8, -123.4),
}
PAPER_MAX_ITERATIONS = 5


@pytest.fixture(scope='module')
def model():
    """Build the paper's arm in the paper's convention: its cases are its DH angles."""
    return RobotModel.wu2015()


PAPER_ERROR_DEG = 1e-10


def joint_error_deg(q, q_true):
    d = (np.asarray(q) - q_true + math.pi) % (2 * math.pi) - math.pi
    return math.degrees(float(np.max(np.abs(d))))


def paper_solve(model, q_true):
    T = model.fk(q_true)
    guess = paper.initial_guess(model, T, q_true)
    if guess is None:
        return None
    return model.ik(T, seed=guess, method='paper')


@pytest.mark.parametrize('case', sorted(CASES))
@pytest.mark.parametrize('joint', [0, 3, 5])
def test_sweeps_converge_within_five_iterations(model, case, joint):
    solved = 0
    for value in range(-179, 180):
        q_deg = list(CASES[case])
        q_deg[joint] = value
        q = np.radians(q_deg)
        r = paper_solve(model, q)
        if r is None:
            continue      # the a5 = 0 guess does not exist for this pose (see the report)
        assert r.success, (value, r.message)
        assert r.iterations <= PAPER_MAX_ITERATIONS, (value, r.iterations)
        assert joint_error_deg(r.q, q) < PAPER_ERROR_DEG, value
        solved += 1
    assert solved >= 300


def test_theta5_sweep_lands_on_unexpected_solutions_just_below_zero(model):
    wrong = []
    for value in np.round(np.arange(-120.0, 120.05, 0.1), 1):
        q_deg = list(CASES['case1'])
        q_deg[4] = value
        q = np.radians(q_deg)
        r = paper_solve(model, q)
        if not r.success:
            # Only at theta5 = 0 exactly, where eqs. (12)-(13) divide by sin(theta5) = 0.
            assert value == 0.0 and r.status == 'not_converged', value
            continue
        if joint_error_deg(r.q, q) > 1e-6:        # FK-verified, but not the one sought
            wrong.append(value)
    # The paper: "an unexpected solution for theta5 between about -3 and 0 deg".
    assert wrong and min(wrong) >= -3.0 and max(wrong) <= 0.0
    assert len(wrong) >= 20


@pytest.mark.parametrize('theta5_deg', np.round(np.arange(-3.0, 0.05, 0.1), 1))
def test_the_default_method_is_exact_where_the_paper_fails(model, theta5_deg):
    q_deg = list(CASES['case1'])
    q_deg[4] = theta5_deg
    q = np.radians(q_deg)
    T = model.fk(q)
    r = model.ik(T, seed=q + 0.01)
    assert r.success and joint_error_deg(r.q, q) < 1e-7
    S = model.ik_all(T, within_limits=False)
    assert min(joint_error_deg(s, q) for s in S) < 1e-7


def test_error_function_vanishes_at_the_solution_and_is_limited(model):
    q = np.radians(CASES['case1'])
    theta = model.q_to_theta(q)
    P = branch.pose_floats(model.fk(q), model.geometry)
    shoulder, elbow = model.arm_signs(theta)
    e, _ = paper.error_deg(model.geometry, P, math.degrees(theta[5]), shoulder, elbow, 1.0)
    assert abs(e) < 1e-9
    for t6g in np.linspace(-539.0, 539.0, 50):
        e, _ = paper.error_deg(model.geometry, P, t6g, shoulder, elbow, 1.0)
        assert -180.0 < e <= 180.0


def test_paper_method_results_are_fk_verified(model):
    from ma1400_ik.kinematics.transforms import pose_errors
    for case in CASES.values():
        q = np.radians(case)
        r = paper_solve(model, q)
        pe, oe = pose_errors(model.fk(r.q), model.fk(q))
        assert pe <= FK_TOL and oe <= FK_TOL


def test_paper_cold_start_without_a_guess_says_so():
    model = RobotModel.wu2015()
    q = np.radians([-67.8, 78.3, -95.6, -27.0, 27.8, 123.4])
    r = model.ik(model.fk(q), method='paper')
    assert r.status == 'not_converged' and 'guess' in r.message
