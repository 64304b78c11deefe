"""
What a client of the running ``ik_node`` needs: one helper for each chore.

Used by the demo, the developer tools in ``tools/`` and the tests alike:

- :func:`find_executable` and :func:`default_config`: the installed node and its parameter
  file, found through ``AMENT_PREFIX_PATH`` as ``ros2 run`` would (never the working
  directory); the command line uses these two, so they need no ROS import (the message
  types are imported where they are used);
- :func:`pose_msg` and :func:`matrix_of_pose`: ``T_base_tool`` (4, 4), metres <->
  ``geometry_msgs/PoseStamped`` (quaternion in ROS's x, y, z, w order);
- :func:`wait_for_round_trip`: one target answered end to end before a stream starts;
- :class:`Streamer`: the rate-paced publisher of targets that collects the answers.
"""

import math
import os
import time

import numpy as np

from .kinematics.transforms import matrix_to_quat_xyzw

PACKAGE = 'ma1400_ik'
#: The node's names as a client sees them (the node is named ``ma1400_ik``).
TARGET_TOPIC = '/ma1400_ik/target_pose'
SOLUTION_TOPIC = '/ma1400_ik/joint_solution'
SOLVE_SERVICE = '/ma1400_ik/solve_ik'
#: Stamps of streamed targets: second STAMP_BASE_S + i // 1e9, nanosecond i % 1e9 for the
#: i-th target; any other stamp (a warm-up target, say) is not counted as an answer.
STAMP_BASE_S = 100


def _prefixes():
    return [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]


def find_executable(name='ik_node'):
    """
    Find an installed executable of this package through AMENT_PREFIX_PATH.

    :return: str, the path. Raises SystemExit with a hint when it is not installed.
    """
    for prefix in _prefixes():
        exe = os.path.join(prefix, 'lib', PACKAGE, name)
        if os.access(exe, os.X_OK):
            return exe
    raise SystemExit('%s is not installed: run ./run.sh setup (it builds the workspace)'
                     % name)


def default_config(name='ma1400.yaml'):
    """
    Find a parameter file of this package.

    The source tree's ``config/`` next to this package comes first (a checkout being worked
    on), then the installed ``share/ma1400_ik/config`` of every AMENT_PREFIX_PATH entry.

    :return: str, the path, or None when neither has it.
    """
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(here, '..', 'config', name)]
    candidates += [os.path.join(p, 'share', PACKAGE, 'config', name) for p in _prefixes()]
    for path in candidates:
        if os.path.exists(path):
            return os.path.normpath(path)
    return None


def pose_msg(T, frame_id='base_link'):
    """
    Make the ``geometry_msgs/PoseStamped`` of a pose.

    :param T: array-like, shape (4, 4), the tool pose in ``frame_id`` (metres).
    :param frame_id: str, the frame the pose is given in.
    :return: PoseStamped with a zero stamp.
    """
    from geometry_msgs.msg import PoseStamped
    T = np.asarray(T, dtype=float)
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(v) for v in T[:3, 3])
    o.x, o.y, o.z, o.w = (float(v) for v in matrix_to_quat_xyzw(T[:3, :3]))
    return msg


def matrix_of_pose(msg):
    """
    Return the pose (4, 4), metres, of a ``Pose`` or ``PoseStamped``, read as the node does.

    The node's own conversion (:func:`ma1400_ik.conversions.transform_from_pose_msg`) is used,
    so a client computes the target the node solves. Raises ValueError, with the node's
    reason, for a pose the node refuses (NaN, a quaternion that is not unit length).
    """
    from .conversions import transform_from_pose_msg
    T, reason = transform_from_pose_msg(getattr(msg, 'pose', msg))
    if T is None:
        raise ValueError(reason)
    return T


def wait_for_round_trip(spin_once, pub, sub, msg, answered, timeout=10.0):
    """
    Publish ``msg`` every 50 ms until ``answered()`` holds; return whether it did in time.

    Each end of a topic matches the other on its own schedule: the client can see the
    node's publisher before that publisher has matched the client's subscription, and a
    solution published in between is lost (reliable, but volatile). Matched counts on the
    client side are therefore not enough; one target answered end to end is. ``msg`` should
    be the stream's first target (the node is seeded by it); its stamp is set to 1 s.

    :param spin_once: callable(timeout_s) spinning the client once.
    """
    deadline = time.monotonic() + timeout
    while (pub.get_subscription_count() == 0 or sub.get_publisher_count() == 0) \
            and time.monotonic() < deadline:
        spin_once(0.05)
    stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 0
    try:
        while not answered() and time.monotonic() < deadline:
            pub.publish(msg)
            end = time.monotonic() + 0.05
            while not answered() and time.monotonic() < end:
                spin_once(0.01)
    finally:
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    return answered()


class Streamer:
    """
    Publish targets at a fixed rate on the node's topic and collect its answers by stamp.

    The i-th target published is ``messages[i % len(messages)]``, stamped with i (see
    STAMP_BASE_S); the node copies the stamp into its JointState. ``sent[i]`` holds the
    publish time (``time.perf_counter``, s) and ``got[i]`` (receive time, positions) for
    each target answered. Positions are kept as received (rad, in the node's joint order).
    """

    def __init__(self, node, spin_once, messages, depth=50):
        """
        Create the publisher and subscription on ``node``.

        :param node: rclpy Node, the client.
        :param spin_once: callable(timeout_s) spinning whatever executes ``node``.
        :param messages: list of PoseStamped, the targets in order.
        :param depth: int, the reliable QoS depth of both ends.
        """
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self.spin_once = spin_once
        self.messages = list(messages)
        self.sent, self.got = {}, {}
        self.answers = 0                # every JointState received, warm-up ones included
        self.index = 0
        self._sub = node.create_subscription(JointState, SOLUTION_TOPIC, self._on_solution,
                                             qos)
        self.pub = node.create_publisher(PoseStamped, TARGET_TOPIC, qos)

    def _on_solution(self, msg):
        t = time.perf_counter()
        self.answers += 1
        i = (msg.header.stamp.sec - STAMP_BASE_S) * 1000000000 + msg.header.stamp.nanosec
        if i in self.sent:
            self.got[i] = (t, msg.position)

    def connect(self, timeout=10.0):
        """Wait for one target answered end to end (see :func:`wait_for_round_trip`)."""
        return wait_for_round_trip(self.spin_once, self.pub, self._sub, self.messages[0],
                                   lambda: self.answers > 0, timeout)

    def publish_next(self):
        """Stamp and publish the next target; return its index i."""
        i = self.index
        msg = self.messages[i % len(self.messages)]
        sec, nanosec = divmod(i, 1000000000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = STAMP_BASE_S + sec, nanosec
        self.sent[i] = time.perf_counter()
        self.pub.publish(msg)
        self.index += 1
        return i

    def run(self, rate, count, every=None, drain=2.0, max_seconds=None):
        """
        Publish ``count`` targets at ``rate`` Hz, then wait up to ``drain`` s for the answers.

        A stream that falls behind catches up (targets go out back to back) unless
        ``max_seconds`` ends it first.

        :param every: None or (period_s, callback): the callback runs between targets, at
            most once per period, while the stream is on time.
        :param max_seconds: None or float: stop publishing after this long (s).
        :return: range of the indices published.
        """
        period = 1.0 / rate
        first = self.index
        t_next = t_other = time.perf_counter()
        end = math.inf if max_seconds is None else t_next + max_seconds
        while self.index < first + count:
            now = time.perf_counter()
            if now >= t_next:
                if now >= end:
                    break
                self.publish_next()
                t_next += period
            elif every is not None and now >= t_other:
                every[1]()
                t_other += every[0]
            else:
                wait = t_next - now
                self.spin_once(wait if every is None else min(wait, 0.001))
        self.drain(range(first, self.index), drain)
        return range(first, self.index)

    def drain(self, indices, timeout=2.0):
        """Spin until every target of ``indices`` is answered or ``timeout`` s pass."""
        end = time.monotonic() + timeout
        missing = [i for i in indices if i not in self.got]
        while missing and time.monotonic() < end:
            self.spin_once(0.05)
            missing = [i for i in missing if i not in self.got]

    def answered(self, indices):
        """Return the indices of ``indices`` that were answered, in order."""
        return [i for i in indices if i in self.got]

    def round_trips_ms(self, indices):
        """Publish -> answer times (ms) of the answered targets of ``indices``, ndarray."""
        return np.array([(self.got[i][0] - self.sent[i]) * 1e3
                         for i in self.answered(indices)])

    def positions(self, indices):
        """Joint values (k, 6), rad, of the answered targets of ``indices``."""
        return np.array([np.asarray(self.got[i][1]) for i in self.answered(indices)],
                        dtype=float).reshape(-1, 6)
