"""docs/reproduction.md cannot drift from the code: its claims table is recomputed here."""

import os

from ma1400_ik.kinematics import RobotModel
from ma1400_ik.paper_reproduction.reproduce import claims, report_table
import pytest

DOC = os.path.join(os.path.dirname(__file__), '..', 'docs', 'reproduction.md')


@pytest.mark.slow                       # the sweeps behind the table: seconds
def test_claims_table_matches_the_code():
    text = open(DOC, encoding='utf-8').read()
    begin = text.index('<!-- BEGIN CLAIMS')
    begin = text.index('\n', begin) + 1
    end = text.index('<!-- END CLAIMS -->')
    assert text[begin:end].strip() == report_table(claims(RobotModel.wu2015())).strip()


def test_every_figure_the_report_shows_exists():
    text = open(DOC, encoding='utf-8').read()
    names = [part.split(')')[0] for part in text.split('](figures/')[1:]]
    assert names
    for name in names:
        path = os.path.join(os.path.dirname(DOC), 'figures', name)
        assert os.path.getsize(path) > 10000, name
