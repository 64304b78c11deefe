"""The README names what the code has: every error code, parameter, status and command."""

import os
import re

from ma1400_ik.cli import build_parser
from ma1400_ik.kinematics import STATUSES
from ma1400_ik.kinematics.parameters import PARAMETERS
from ma1400_ik_interfaces.srv import PlanPath, SolveIK
import pytest

README = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'README.md'),
              encoding='utf-8').read()


def constants(srv):
    """Return the (name, value) pairs of a service response's int8 constants."""
    return [(name, getattr(srv.Response, name)) for name in dir(srv.Response)
            if re.fullmatch(r'[A-Z_]+', name) and isinstance(getattr(srv.Response, name), int)]


@pytest.mark.parametrize('srv', [SolveIK, PlanPath], ids=['SolveIK', 'PlanPath'])
def test_every_error_code_is_in_the_readme_with_its_value(srv):
    missing = [(n, v) for n, v in constants(srv)
               if not re.search(r'`%s`\s*(\|\s*)?%d\b' % (n, v), README)]
    assert missing == []


def test_every_parameter_and_status_is_in_the_readme():
    # The two limits share one row: `joint_limits.lower/upper`.
    written = set(re.findall(r'`([a-z_.]+)`', README)) | {'joint_limits.lower',
                                                          'joint_limits.upper'}
    assert '`joint_limits.lower/upper`' in README
    assert [p for p in PARAMETERS if p not in written] == []
    assert [s for s in STATUSES if '`%s`' % s not in README] == []


def test_every_command_line_command_is_in_the_readme():
    sub = next(a for a in build_parser()._actions if a.dest == 'command')
    assert [c for c in sub.choices if 'ma1400-ik %s' % c not in README] == []


def test_no_placeholder_is_left():
    assert 'PLACEHOLDER' not in README and 'TODO' not in README
