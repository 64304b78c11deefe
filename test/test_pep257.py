"""The docstring contract: ament's pep257 settings."""

import os

from ament_pep257.main import main
import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
#: The package, the developer tools and the tests.
CHECKED = ('ma1400_ik', 'tools', 'test', 'setup.py')


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[os.path.join(ROOT, p) for p in CHECKED])
    assert rc == 0, 'Found code style errors / warnings'
