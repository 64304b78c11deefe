"""The ``ma1400-ik`` command line, run as a user would (a subprocess), and its figures."""

import json
import math
import subprocess
import sys

from ma1400_ik.kinematics import RobotModel
import numpy as np
import pytest

MODEL = RobotModel.ma1400()
Q0 = [0.2, 0.4, -0.1, 0.3, 0.9, -0.5]


def run(*args):
    out = subprocess.run([sys.executable, '-m', 'ma1400_ik.cli', *args], capture_output=True,
                         text=True, timeout=120)
    return out.returncode, out.stdout, out.stderr


def test_fk_then_solve_round_trip():
    code, out, err = run('fk', *map(str, Q0), '--json')
    assert code == 0, err
    pose = json.loads(out)
    np.testing.assert_allclose(pose['xyz'], MODEL.fk(np.array(Q0))[:3, 3], atol=1e-12)
    code, out, err = run('solve', *map(repr, pose['xyz'] + pose['quat_xyzw']), '--seed',
                         *map(str, Q0), '--json')
    assert code == 0, err
    result = json.loads(out)
    assert result['success'] and result['status'] == 'success' and result['unit'] == 'rad'
    np.testing.assert_allclose(result['solutions'][0]['q'], Q0, atol=1e-8)


def test_fk_in_degrees_and_text_output():
    code, out, err = run('fk', *(str(math.degrees(v)) for v in Q0), '--deg')
    assert code == 0 and 'xyz (m)' in out and 'quat (xyzw)' in out and 'rpy (deg)' in out


def test_solve_all_json_shape_and_branch_labels():
    T = MODEL.fk(np.array(Q0))
    code, out, err = run('solve', *map(repr, T[:3, 3].tolist()), '--rpy-deg',
                         *map(repr, np.degrees(_rpy(T)).tolist()), '--all', '--json')
    assert code == 0, err
    result = json.loads(out)
    assert len(result['solutions']) >= 2
    for s in result['solutions']:
        assert set(s) == {'q', 'branch', 'position_error', 'orientation_error'}
        assert len(s['q']) == 6 and s['position_error'] <= 1e-10
        assert s['branch']['shoulder'] in ('front', 'back')
    code, out, err = run('solve', *map(repr, T[:3, 3].tolist()), '--rpy-deg',
                         *map(repr, np.degrees(_rpy(T)).tolist()), '--all')
    assert code == 0 and 'shoulder/elbow/wrist' in out


def _rpy(T):
    from ma1400_ik.kinematics.transforms import matrix_to_rpy
    return np.array(matrix_to_rpy(T[:3, :3]))


def test_paper_method_from_the_command_line():
    T = MODEL.fk(np.array(Q0))
    from ma1400_ik.kinematics.transforms import matrix_to_quat_xyzw
    args = list(map(repr, T[:3, 3].tolist() + matrix_to_quat_xyzw(T[:3, :3]).tolist()))
    code, out, err = run('solve', *args, '--seed', *map(str, Q0), '--method', 'paper',
                         '--json')
    assert code == 0 and json.loads(out)['success']


def test_unreachable_exits_1():
    code, out, err = run('solve', '5', '0', '0', '0', '0', '0', '1')
    assert code == 1 and 'unreachable' in out


@pytest.mark.parametrize('args, words', [
    (('fk', '1', '2', '3'), 'needs 6 numbers'),
    (('fk', '1', '2', '3', '4', '5', 'nan'), 'not finite'),
    (('fk', '1', '2', '3', '4', '5', 'x'), 'not a number'),
    (('solve', '1', '0', '1', '0', '0', '0', '2'), 'unit length'),
    (('solve', '1', '0', '1'), 'needs 7 numbers'),
    (('solve', '1', '0', '1', '0', '0', '0', '1', '--seed', '0', '0'), 'expected 6'),
    (('rotate',), 'invalid choice'),
    (('plot-error',), 'needs --case'),
    (('--config', 'no_such_file.yaml', 'fk', '0', '0', '0', '0', '0', '0'), 'cannot read'),
])
def test_bad_input_exits_2_with_one_line(args, words):
    code, out, err = run(*args)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and words in lines[0], err


def test_a_config_that_is_not_valid_exits_2(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('ma1400_ik:\n  ros__parameters:\n    dh:\n      d: [1.0]\n')
    code, out, err = run('--config', str(bad), 'fk', '0', '0', '0', '0', '0', '0')
    assert code == 2 and 'dh.d' in err


def test_figure_commands_write_non_empty_pngs(tmp_path):
    code, out, err = run('plot-error', '--case', '5', '--out', str(tmp_path))
    assert code == 0, err
    png = tmp_path / 'error_case05.png'
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b'\x89PNG'
    code, out, err = run('sweep', '--joint', 'theta6', '--case', '2', '--out', str(tmp_path))
    assert code == 0, err
    png = tmp_path / 'sweep_theta6_case2_a5zero.png'
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b'\x89PNG'
