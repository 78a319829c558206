"""From a gait command to the velocity it asks for (geometry_msgs/Twist convention), by the model.

linear.x (m/s) is the model's average forward speed at the crank frequency
(``mmir_sim.model.SpeedFrequencyMap``); angular.z (rad/s) is the model's average yaw rate at
that frequency and relative angle (``mmir_sim.commanding.TurnRateMap``, the curves the sim uses
to turn cmd_vel back into a gait, so a round trip through cmd_vel gives the same gait).
A stop (enable false) is a zero twist.
"""

from __future__ import annotations

import numpy as np

from mmir_sim.commanding import TurnRateMap
from mmir_sim.model import ModelParameters, SpeedFrequencyMap

from .command import Command


class TwistMap:
    """Velocity (linear.x m/s, angular.z rad/s) the model gives for a command, robot, surface."""

    def __init__(self, robot: str, surface: str):
        params = ModelParameters.load(robot, surface)
        self._speed = SpeedFrequencyMap(params)
        self._turn = TurnRateMap(params)

    def twist_for(self, command: Command) -> tuple[float, float]:
        """(linear.x, angular.z) for a command; zeros for a stop."""
        if not command.enable:
            return 0.0, 0.0
        return self._speed.speed_for(command.crank_hz), self.yaw_rate_for(command)

    def yaw_rate_for(self, command: Command) -> float:
        """The model's average yaw rate (rad/s, + = left) at the command's frequency and angle."""
        turn = self._turn
        table = turn.left if command.theta_rad >= 0.0 else turn.right
        crank_hz = min(max(command.crank_hz, 0.0), float(turn.frequencies_hz[-1]))
        per_theta = [np.interp(crank_hz, turn.frequencies_hz, table[:, j])
                     for j in range(turn.thetas_rad.size)]
        rate = float(np.interp(abs(command.theta_rad), turn.thetas_rad, per_theta))
        return rate if command.theta_rad >= 0.0 else -rate
