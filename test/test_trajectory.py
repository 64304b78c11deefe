"""The PlanPath request -> plan -> JointTrajectory logic, in process (no DDS)."""

from ma1400_ik.client import pose_msg
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.parameters import DEFAULTS
from ma1400_ik.trajectory import fill_plan_response, MAX_DURATION
from ma1400_ik_interfaces.srv import PlanPath
import numpy as np
import pytest

MODEL = RobotModel.ma1400()


def request_of(Q, speed, frame='base_link'):
    request = PlanPath.Request(cartesian_speed=speed, max_joint_step=0.1, free_start=True)
    request.path.header.frame_id = frame
    request.path.poses = [pose_msg(T) for T in MODEL.fk(np.asarray(Q))]
    return request


def answer(request):
    warnings = []
    response = fill_plan_response(MODEL, dict(DEFAULTS), None, request, PlanPath.Response(),
                                  warnings.append)
    return response, warnings


@pytest.mark.parametrize('speed', [1e-12, 1e-300])
def test_a_trajectory_longer_than_a_duration_holds_is_refused(speed):
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, 0.3])
    response, warnings = answer(request_of([q0, q0 + 0.01], speed))
    assert response.error_code == PlanPath.Response.INVALID_PATH and not response.success
    assert 'Duration' in response.message and warnings
    assert len(response.trajectory.points) == 0


def test_an_ordinary_speed_is_timed_within_a_duration():
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, 0.3])
    response, _ = answer(request_of([q0, q0 + 0.01], 0.05))
    assert response.success, response.message
    last = response.trajectory.points[-1].time_from_start
    assert 0 < last.sec + 1e-9 * last.nanosec < MAX_DURATION


def test_a_long_frame_id_is_quoted_short():
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, 0.3])
    response, warnings = answer(request_of([q0], 0.05, frame='x' * 100000))
    assert response.error_code == PlanPath.Response.INVALID_FRAME
    assert len(response.message) < 400 and all(len(w) < 400 for w in warnings)


def codes(srv):
    """Return the int constants of a service response, by name."""
    return {n: getattr(srv.Response, n) for n in dir(srv.Response)
            if n.isupper() and isinstance(getattr(srv.Response, n), int)}


def test_the_error_codes_mean_the_same_in_both_services():
    from ma1400_ik_interfaces.srv import SolveIK
    plan, solve = codes(PlanPath), codes(SolveIK)
    by_value = {v: n for n, v in solve.items()}
    for name, value in plan.items():
        # A shared name has the shared value; a value of SolveIK's is used only for its name
        # (INVALID_START is PlanPath's INVALID_SEED).
        assert solve.get(name, value) == value, name
        assert by_value.get(value, name) in (name, 'INVALID_SEED'), (name, value)
    assert len(set(plan.values())) == len(plan)
