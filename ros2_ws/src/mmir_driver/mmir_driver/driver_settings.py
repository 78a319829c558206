"""The driver node's parameters: names, defaults (their types), units, meaning; validation.

Plain Python (no ROS). :data:`PARAMETERS` is what the node declares and what
README.md documents; :func:`validate` raises :class:`SettingsError` with one line
naming the parameter and the problem.
"""

from __future__ import annotations

import math

from mmir_common.parameter_spec import ParameterSpec

from .protocol import Config
from .protocol.messages import (
    MAX_CAMERA_PERIOD_MS,
    MAX_FAILSAFE_TIMEOUT_MS,
    MAX_TELEMETRY_HZ,
    MIN_CAMERA_PERIOD_MS,
    MIN_FAILSAFE_TIMEOUT_MS,
)

TRANSPORTS = ('udp', 'serial')


class SettingsError(ValueError):
    """A parameter of the driver node is invalid (one line, names the parameter)."""


PARAMETERS = (
    ParameterSpec('transport', 'udp', '', "link to the MCU: 'udp' (Wi-Fi) or 'serial' (UART)"),
    ParameterSpec('robot_host', '127.0.0.1', '', "robot's IPv4 address (udp)"),
    ParameterSpec('robot_port', 47600, '', "robot's UDP port (udp)"),
    ParameterSpec('local_port', 47601, '', 'local UDP port of the driver, 0 = any free one'),
    ParameterSpec('serial_port', '/dev/ttyUSB0', '', 'serial device (serial)'),
    ParameterSpec('serial_baud', 921600, 'baud', 'serial line rate (serial)'),
    ParameterSpec(
        'psk_file',
        '',
        '',
        "file holding the robot's pre-shared key as hex text; empty = the public test key, "
        'accepted only on loopback or a pseudo-terminal (MCU emulator), with a warning',
    ),
    ParameterSpec('robot', 'mmir_v2', '', 'robot name in mmir_description (or a YAML path)'),
    ParameterSpec(
        'surface', 'carpet', '', 'surface the robot is on (cmd_vel mapping, odometry curve)'
    ),
    ParameterSpec(
        'command_timeout_s',
        0.5,
        's',
        'no gait_command/cmd_vel for this long stops the crank; the servo holds',
    ),
    ParameterSpec(
        'cmd_vel_stamped', False, '', 'cmd_vel is geometry_msgs/TwistStamped instead of Twist'
    ),
    ParameterSpec('telemetry_rate_hz', 200, 'Hz', 'telemetry (= imu/data_raw) rate, 1..200'),
    ParameterSpec(
        'failsafe_timeout_ms', 250, 'ms', 'MCU stops the crank this long without a frame, 20..250'
    ),
    ParameterSpec('camera_rate_hz', 1.0, 'Hz', 'camera still rate, 0 = off, else 1/60..10'),
    ParameterSpec('mag_rate_hz', 100.0, 'Hz', 'imu/mag rate (<= telemetry_rate_hz)'),
    ParameterSpec(
        'state_rate_hz', 50.0, 'Hz', 'rate of odom, joint_states, gait_state (<= telemetry)'
    ),
    ParameterSpec('status_rate_hz', 10.0, 'Hz', 'link_status rate (also on every link change)'),
    ParameterSpec(
        'accel_noise_density', 2.0e-3, 'm/s^2/sqrt(Hz)', 'IMU accelerometer noise (covariances)'
    ),
    ParameterSpec('gyro_noise_density', 2.5e-4, 'rad/s/sqrt(Hz)', 'IMU gyro noise (covariances)'),
    ParameterSpec('mag_noise', 4.0e-7, 'T', 'magnetometer noise per axis (covariance)'),
    ParameterSpec(
        'odom_distance_stddev_fraction',
        0.1,
        '',
        'relative standard deviation of the distance per crank cycle (odom covariance)',
    ),
    ParameterSpec('odom_frame_id', 'odom', '', 'odometry / world frame'),
    ParameterSpec('base_frame_id', 'base_link', '', 'robot body frame (electronics module)'),
    ParameterSpec('imu_frame_id', 'imu_link', '', 'frame of imu/data_raw and imu/mag'),
    ParameterSpec('camera_frame_id', 'camera_link', '', 'frame of the camera topics'),
    ParameterSpec(
        'publish_tf', True, '', 'publish odom -> base_link on /tf (where tf2_msgs is installed)'
    ),
)


def validate(values: dict) -> dict:
    """Check every value; return them with ``link_config`` (the CONFIG to send) added."""
    values = dict(values)
    if values['transport'] not in TRANSPORTS:
        raise SettingsError(
            f"parameter transport: '{values['transport']}' is not one of {', '.join(TRANSPORTS)}"
        )
    for name in ('robot_port', 'local_port'):
        low = 1 if name == 'robot_port' else 0
        if not low <= values[name] <= 65535:
            raise SettingsError(f'parameter {name}: {values[name]} outside {low}..65535')
    if values['serial_baud'] <= 0:
        raise SettingsError(f'parameter serial_baud: must be > 0, got {values["serial_baud"]}')
    telemetry_hz = values['telemetry_rate_hz']
    if not 1 <= telemetry_hz <= MAX_TELEMETRY_HZ:
        raise SettingsError(
            f'parameter telemetry_rate_hz: {telemetry_hz} outside 1..{MAX_TELEMETRY_HZ}'
        )
    failsafe = values['failsafe_timeout_ms']
    if not MIN_FAILSAFE_TIMEOUT_MS <= failsafe <= MAX_FAILSAFE_TIMEOUT_MS:
        raise SettingsError(
            f'parameter failsafe_timeout_ms: {failsafe} outside '
            f'{MIN_FAILSAFE_TIMEOUT_MS}..{MAX_FAILSAFE_TIMEOUT_MS}'
        )
    camera_hz = values['camera_rate_hz']
    if not (math.isfinite(camera_hz) and camera_hz >= 0.0):
        raise SettingsError(f'parameter camera_rate_hz: must be >= 0, got {camera_hz}')
    camera_ms = round(1000.0 / camera_hz) if camera_hz > 0.0 else 0
    if camera_ms and not MIN_CAMERA_PERIOD_MS <= camera_ms <= MAX_CAMERA_PERIOD_MS:
        raise SettingsError(
            f'parameter camera_rate_hz: {camera_hz:g} Hz outside '
            f'{1000.0 / MAX_CAMERA_PERIOD_MS:g}..{1000.0 / MIN_CAMERA_PERIOD_MS:g} Hz'
        )
    for name in ('mag_rate_hz', 'state_rate_hz', 'status_rate_hz'):
        rate = values[name]
        if not (math.isfinite(rate) and rate > 0.0):
            raise SettingsError(f'parameter {name}: must be > 0, got {rate}')
        if name != 'status_rate_hz' and rate > telemetry_hz:
            raise SettingsError(
                f'parameter {name}: {rate:g} Hz exceeds telemetry_rate_hz {telemetry_hz} Hz'
            )
    for name in ('command_timeout_s',):
        if not (math.isfinite(values[name]) and values[name] > 0.0):
            raise SettingsError(f'parameter {name}: must be > 0, got {values[name]}')
    for name in (
        'accel_noise_density',
        'gyro_noise_density',
        'mag_noise',
        'odom_distance_stddev_fraction',
    ):
        if not (math.isfinite(values[name]) and values[name] >= 0.0):
            raise SettingsError(f'parameter {name}: must be >= 0, got {values[name]}')
    for name in ('odom_frame_id', 'base_frame_id', 'imu_frame_id', 'camera_frame_id'):
        if not values[name].strip():
            raise SettingsError(f'parameter {name}: must not be empty')
    values['link_config'] = Config(telemetry_hz, failsafe, camera_ms)
    return values
