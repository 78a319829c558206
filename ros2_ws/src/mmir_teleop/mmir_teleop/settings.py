"""key_teleop's parameters: names, defaults (their types), units, meaning, bounds (no ROS).

Read once at start-up (declared read-only). The limits default to 0, which means the
robot's own (its ``slider_crank.max_crank_hz`` and ``max_theta_rad``); a larger value is
clamped to the robot's and the clamp shown on screen.
"""

from __future__ import annotations

import math

from mmir_common.parameter_spec import ParameterSpec

ROBOT_LIMIT = 0.0  # max_crank_hz / max_theta_rad: the robot's own limit

PARAMETERS = (
    ParameterSpec(
        'robot',
        'mmir_v2',
        '',
        'robot description (mmir_description) whose limits bound the command',
    ),
    ParameterSpec(
        'publish_rate_hz',
        10.0,
        'Hz',
        'rate of gait_command (and cmd_vel)',
        minimum=0.0,
        above_minimum=True,
    ),
    ParameterSpec(
        'deadman_s',
        1.0,
        's',
        'no key event for this long stops the robot',
        minimum=0.0,
        above_minimum=True,
    ),
    ParameterSpec(
        'max_crank_hz',
        ROBOT_LIMIT,
        'Hz',
        "largest crank frequency; 0 = the robot's "
        "slider_crank.max_crank_hz; clamped to the robot's",
        minimum=0.0,
    ),
    ParameterSpec(
        'max_theta_rad',
        ROBOT_LIMIT,
        'rad',
        "largest |relative angle|; 0 = the robot's max_theta_rad; clamped to the robot's",
        minimum=0.0,
    ),
    ParameterSpec(
        'crank_step_hz',
        0.5,
        'Hz',
        'crank frequency step per key (clamped to max_crank_hz)',
        minimum=0.0,
        above_minimum=True,
    ),
    ParameterSpec(
        'theta_step_rad',
        math.radians(5.0),
        'rad',
        'relative angle step per key (clamped to max_theta_rad)',
        minimum=0.0,
        above_minimum=True,
    ),
    ParameterSpec(
        'cmd_vel_enabled', False, '', 'also publish the command as a velocity on cmd_vel'
    ),
    ParameterSpec(
        'cmd_vel_stamped', False, '', 'cmd_vel as geometry_msgs/TwistStamped instead of Twist'
    ),
    ParameterSpec('cmd_vel_frame_id', 'base_link', '', 'header.frame_id of TwistStamped'),
    ParameterSpec('surface', 'carpet', '', 'surface whose command curves give the cmd_vel twist'),
    ParameterSpec(
        'command_curves', '', '', "command curve table; empty = mmir_description's for robot"
    ),
)
