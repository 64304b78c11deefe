"""
``main``'s start-up: rcl reads the parameter file; a bad one stops start-up with one line, exit 2.

In-process with ``capfd``, which sees what rcl writes to file descriptor 2 as well.
"""

from ma1400_ik.node import init_quietly, main
import pytest
import rclpy


def run_main(capfd, *ros_args):
    code = main(['ik_node', '--ros-args', *ros_args])
    rclpy.try_shutdown()
    err = capfd.readouterr().err
    return code, [line for line in err.splitlines() if line.strip()]


def test_missing_parameter_file_is_one_line_and_exit_2(capfd, tmp_path):
    code, lines = run_main(capfd, '--params-file', str(tmp_path / 'absent.yaml'))
    assert code == 2
    assert len(lines) == 1 and 'absent.yaml' in lines[0], lines
    assert lines[0].startswith('ma1400_ik: ')


@pytest.mark.parametrize('text', ['ma1400_ik: [unclosed\n', 'ma1400_ik:\n  - 1\n  - 2\n'])
def test_malformed_parameter_file_is_one_line_and_exit_2(capfd, tmp_path, text):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    code, lines = run_main(capfd, '--params-file', str(path))
    assert code == 2
    assert len(lines) == 1 and 'bad.yaml' in lines[0], lines
    assert ', at /' not in lines[0]                   # no rcl source locations


def test_a_trailing_params_file_flag_is_one_line_and_exit_2(capfd):
    code, lines = run_main(capfd, '--params-file')
    assert code == 2 and len(lines) == 1 and 'params-file' in lines[0], lines


def test_a_good_init_returns_none_and_keeps_stderr(capfd):
    try:
        assert init_quietly(['ik_node']) is None
        assert rclpy.ok()
    finally:
        rclpy.try_shutdown()
    assert capfd.readouterr().err == ''
