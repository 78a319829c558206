"""From a gait command to the velocity it asks for (geometry_msgs/Twist convention), by the curves.

linear.x (m/s) is the robot's average forward speed at the crank frequency, angular.z
(rad/s) its average yaw rate at that frequency and relative angle: the robot's command
curves on the surface (:mod:`mmir_robot.curves`, the table in mmir_description), the same
the backends use to turn cmd_vel back into a gait, so a round trip through cmd_vel gives
the same gait. A stop (enable false) is a zero twist.
"""

from __future__ import annotations

from mmir_robot.curves import CommandCurves

from .command import Command


class TwistMap:
    """Velocity (linear.x m/s, angular.z rad/s) of a command, by a robot's command curves."""

    def __init__(self, curves: CommandCurves):
        self.curves = curves

    def twist_for(self, command: Command) -> tuple[float, float]:
        """(linear.x, angular.z) for a command; zeros for a stop."""
        if not command.enable:
            return 0.0, 0.0
        return (
            self.curves.speed.speed_for(command.crank_hz),
            self.curves.turn.yaw_rate_for(command.crank_hz, command.theta_rad),
        )
