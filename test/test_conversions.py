"""The message conversions' reasons quote user strings shortened (frame ids, joint names)."""

from ma1400_ik.conversions import q_from_joint_state, quote, quote_all, QUOTE_LIMIT
from ma1400_ik.conversions import QUATERNION_NORM_TOLERANCE
from ma1400_ik.kinematics import parameters
from sensor_msgs.msg import JointState

NAMES = ['joint_%d' % k for k in range(1, 7)]


def test_short_strings_are_quoted_whole():
    assert quote('base_link') == '"base_link"'
    assert quote('') == '""'


def test_long_strings_are_cut_at_the_limit_and_say_their_length():
    text = 'a' * (QUOTE_LIMIT - 1) + 'bc'
    assert quote(text) == '"%s..." (%d characters)' % (text[:QUOTE_LIMIT], len(text))
    assert quote('x' * 100000, limit=8) == '"xxxxxxxx..." (100000 characters)'


def test_control_characters_cannot_break_a_log_line():
    q = quote('evil\nline\x1b[31m')
    assert '\n' not in q and '\x1b' not in q and '\\n' in q


def test_lists_are_cut_after_a_few_entries():
    text = quote_all(['n%d' % k for k in range(1000)], count=3)
    assert text == '"n0", "n1", "n2", ... (1000 in all)'


def test_joint_state_reasons_stay_short():
    huge = 'j' * 100000
    q, reason = q_from_joint_state(JointState(name=[huge] + NAMES[1:], position=[0.0] * 6),
                                   NAMES)
    assert q is None and len(reason) < 600 and huge not in reason
    dup = ['d%d' % k for k in range(3000)] * 2 + NAMES
    q, reason = q_from_joint_state(JointState(name=dup, position=[0.0] * len(dup)), NAMES)
    assert q is None and 'more than once' in reason and len(reason) < 600


def test_the_quaternion_tolerance_is_the_parameters_one():
    assert QUATERNION_NORM_TOLERANCE is parameters.QUATERNION_NORM_TOLERANCE
