"""What robot_state_publisher publishes, from a URDF and joint states, for any rclpy node.

``StatePublisher(node, urdf_text)`` publishes at once, as robot_state_publisher does:

- ``robot_description`` (std_msgs/String, reliable, transient local, depth 1): the URDF;
- ``/tf_static`` (tf2_msgs/TFMessage, transient local, depth 1): every fixed joint;

and ``publish_joint_state(msg)`` / ``publish_positions(stamp, positions)`` publish the moving
joints' transforms on ``/tf`` (reliable, depth 100), stamped with the joint state's stamp.
The transforms come from ``mmir_description.frames`` (no ROS there).

``ros2 run mmir_description state_publisher [--ros-args -p robot:=mmir_v2]`` is the same as a
node: it subscribes ``joint_states`` (best effort, so it matches reliable and best-effort
publishers) and stands in for robot_state_publisher where that is not installed.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from mmir_common.node_runner import declare_parameters, run_node
from mmir_common.parameter_spec import ParameterSpec

from .frames import JointTree, Transform, UrdfError
from .params import ParameterError, load_robot
from .urdf import robot_urdf

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)

PARAMETERS = (
    ParameterSpec('robot', 'mmir_v2', '', 'robot name in mmir_description (or a YAML path) '
                  'whose generated URDF is published'),
    ParameterSpec('robot_description', '', '', 'URDF text to publish instead of the robot\'s '
                  'generated one (as robot_state_publisher\'s parameter)'),
)


def transform_message(transform: Transform, stamp: Time) -> TransformStamped:
    """geometry_msgs/TransformStamped of a frames.Transform."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = transform.parent
    msg.child_frame_id = transform.child
    t, q = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = transform.translation
    q.x, q.y, q.z, q.w = transform.rotation
    return msg


class StatePublisher:
    """robot_description, /tf_static and /tf of one URDF, published through ``node``."""

    def __init__(self, node: Node, urdf_text: str):
        self.node = node
        self.tree = JointTree.from_urdf(urdf_text)
        self._description = node.create_publisher(String, 'robot_description', LATCHED)
        self._static = node.create_publisher(TFMessage, '/tf_static', LATCHED)
        self._tf = node.create_publisher(TFMessage, '/tf', TF_QOS)
        self._description.publish(String(data=urdf_text))
        now = node.get_clock().now().to_msg()
        self._static.publish(TFMessage(transforms=[
            transform_message(t, now) for t in self.tree.static_transforms()]))

    def publish_positions(self, stamp: Time, positions: Mapping[str, float]) -> None:
        """Publish the moving joints among ``positions`` (rad, m) on /tf; NaN ones skipped."""
        finite = {name: value for name, value in positions.items() if math.isfinite(value)}
        transforms = self.tree.moving_transforms(finite)
        if transforms:
            self._tf.publish(TFMessage(transforms=[
                transform_message(t, stamp) for t in transforms]))

    def publish_joint_state(self, msg: JointState) -> None:
        """Publish /tf for one sensor_msgs/JointState (its stamp, its positions)."""
        self.publish_positions(msg.header.stamp, dict(zip(msg.name, msg.position, strict=False)))


class StatePublisherNode(Node):
    """robot_state_publisher's topics for the MMIR URDF, from ``joint_states``."""

    def __init__(self):
        super().__init__('state_publisher')
        values = declare_parameters(self, PARAMETERS)
        text = values['robot_description'] or robot_urdf(load_robot(values['robot']))
        self.publisher = StatePublisher(self, text)
        self.create_subscription(JointState, 'joint_states', self.publisher.publish_joint_state,
                                 qos_profile_sensor_data)
        frames = ', '.join(self.publisher.tree.frames())
        self.get_logger().info(f'ready: frames {frames}')


def main(args=None):
    """Run the node; a bad robot name or URDF is one line and exit 2."""
    return run_node('state_publisher', StatePublisherNode, args,
                    bad_parameter_errors=(ParameterError, UrdfError))


if __name__ == '__main__':
    sys.exit(main())
