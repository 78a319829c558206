"""QoS of the stack's topics: per-topic overrides from parameters, sensor-data profiles.

Every fixed topic of the stack is created with ``qos_overriding_options=OVERRIDABLE``, so a
user changes its history, depth or reliability from parameters, as in any ROS 2 node, e.g.
``--ros-args -p qos_overrides./imu/data_raw.publisher.reliability:=best_effort`` (the topic's
full name; ``subscription`` for a subscription). rclpy declares these parameters read-only.

:func:`sensor_data_qos` is what a consumer of sensor streams subscribes with (as
``rclpy.qos.qos_profile_sensor_data``, with the depth given): best effort, so it receives
from best-effort and reliable publishers alike. :func:`subscription_qos` matches the
publishers a tool finds on a topic.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions

OVERRIDABLE = QoSOverridingOptions.with_default_policies()


def sensor_data_qos(depth: int) -> QoSProfile:
    """Best effort, volatile, keep-last ``depth``: matches every publisher of a stream."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def subscription_qos(publisher_profiles: list[QoSProfile], depth: int) -> QoSProfile:
    """A subscription QoS compatible with every publisher that loses as little as possible.

    Reliable only if all publishers are reliable (a reliable reader does not match a
    best-effort writer); transient-local only if all publishers are (to receive latched
    messages); keep-last ``depth`` either way. For tools that subscribe to whatever topics
    they find (the recorder, the Foxglove bridge).
    """
    reliable = bool(publisher_profiles) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in publisher_profiles
    )
    latched = bool(publisher_profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publisher_profiles
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )
