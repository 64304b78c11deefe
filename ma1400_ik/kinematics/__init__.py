"""
ROS-free kinematics core of ma1400_ik: FK and every IK solution of the Yaskawa MA1400.

Imports numpy, PyYAML and numba (its warm-path kernels; optional) only. The public API::

    from ma1400_ik.kinematics import RobotModel, IKResult
    model = RobotModel.ma1400()                  # or RobotModel.from_yaml(path)
    T = model.fk(q)                              # (6,) rad -> (4, 4) m
    r = model.ik(T, seed)                        # -> IKResult (nearest to seed)
    S = model.ik_all(T)                          # -> (k, 6), every solution
    Q, ok = model.ik_path(Ts, seed)              # (N, 4, 4) -> (N, 6), (N,)
"""

from .model import RobotModel
from .result import IKResult, STATUSES

__all__ = ['RobotModel', 'IKResult', 'STATUSES']
