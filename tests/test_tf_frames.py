"""Frames in the default environment: /tf, /tf_static and robot_description with the simulator.

sim_node publishes odom -> base_link on /tf (tf2_msgs is built in the workspace where the
wheels lack it); mmir_viz's state_publisher publishes what robot_state_publisher
would from joint_states and the URDF. Composing both gives odom -> camera_optical_frame.
"""

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from scipy.spatial.transform import Rotation
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from mmir_description.frames import JointTree
from mmir_description.params import load_robot
from mmir_description.urdf import robot_urdf
from mmir_testing import spin_until

# RIHS01 of tf2_msgs/msg/TFMessage as ROS 2 Jazzy defines it (ros2/geometry2, branch jazzy,
# tf2_msgs/msg/TFMessage.msg; rosbags' Jazzy type store gives the same).
JAZZY_TFMESSAGE_HASH = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'
LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def matrix(transform) -> np.ndarray:
    """4x4 of a geometry_msgs/Transform or Pose."""
    position = getattr(transform, 'translation', None) or transform.position
    q = getattr(transform, 'rotation', None) or transform.orientation
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    out[:3, 3] = [position.x, position.y, position.z]
    return out


def test_tfmessage_has_the_jazzy_type_hash():
    from rosbags.typesys import Stores, get_typestore

    assert get_typestore(Stores.ROS2_JAZZY).hash_rihs01('tf2_msgs/msg/TFMessage') == \
        JAZZY_TFMESSAGE_HASH


def test_odom_to_camera_optical_frame_from_tf_and_tf_static(ros_run, ros_node):
    sim = ros_run('mmir_sim', 'sim_node', params={'initial_x_m': 0.3, 'initial_yaw_rad': 0.7})
    states = ros_run('mmir_viz', 'state_publisher')
    sim.wait_for_output('ready', timeout=60)
    states.wait_for_output('ready', timeout=30)
    static, dynamic, descriptions, odoms = {}, {}, [], {}

    def on_tf(store, msg):
        for t in msg.transforms:
            stamp = t.header.stamp.sec * 10**9 + t.header.stamp.nanosec
            store.setdefault((t.header.frame_id, t.child_frame_id), {})[stamp] = t

    ros_node.create_subscription(TFMessage, '/tf_static', lambda m: on_tf(static, m), LATCHED)
    ros_node.create_subscription(TFMessage, '/tf', lambda m: on_tf(dynamic, m), 100)
    ros_node.create_subscription(String, 'robot_description', descriptions.append, LATCHED)
    ros_node.create_subscription(
        Odometry, 'odom',
        lambda m: odoms.__setitem__(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m), 50)
    wanted = [('odom', 'base_link'), ('base_link', 'slider_link'),
              ('slider_link', 'motor_module_link'), ('motor_module_link', 'crank_link')]
    assert spin_until(ros_node, lambda: len(static) == 3 and descriptions and all(
        len(dynamic.get(key, ())) >= 5 for key in wanted), timeout=30.0), (
        sorted(static), sorted(dynamic), sim.tail(), states.tail())

    urdf = robot_urdf(load_robot('mmir_v2'))
    assert descriptions[0].data == urdf
    for info in ros_node.get_publishers_info_by_topic('/tf') + \
            ros_node.get_publishers_info_by_topic('/tf_static'):
        assert str(info.topic_type_hash) == JAZZY_TFMESSAGE_HASH

    # odom -> camera_optical_frame, composed from the messages as a TF listener would ...
    stamp = sorted(set(dynamic['odom', 'base_link']) & set(odoms))[-1]
    odom_base = matrix(dynamic['odom', 'base_link'][stamp].transform)
    base_camera = matrix(next(iter(static['base_link', 'camera_link'].values())).transform)
    camera_optical = matrix(
        next(iter(static['camera_link', 'camera_optical_frame'].values())).transform)
    composed = odom_base @ base_camera @ camera_optical
    # ... equals the odometry pose times the URDF's base_link -> camera_optical_frame
    expected = matrix(odoms[stamp].pose.pose) @ JointTree.from_urdf(urdf).pose(
        'camera_optical_frame')
    np.testing.assert_allclose(composed, expected, atol=1e-9)
    assert composed[0, 3] == pytest.approx(0.3 + 0.05 * np.cos(0.7), abs=0.01)
    # the optical axis (z) looks along the robot's heading (odometry: the gyro's, drifting)
    np.testing.assert_allclose(composed[:3, 2], [np.cos(0.7), np.sin(0.7), 0.0], atol=0.01)
    assert sim.stop() == 0 and states.stop() == 0
