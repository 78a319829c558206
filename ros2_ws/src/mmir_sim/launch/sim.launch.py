"""The simulator node alone (full ROS 2 install), optionally with a parameter file.

    ros2 launch mmir_sim sim.launch.py [params_file:=FILE] [use_sim_time:=false]

params_file defaults to the installed config/sim.yaml (every parameter at its default).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    """Arguments params_file and use_sim_time; the sim_node."""
    default_params = os.path.join(get_package_share_directory('mmir_sim'), 'config', 'sim.yaml')
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                'params_file',
                default_value=default_params,
                description='YAML file of sim_node parameters',
            ),
            DeclareLaunchArgument(
                'use_sim_time',
                default_value='false',
                description='stamp with simulated time and publish /clock',
            ),
            Node(
                package='mmir_sim',
                executable='sim_node',
                output='screen',
                parameters=[
                    LaunchConfiguration('params_file'),
                    {
                        'use_sim_time': ParameterValue(
                            LaunchConfiguration('use_sim_time'), value_type=bool
                        )
                    },
                ],
            ),
        ]
    )
