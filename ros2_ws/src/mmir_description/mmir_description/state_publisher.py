"""What robot_state_publisher publishes, from a URDF and joint states, for any rclpy node.

``StatePublisher(node, urdf_text)`` publishes at once, as robot_state_publisher does:

- ``robot_description`` (std_msgs/String, reliable, transient local, depth 1): the URDF;
- ``/tf_static`` (tf2_msgs/TFMessage, transient local, depth 1): every fixed joint;

and ``publish_joint_state(msg)`` / ``publish_positions(stamp, positions)`` publish the moving
joints' transforms on ``/tf`` (reliable, depth 100), stamped with the joint state's stamp.
The transforms come from ``mmir_description.frames`` (no ROS there). The simulator and the
driver publish their frames with it (``mmir_robot.topics``), and may share its ``tf``
publisher for odom -> base_link; ``ros2 run mmir_viz state_publisher`` is a node around it
that stands in for robot_state_publisher. Every publisher takes QoS overrides from
parameters (``mmir_common.qos``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from mmir_common.qos import OVERRIDABLE

from .frames import JointTree, Transform

LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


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
        self._description = node.create_publisher(
            String, 'robot_description', LATCHED, qos_overriding_options=OVERRIDABLE
        )
        self._static = node.create_publisher(
            TFMessage, '/tf_static', LATCHED, qos_overriding_options=OVERRIDABLE
        )
        self.tf = node.create_publisher(
            TFMessage, '/tf', TF_QOS, qos_overriding_options=OVERRIDABLE
        )
        self._description.publish(String(data=urdf_text))
        now = node.get_clock().now().to_msg()
        self._static.publish(
            TFMessage(
                transforms=[transform_message(t, now) for t in self.tree.static_transforms()]
            )
        )

    def publish_positions(self, stamp: Time, positions: Mapping[str, float]) -> None:
        """Publish the moving joints among ``positions`` (rad, m) on /tf; NaN ones skipped."""
        finite = {name: value for name, value in positions.items() if math.isfinite(value)}
        transforms = self.tree.moving_transforms(finite)
        if transforms:
            self.tf.publish(
                TFMessage(transforms=[transform_message(t, stamp) for t in transforms])
            )

    def publish_joint_state(self, msg: JointState) -> None:
        """Publish /tf for one sensor_msgs/JointState (its stamp, its positions)."""
        self.publish_positions(msg.header.stamp, dict(zip(msg.name, msg.position, strict=False)))
