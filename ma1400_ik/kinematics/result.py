"""The result object every IK call returns: a failure is a status, never an exception."""

from dataclasses import dataclass
from typing import Optional

import numpy as np

#: Every value ``IKResult.status`` can take.
STATUSES = ('success', 'unreachable', 'joint_limits', 'no_continuous', 'invalid_pose',
            'invalid_seed', 'not_converged')


@dataclass
class IKResult:
    """
    Outcome of one IK solve.

    :ivar success: True when ``q`` reaches the target (FK-verified to the model's tolerance).
    :ivar q: ndarray, shape (6,), joint values (rad) in the controller's convention, or None.
    :ivar status: one of :data:`STATUSES`.
    :ivar iterations: root-finding iterations spent (0 for a closed form).
    :ivar position_error: FK residual of ``q`` (m); NaN without ``q``.
    :ivar orientation_error: FK residual of ``q`` (rad); NaN without ``q``.
    :ivar message: a sentence a user can act on.
    :ivar branch: dict of named branch flags of ``q`` (shoulder, elbow, wrist), or None.
    """

    success: bool
    q: Optional[np.ndarray]
    status: str
    iterations: int = 0
    position_error: float = float('nan')
    orientation_error: float = float('nan')
    message: str = ''
    branch: Optional[dict] = None

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError('unknown IK status %r' % (self.status,))

    @classmethod
    def failure(cls, status, message, iterations=0):
        """Make a result without a solution."""
        return cls(False, None, status, iterations, message=message)
