"""robot_state_publisher with the MMIR URDF (full ROS 2 install; needs robot_state_publisher).

Arguments: robot (mmir_v2 | mmir_v1), use_sim_time (true | false).
It publishes the fixed frames (imu_link, camera_link) on /tf_static and the module
frames from joint_states (slider_joint, servo_joint, crank_joint) on /tf.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _state_publisher(context):
    robot = LaunchConfiguration('robot').perform(context)
    path = os.path.join(get_package_share_directory('mmir_description'), 'urdf', f'{robot}.urdf')
    with open(path, encoding='utf-8') as stream:
        description = stream.read()
    use_sim_time = LaunchConfiguration('use_sim_time').perform(context) == 'true'
    return [
        Node(
            package='robot_state_publisher',
            executable='robot_state_publisher',
            parameters=[{'robot_description': description, 'use_sim_time': use_sim_time}],
            output='screen',
        )
    ]


def generate_launch_description():
    """Arguments robot and use_sim_time, then robot_state_publisher."""
    return LaunchDescription(
        [
            DeclareLaunchArgument('robot', default_value='mmir_v2', description='robot name'),
            DeclareLaunchArgument(
                'use_sim_time',
                default_value='false',
                description='use /clock (true with the simulator on sim time)',
            ),
            OpaqueFunction(function=_state_publisher),
        ]
    )
