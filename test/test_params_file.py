"""The shipped parameter files reach the node wherever it runs: any name, any namespace."""

import os

from ma1400_ik.node import IKNode
import pytest
import rclpy

CONFIG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'config')


@pytest.mark.parametrize('namespace', ['', 'arm', 'cell_2/arm'])
@pytest.mark.parametrize('config', ['ma1400.yaml', 'wu2015.yaml'])
def test_a_shipped_file_applies_in_a_namespace(tmp_path, namespace, config):
    # A copy with a value that differs from the built-in default, so the file must be read.
    text = open(os.path.join(CONFIG_DIR, config), encoding='utf-8').read()
    assert 'qos_depth: 50 ' in text
    path = tmp_path / config
    path.write_text(text.replace('qos_depth: 50 ', 'qos_depth: 7 '), encoding='utf-8')
    context = rclpy.context.Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', str(path)])
    try:
        node = IKNode(context=context, namespace=namespace)
        try:
            assert node.get_parameter('qos_depth').value == 7
            expected = 0.614 if config == 'ma1400.yaml' else 0.760
            assert node.get_parameter('dh.a').value[1] == pytest.approx(expected)
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
