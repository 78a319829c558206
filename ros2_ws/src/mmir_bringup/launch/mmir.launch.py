"""The MMIR stack on a full ROS 2 install: one backend, the heading estimator, the URDF frames.

    ros2 launch mmir_bringup mmir.launch.py backend:=sim|hardware [robot:=mmir_v2]
                                            [surface:=carpet] [use_sim_time:=false]

backend:=sim starts mmir_sim sim_node, backend:=hardware mmir_driver driver_node;
every other node and topic is the same. In the default environment (no ros2 launch)
``ros2 run mmir_bringup bringup backend:=sim`` does the same, without
robot_state_publisher.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import EqualsSubstitution, LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    """Arguments backend, robot, surface, use_sim_time; the backend, ahrs_node, URDF frames."""
    backend = LaunchConfiguration('backend')
    robot = LaunchConfiguration('robot')
    use_sim_time = ParameterValue(LaunchConfiguration('use_sim_time'), value_type=bool)
    description = os.path.join(get_package_share_directory('mmir_description'), 'launch',
                               'description.launch.py')
    return LaunchDescription([
        DeclareLaunchArgument('backend', default_value='sim', choices=['sim', 'hardware'],
                              description='sim: simulator node; hardware: robot driver'),
        DeclareLaunchArgument('robot', default_value='mmir_v2', description='robot name'),
        DeclareLaunchArgument('surface', default_value='carpet',
                              description='surface the simulator runs on'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='simulated time (/clock from the simulator)'),
        Node(package='mmir_sim', executable='sim_node', output='screen',
             parameters=[{'robot': robot, 'surface': LaunchConfiguration('surface'),
                          'use_sim_time': use_sim_time}],
             condition=IfCondition(EqualsSubstitution(backend, 'sim'))),
        Node(package='mmir_driver', executable='driver_node', output='screen',
             parameters=[{'robot': robot}],
             condition=IfCondition(EqualsSubstitution(backend, 'hardware'))),
        Node(package='mmir_ahrs', executable='ahrs_node', output='screen',
             parameters=[{'use_sim_time': use_sim_time}]),
        IncludeLaunchDescription(PythonLaunchDescriptionSource(description),
                                 launch_arguments={'robot': robot,
                                                   'use_sim_time':
                                                       LaunchConfiguration('use_sim_time')
                                                   }.items()),
    ])
