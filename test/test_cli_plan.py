"""The ``plan`` and ``reach`` commands, run as a user would (a subprocess)."""

import json
import math
import os

from conftest import FK_TOL
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.transforms import make_transform, matrix_to_quat_xyzw, pose_errors
from ma1400_ik.kinematics.transforms import rpy_to_matrix
import numpy as np
import pytest
from test_cli import run

MODEL = RobotModel.from_yaml(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..',
                                          'config', 'ma1400.yaml'))


def write_seam(tmp_path, Ts, stamps=True, name='seam.csv'):
    """Write poses as the CSV ``plan`` reads (x y z qx qy qz qw [t]) and return its path."""
    path = tmp_path / name
    rows = ['# x y z qx qy qz qw t']
    for i, T in enumerate(Ts):
        values = list(T[:3, 3]) + list(matrix_to_quat_xyzw(T[:3, :3]))
        values += [0.01 * i] if stamps else []
        rows.append(', '.join(repr(float(v)) for v in values))
    path.write_text('\n'.join(rows) + '\n')
    return str(path)


def torch_turn(n=121, degrees=300.0):
    """Make the seam of a torch turning about its axis from 10 deg below the T limit."""
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, MODEL.qlim[5, 1] - math.radians(10.0)])
    Q = np.repeat(q0[None], n, axis=0)
    Q[:, 5] += np.radians(np.linspace(0.0, degrees, n))
    return q0, MODEL.fk(Q)


def test_plan_json_covers_the_seam_and_draws_it(tmp_path):
    q0, Ts = torch_turn()
    png = tmp_path / 'plan.png'
    code, out, err = run('plan', write_seam(tmp_path, Ts), '--max-step', '0.1', '--json',
                         '--plot', str(png))
    assert code == 0, err
    result = json.loads(out)
    assert result['status'] == 'success' and result['solved_fraction'] == 1.0
    assert result['breaks'] == [] and result['continuous_prefix'] == len(Ts)
    assert result['seam_seconds'] == pytest.approx(0.01 * (len(Ts) - 1))
    Q = np.array(result['q'])
    pe, oe = pose_errors(MODEL.fk(Q), Ts)
    assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
    assert result['largest_joint_step'] == pytest.approx(np.max(np.abs(np.diff(Q, axis=0))))
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b'\x89PNG'


def test_plan_from_a_seed_at_the_limit_reports_the_break_and_exits_1(tmp_path):
    q0, Ts = torch_turn()
    code, out, err = run('plan', write_seam(tmp_path, Ts, stamps=False), '--max-step', '0.1',
                         '--seed', *map(repr, q0.tolist()))
    assert code == 1, err
    assert out.startswith('no_continuous') and 'breaks: 1 at' in out and 's long' not in out


@pytest.mark.parametrize('text, words', [
    ('1 2 3\n', 'expected x y z'),
    ('1 0 1 0 0 0 1\n1 0 1 0 0 0 1 0.1\n', 'line 2'),
    ('1 0 1 0 0 0 2\n', 'unit length'),
    ('1 0 nan 0 0 0 1\n', 'not finite'),
    ('# nothing\n', 'no poses'),
])
def test_bad_seam_files_exit_2_with_one_line(tmp_path, text, words):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    code, out, err = run('plan', str(path))
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and words in lines[0], err


def test_plan_of_a_missing_file_exits_2(tmp_path):
    code, out, err = run('plan', str(tmp_path / 'absent.csv'))
    assert code == 2 and 'absent.csv' in err


def test_reach_counts_are_those_of_ik_all_and_the_map_is_drawn(tmp_path):
    png = tmp_path / 'reach.png'
    code, out, err = run('reach', '--plane', 'xz', '--step', '0.4', '--rpy-deg', '180', '0',
                         '0', '--plot', str(png), '--json')
    assert code == 0, err
    result = json.loads(out.splitlines()[-1])
    u, v, counts = np.array(result['u']), np.array(result['v']), np.array(result['counts'])
    assert counts.shape == (v.size, u.size) and counts.max() >= 1
    R = rpy_to_matrix(math.pi, 0.0, 0.0)
    rng = np.random.default_rng(3)
    for iv, iu in zip(rng.integers(0, v.size, 15), rng.integers(0, u.size, 15)):
        T = make_transform([u[iu], 0.0, v[iv]], R)
        assert counts[iv, iu] == MODEL.ik_all(T).shape[0]
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b'\x89PNG'


def test_reach_refuses_a_silly_step(tmp_path):
    code, out, err = run('reach', '--step', '0', '--plot', str(tmp_path / 'r.png'))
    assert code == 2 and '--step' in err
