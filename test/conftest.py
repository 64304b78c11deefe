"""Shared fixtures and tolerances of the test suite (SI units: metres, radians)."""

import os
import sys
import tempfile

from ma1400_ik.kinematics import RobotModel
import numpy as np
import pytest

#: The developer tools (tools/, not installed): the tests use their harness and stress runs.
TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tools')
sys.path.insert(0, os.path.normpath(TOOLS))

#: What every returned solution must satisfy (the documented FK tolerance).
FK_TOL = 1e-10
#: How closely a solution must reproduce the configuration a target was made from.
Q_TOL = 1e-9


@pytest.fixture(scope='session', params=['ma1400', 'wu2015'])
def model(request):
    """Each core test runs on both built-in arms: the real MA1400 and the paper's."""
    return RobotModel.builtin(request.param)


def wrap(x):
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(x), 2.0 * np.pi)


def random_q_within_limits(model, rng, n):
    """Draw n configurations uniformly inside the joint limits, shape (n, 6)."""
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    return lo + (hi - lo) * rng.uniform(size=(n, 6))


# ROS isolation for the node tests: a domain of our own, loopback discovery, logs in a
# temporary ROS_HOME. Set before anything calls rclpy.init().
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_HOME', tempfile.mkdtemp(prefix='ma1400_ik_ros_home_'))
