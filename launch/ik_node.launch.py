"""
Start the ma1400_ik IK node with a parameter file.

``ros2 launch ma1400_ik ik_node.launch.py`` uses the installed ``config/ma1400.yaml``;
``params_file:=/path/to/robot.yaml`` picks another one, ``namespace:=arm`` puts the node's
topics and service under ``/arm/ma1400_ik/``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory('ma1400_ik'), 'config',
                                  'ma1400.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='parameter file of the node (ma1400_ik: '
                                          'ros__parameters: ...)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node'),
        Node(package='ma1400_ik', executable='ik_node', name='ma1400_ik',
             namespace=LaunchConfiguration('namespace'),
             parameters=[LaunchConfiguration('params_file')], output='screen',
             emulate_tty=True),
    ])
