"""The style contract: ament's flake8 settings (99 columns, single quotes, import order)."""

import os

from ament_flake8.main import main_with_errors
import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
#: The package, the developer tools and the tests.
CHECKED = ('ma1400_ik', 'tools', 'test', 'setup.py')


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=[os.path.join(ROOT, p) for p in CHECKED])
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)
