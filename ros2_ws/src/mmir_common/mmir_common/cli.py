"""Command lines of the stack's programs: errors in one line (no ROS import)."""

from __future__ import annotations

import argparse


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``PROG: error: ...``, exit status 2.

    argparse prints the usage before the error; ``--help`` still shows it.
    """

    def error(self, message):
        self.exit(2, f'{self.prog}: error: {message}\n')


def without_ros_args(argv: list[str]) -> list[str]:
    """Argv without its ROS arguments (``--ros-args ...`` up to a lone ``--`` or the end).

    Unlike rclpy's remove_ros_args it does not parse them, so malformed ones are left for
    rclpy.init to report.
    """
    kept, in_ros = [], False
    for arg in argv:
        if arg == '--ros-args':
            in_ros = True
        elif in_ros and arg == '--':
            in_ros = False
        elif not in_ros:
            kept.append(arg)
    return kept
