"""
Message <-> numpy conversions for the node, with the checks that turn bad data into a reason.

Each ``*_from_msg`` function returns ``(value, None)`` or ``(None, reason)``: a malformed
message is data, never an exception. Strings that come from a message (frame ids, joint
names) appear in a reason only through :func:`quote`, shortened to :data:`QUOTE_LIMIT`.
"""

import array
import collections
import math

import numpy as np
from sensor_msgs.msg import JointState

from .kinematics.parameters import QUATERNION_NORM_TOLERANCE
from .kinematics.transforms import pose_matrix

#: A string from a message is quoted in logs and replies up to this many characters.
QUOTE_LIMIT = 64
#: At most this many strings of a list are quoted.
QUOTE_COUNT = 6


def quote(text, limit=QUOTE_LIMIT):
    """
    Quote a user string for a log line or a reply: ``"abc"``, or shortened when long.

    A string longer than ``limit`` characters becomes ``"<first limit>..." (N characters)``;
    characters that are not printable (newlines, escapes) are written as Python escapes.
    """
    text = str(text)
    head = ''.join(c if c.isprintable() else repr(c)[1:-1] for c in text[:limit])
    if len(text) <= limit:
        return '"%s"' % head
    return '"%s..." (%d characters)' % (head, len(text))


def quote_all(texts, limit=QUOTE_LIMIT, count=QUOTE_COUNT):
    """Quote a list of user strings, comma-separated, the first ``count`` of them."""
    texts = list(texts)
    quoted = [quote(t, limit) for t in texts[:count]]
    if len(texts) > count:
        quoted.append('... (%d in all)' % len(texts))
    return ', '.join(quoted)


def transform_from_pose_msg(pose):
    """
    ``geometry_msgs/Pose`` -> (T (4, 4) in metres, None) or (None, reason).

    The quaternion (x, y, z, w) must be finite and unit length to
    ``QUATERNION_NORM_TOLERANCE``; it is then renormalised so the rotation is orthonormal to
    rounding.
    """
    p, o = pose.position, pose.orientation
    # Each field of a message is a property: read once.
    px, py, pz, x, y, z, w = p.x, p.y, p.z, o.x, o.y, o.z, o.w
    isfinite = math.isfinite
    if not (isfinite(px) and isfinite(py) and isfinite(pz) and isfinite(x) and isfinite(y)
            and isfinite(z) and isfinite(w)):
        return None, 'the target pose contains NaN or infinite values'
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        return None, ('the target orientation is not a unit quaternion (norm %.9g, tolerance '
                      '%.0e)' % (norm, QUATERNION_NORM_TOLERANCE))
    return pose_matrix((px, py, pz), (x / norm, y / norm, z / norm, w / norm)), None


def q_from_joint_state(msg, joint_names):
    """
    Convert ``sensor_msgs/JointState`` to joint values in ``joint_names`` order.

    Returns (q (6,) rad, None) or (None, reason).

    With names, every joint of ``joint_names`` must appear exactly once (other joints are
    ignored). Without names, exactly six positions are taken in ``joint_names`` order.
    """
    names, positions = list(msg.name), list(msg.position)
    if names == joint_names and len(positions) == 6:
        # The usual case (names as configured, in order): no reordering to do.
        q = np.array(positions, dtype=float)
    elif not names:
        if len(positions) != 6:
            return None, ('a joint state without names must have 6 positions, got %d'
                          % len(positions))
        q = np.array(positions, dtype=float)
    else:
        if len(names) != len(positions):
            return None, ('the joint state has %d names but %d positions'
                          % (len(names), len(positions)))
        if len(set(names)) != len(names):
            dup = sorted(n for n, k in collections.Counter(names).items() if k > 1)
            return None, 'the joint state names %s more than once' % quote_all(dup)
        index = {n: i for i, n in enumerate(names)}
        missing = [n for n in joint_names if n not in index]
        if missing:
            return None, ('the joint state lacks joint(s) %s (expected %s)'
                          % (quote_all(missing), quote_all(joint_names)))
        q = np.array([positions[index[n]] for n in joint_names], dtype=float)
    if not np.all(np.isfinite(q)):
        return None, 'the joint state contains NaN or infinite positions'
    return q, None


def joint_state_msg(q, joint_names, stamp=None):
    """Joint values (6,) rad -> ``sensor_msgs/JointState`` with names and positions."""
    msg = JointState()
    msg.name = list(joint_names)
    return set_joint_state(msg, q, stamp)


def set_joint_state(msg, q, stamp=None):
    """
    Write joint values (6,) rad and the stamp into ``msg`` (a JointState); return it.

    The node's stream reuses one message this way: building a JointState costs more than
    the solve.
    """
    if stamp is not None:
        msg.header.stamp = stamp
    # An array('d') is taken as it is; a list would be type-checked element by element.
    msg.position = array.array('d', q.tolist() if hasattr(q, 'tolist') else q)
    return msg


def internal_error(e):
    """One line for an unexpected exception: its type and its message, shortened."""
    text = str(e).splitlines()[0] if str(e) else ''
    if len(text) > 200:
        text = text[:200] + '...'
    return 'internal error: %s: %s' % (type(e).__name__, text)
