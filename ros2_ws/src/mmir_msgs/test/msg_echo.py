#!/usr/bin/env python3
"""Test helper node: echoes each mmir_msgs type from ``<prefix>/in/<T>`` to ``<prefix>/out/<T>``.

Parameter ``prefix`` (string, default ``roundtrip``). Prints ``ready: node=<fqn> prefix=<prefix>``
once its publishers and subscriptions exist. Exits 0 on SIGINT.
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from mmir_msgs.msg import GaitCommand, GaitState, LinkStatus, ModulePoses

TYPES = (GaitCommand, GaitState, ModulePoses, LinkStatus)


class Echo(Node):
    """Republish each received message unchanged on the matching out/ topic."""

    def __init__(self):
        super().__init__('msg_echo')
        prefix = self.declare_parameter('prefix', 'roundtrip').value
        self._pubs = {}
        for msg_type in TYPES:
            name = msg_type.__name__
            pub = self.create_publisher(msg_type, f'{prefix}/out/{name}', 10)
            self.create_subscription(msg_type, f'{prefix}/in/{name}', pub.publish, 10)
            self._pubs[name] = pub
        print(f'ready: node={self.get_fully_qualified_name()} prefix={prefix}', flush=True)


def main(args=None):
    """Run the echo node until SIGINT."""
    rclpy.init(args=args)
    node = Echo()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
