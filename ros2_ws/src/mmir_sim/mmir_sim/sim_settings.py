"""The simulator node's parameters: names, types, defaults, meaning, and their validation.

Plain Python (no ROS), so the checks are testable alone. :data:`PARAMETERS` is what
the node declares; :func:`validate` turns the values into a :class:`SimSettings` or
raises :class:`SettingsError` with one line naming the parameter and the problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mmir_common.parameter_spec import STRING_ARRAY, ParameterSpec
from mmir_description.params import ParameterError, RobotSpec, load_robot, load_surface

from .model import EffectError, ModelParameters, create_effect
from .model.effects import parse_assignments


class SettingsError(ValueError):
    """A parameter of the simulator node is invalid (one line, names the parameter)."""


PARAMETERS = (
    ParameterSpec('robot', 'mmir_v2', '', 'robot name in mmir_description (or a YAML path)'),
    ParameterSpec('surface', 'carpet', '', 'surface name in mmir_description surfaces.yaml'),
    ParameterSpec('effects', STRING_ARRAY, '',
                  'model effects to switch on, by name (mmir-model effects lists them)'),
    ParameterSpec('effect_params', STRING_ARRAY, '',
                  "effect parameter values, 'EFFECT.NAME=VALUE' (or 'NAME=VALUE')"),
    ParameterSpec('real_time_factor', 1.0, '',
                  'simulated seconds per wall-clock second'),
    ParameterSpec('max_catch_up_s', 1.0, 's',
                  'largest lag behind the wall clock made up at once; a longer stall is '
                  'skipped (simulated time pauses) and reported'),
    ParameterSpec('imu_rate_hz', 200.0, 'Hz', 'IMU sample rate = model sample rate'),
    ParameterSpec('mag_rate_hz', 100.0, 'Hz', 'magnetometer rate (<= imu_rate_hz)'),
    ParameterSpec('state_rate_hz', 50.0, 'Hz',
                  'rate of odom, joint_states and gait_state (<= imu_rate_hz)'),
    ParameterSpec('ground_truth_rate_hz', 200.0, 'Hz',
                  'rate of ground_truth/module_poses (<= imu_rate_hz)'),
    ParameterSpec('camera_rate_hz', 1.0, 'Hz',
                  'rate of camera/image_raw and camera/camera_info (0 = off)'),
    ParameterSpec('initial_x_m', 0.0, 'm', 'initial x of base_link in odom'),
    ParameterSpec('initial_y_m', 0.0, 'm', 'initial y of base_link in odom'),
    ParameterSpec('initial_yaw_rad', 0.0, 'rad', 'initial heading of base_link in odom'),
    ParameterSpec('command_timeout_s', 0.5, 's',
                  'no command for this long (wall clock) stops the crank; the servo holds'),
    ParameterSpec('cmd_vel_stamped', False, '',
                  'cmd_vel is geometry_msgs/TwistStamped instead of Twist'),
    ParameterSpec('accel_noise_density', 2.0e-3, 'm/s^2/sqrt(Hz)',
                  'accelerometer white noise density'),
    ParameterSpec('accel_bias', [0.0, 0.0, 0.0], 'm/s^2', 'accelerometer bias x, y, z'),
    ParameterSpec('accel_bias_random_walk', 0.0, 'm/s^3/sqrt(Hz)',
                  'accelerometer bias drift density'),
    ParameterSpec('gyro_noise_density', 2.5e-4, 'rad/s/sqrt(Hz)', 'gyro white noise density'),
    ParameterSpec('gyro_bias', [0.0, 0.0, 0.0], 'rad/s', 'gyro bias x, y, z'),
    ParameterSpec('gyro_bias_random_walk', 0.0, 'rad/s^2/sqrt(Hz)', 'gyro bias drift density'),
    ParameterSpec('mag_field', [0.0, 2.2e-5, -4.2e-5], 'T',
                  "Earth's field in odom (ENU: x east, y north, z up)"),
    ParameterSpec('mag_hard_iron', [0.0, 0.0, 0.0], 'T',
                  'hard-iron offset added in the sensor frame'),
    ParameterSpec('mag_noise', 4.0e-7, 'T', 'magnetometer noise, standard deviation per axis'),
    ParameterSpec('imu_seed', 0, '', 'seed of the IMU/magnetometer noise (same seed, same noise)'),
    ParameterSpec('odom_distance_stddev_fraction', 0.1, '',
                  'relative standard deviation of the distance per crank cycle (odom '
                  'covariance)'),
    ParameterSpec('odom_frame_id', 'odom', '', 'odometry / world frame'),
    ParameterSpec('base_frame_id', 'base_link', '', 'robot body frame (electronics module)'),
    ParameterSpec('imu_frame_id', 'imu_link', '', 'frame of imu/data_raw and imu/mag'),
    ParameterSpec('camera_frame_id', 'camera_link', '', 'frame of the camera topics'),
    ParameterSpec('publish_tf', True, '',
                  'publish odom -> base_link on /tf (only where tf2_msgs is installed)'),
)


@dataclass(frozen=True)
class SimSettings:
    """Validated parameters of the simulator node (see PARAMETERS for meanings and units)."""

    values: dict
    robot: RobotSpec
    model: ModelParameters
    effects: tuple

    def __getattr__(self, name):
        try:
            return self.__dict__['values'][name]
        except KeyError:
            raise AttributeError(name) from None


def _finite(values: dict, name: str, minimum: float | None = None, strict: bool = False):
    value = values[name]
    items = value if isinstance(value, (list, tuple)) else [value]
    for item in items:
        if not math.isfinite(item):
            raise SettingsError(f'parameter {name}: must be finite, got {value}')
        if minimum is not None and (item < minimum or (strict and item == minimum)):
            relation = '>' if strict else '>='
            raise SettingsError(f'parameter {name}: must be {relation} {minimum:g}, got {value}')


def validate(values: dict) -> SimSettings:
    """Check every value and load robot, surface and effects; SettingsError on the first fault."""
    values = dict(values)
    for name in ('effects', 'effect_params'):
        values[name] = list(values.get(name) or [])
    for name in ('real_time_factor', 'imu_rate_hz'):
        _finite(values, name, 0.0, strict=True)
    for name in ('mag_rate_hz', 'state_rate_hz', 'ground_truth_rate_hz'):
        _finite(values, name, 0.0, strict=True)
        if values[name] > values['imu_rate_hz']:
            raise SettingsError(f"parameter {name}: {values[name]:g} Hz exceeds imu_rate_hz "
                                f"{values['imu_rate_hz']:g} Hz")
    _finite(values, 'camera_rate_hz', 0.0)
    for name in ('max_catch_up_s', 'command_timeout_s'):
        _finite(values, name, 0.0, strict=True)
    for name in ('initial_x_m', 'initial_y_m', 'initial_yaw_rad'):
        _finite(values, name)
    for name in ('accel_noise_density', 'accel_bias_random_walk', 'gyro_noise_density',
                 'gyro_bias_random_walk', 'mag_noise', 'odom_distance_stddev_fraction'):
        _finite(values, name, 0.0)
    for name in ('accel_bias', 'gyro_bias', 'mag_field', 'mag_hard_iron'):
        if len(values[name]) != 3:
            raise SettingsError(f'parameter {name}: expected 3 numbers (x, y, z), '
                                f'got {list(values[name])}')
        _finite(values, name)
    for name in ('odom_frame_id', 'base_frame_id', 'imu_frame_id', 'camera_frame_id'):
        if not values[name].strip():
            raise SettingsError(f'parameter {name}: must not be empty')
    try:
        robot = load_robot(values['robot'])
    except ParameterError as error:
        raise SettingsError(f'parameter robot: {error}') from None
    try:
        model = ModelParameters.from_specs(robot, load_surface(values['surface']))
    except ParameterError as error:
        raise SettingsError(f'parameter surface: {error}') from None
    try:
        assigned = parse_assignments(values['effect_params'], values['effects'])
        effects = tuple(create_effect(name, **assigned[name]) for name in values['effects'])
    except EffectError as error:
        raise SettingsError(f'parameter effects/effect_params: {error}') from None
    return SimSettings(values=values, robot=robot, model=model, effects=effects)
