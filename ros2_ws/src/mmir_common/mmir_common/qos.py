"""QoS of the stack's topics: per-topic overrides from parameters, sensor-data profiles.

Every fixed topic of the stack is created with ``qos_overriding_options=OVERRIDABLE``, so a
user changes its history, depth or reliability from parameters, as in any ROS 2 node, e.g.
``--ros-args -p qos_overrides./imu/data_raw.publisher.reliability:=best_effort`` (the topic's
full name; ``subscription`` for a subscription). rclpy declares these parameters read-only.

:func:`sensor_data_qos` is what a consumer of sensor streams subscribes with (as
``rclpy.qos.qos_profile_sensor_data``, with the depth given): best effort, so it receives
from best-effort and reliable publishers alike.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions

OVERRIDABLE = QoSOverridingOptions.with_default_policies()


def sensor_data_qos(depth: int) -> QoSProfile:
    """Best effort, volatile, keep-last ``depth``: matches every publisher of a stream."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
