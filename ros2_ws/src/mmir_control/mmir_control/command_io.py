"""What the commanding nodes (gait_adapter, navigator) share: the operator's input, the output.

The operator (key_teleop, run with ``--ros-args -r gait_command:=teleop/gait_command``) talks
to the controller on ``teleop/gait_command``; the controller commands the robot on
``gait_command``. Two nodes commanding the robot at once make it stutter (the backend takes
whichever message came last), so :class:`CommandOutput` looks at the publishers of its topic
once a second and, while another node publishes there too (key_teleop not remapped, say),
yields: it publishes nothing and says why, once. The operator then drives alone, as they
would without the controller.
"""

from __future__ import annotations

from rclpy.node import Node

from mmir_msgs.msg import GaitCommand

from .navigation import Command

OPERATOR_TOPIC = 'teleop/gait_command'
OUTPUT_TOPIC = 'gait_command'


def stamp_s(msg) -> float:
    """A message's header stamp in seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def stamp_parts(t_s: float) -> tuple[int, int]:
    """(sec, nanosec) of a header stamp from seconds."""
    nanoseconds = round(t_s * 1e9)
    return nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000


def command_from_msg(msg: GaitCommand) -> Command:
    """The library's command from a GaitCommand message."""
    return Command(bool(msg.enable), float(msg.crank_hz), float(msg.theta_rad))


class CommandOutput:
    """Publishes gait commands on gait_command unless another node publishes there too."""

    def __init__(self, node: Node, depth: int):
        self.node = node
        self.publisher = node.create_publisher(GaitCommand, OUTPUT_TOPIC, depth)
        self.yielding = False
        self.others: list[str] = []
        node.create_timer(1.0, self._check)

    def _check(self) -> None:
        infos = self.node.get_publishers_info_by_topic(self.publisher.topic_name)
        me = (self.node.get_name(), self.node.get_namespace())
        others = sorted(
            {
                f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                for i in infos
                if (i.node_name, i.node_namespace) != me
            }
        )
        yielding = bool(others)
        if yielding and not self.yielding:
            self.node.get_logger().error(
                f'another node publishes {self.publisher.topic_name} ({", ".join(others)}): '
                'yielding to it; run key_teleop with -r gait_command:=teleop/gait_command so '
                'that the controller can take its commands'
            )
        elif self.yielding and not yielding:
            self.node.get_logger().info(f'{self.publisher.topic_name} is ours again')
        self.yielding, self.others = yielding, others

    def publish(self, command: Command) -> None:
        """Send the command now (nothing while yielding)."""
        if self.yielding:
            return
        msg = GaitCommand(
            crank_hz=float(command.crank_hz) if command.enable else 0.0,
            theta_rad=float(command.theta_rad),
            enable=bool(command.enable),
        )
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(msg)
