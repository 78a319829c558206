"""The simulator node's plain-Python parts: odometry, sensors, camera, commands, settings."""

import math

import numpy as np
import pytest

from mmir_sim.camera_stub import FloorCamera
from mmir_sim.commanding import CommandMapper
from mmir_sim.model import CommandSchedule, ModelParameters, SpeedFrequencyMap, simulate
from mmir_sim.robot_topics import (
    CrankOdometry,
    ImuNoise,
    RobotFrames,
    imu_message,
    odometry_message,
)
from mmir_sim.sensors import ImuNoiseSpec, InertialSensor, Magnetometer
from mmir_sim.sim_node import RateDivider, contact_state
from mmir_sim.sim_settings import PARAMETERS, SettingsError, validate


@pytest.fixture(scope='module')
def params():
    return ModelParameters.load('mmir_v2', 'carpet')


@pytest.fixture(scope='module')
def mapper(params):
    reports = []
    mapper = CommandMapper(params, report=lambda key, text: reports.append(key))
    mapper.reports = reports
    return mapper


def defaults(**changes):
    values = {p.name: p.value_when_unset for p in PARAMETERS}
    values.update(changes)
    return values


def test_crank_odometry_straight_run_matches_the_curve(params):
    curve = SpeedFrequencyMap(params)
    odom = CrankOdometry(curve.frequencies_hz, curve.speeds_m_s, initial_pose=(1.0, 2.0, 0.5))
    dt, crank_hz = 0.005, 4.0
    for k in range(2001):  # 10 s, crank angle wrapped as telemetry would send it
        odom.update(dt, (2 * math.pi * crank_hz * k * dt) % (2 * math.pi), 0.0)
    est = odom.estimate()
    distance = curve.speed_for(crank_hz) * 10.0
    assert math.hypot(est.x_m - 1.0, est.y_m - 2.0) == pytest.approx(distance, rel=1e-6)
    assert math.atan2(est.y_m - 2.0, est.x_m - 1.0) == pytest.approx(0.5)
    assert est.speed_m_s == pytest.approx(curve.speed_for(crank_hz), rel=1e-6)
    assert est.pose_covariance[0, 0] + est.pose_covariance[1, 1] > 0.0


def test_crank_odometry_heading_integrates_gyro(params):
    curve = SpeedFrequencyMap(params)
    odom = CrankOdometry(curve.frequencies_hz, curve.speeds_m_s, gyro_variance_rad2_s2=1e-6)
    for _ in range(201):
        odom.update(0.005, 0.0, 0.5)
    est = odom.estimate()
    assert est.yaw_rad == pytest.approx(0.5, rel=1e-9)
    assert (est.x_m, est.y_m) == (0.0, 0.0)
    assert est.pose_covariance[2, 2] > 0.0
    msg = odometry_message(123, RobotFrames(), est)
    assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
    assert msg.pose.pose.orientation.z == pytest.approx(math.sin(0.25))


def test_imu_noise_matches_density_and_seed():
    spec = ImuNoiseSpec(noise_density=1e-3, bias=(0.1, 0.0, -0.1))
    a = InertialSensor(spec, 200.0, rng=np.random.default_rng(5))
    b = InertialSensor(spec, 200.0, rng=np.random.default_rng(5))
    readings = np.array([a.measure(np.zeros(3)) for _ in range(4000)])
    again = np.array([b.measure(np.zeros(3)) for _ in range(4000)])
    assert np.array_equal(readings, again)
    assert readings.mean(axis=0) == pytest.approx([0.1, 0.0, -0.1], abs=1e-3)
    assert readings.std(axis=0) == pytest.approx([1e-3 * math.sqrt(200)] * 3, rel=0.05)
    msg = imu_message(0, 'imu_link', readings[0], readings[0], ImuNoise(a.variance, 2.0, 3.0))
    assert msg.orientation_covariance[0] == -1.0
    assert msg.linear_acceleration_covariance[4] == pytest.approx(a.variance)
    assert msg.angular_velocity_covariance[8] == 2.0


def test_magnetometer_turns_with_the_module_and_adds_hard_iron():
    mag = Magnetometer([0.0, 2e-5, -4e-5], hard_iron_t=[1e-6, 0.0, 0.0])
    assert mag.measure(0.0) == pytest.approx([1e-6, 2e-5, -4e-5])
    assert mag.measure(math.pi / 2) == pytest.approx([2e-5 + 1e-6, 0.0, -4e-5])


def test_camera_image_is_vga_rgb_and_changes_with_the_pose():
    camera = FloorCamera(640, 480, math.radians(60.0), (0.05, 0.0, 0.01))
    a = camera.render(0.0, 0.0, 0.0)
    assert a.shape == (480, 640, 3) and a.dtype == np.uint8
    assert not np.array_equal(a, camera.render(0.03, 0.0, 0.0))
    assert not np.array_equal(a, camera.render(0.0, 0.0, 0.3))
    assert np.array_equal(a, camera.render(0.0, 0.0, 0.0))


def test_rate_divider_and_contact_codes():
    divider = RateDivider(50.0)
    due = [k for k in range(1, 41) if divider.due(k * 0.005)]
    assert due[0] == 1 and np.all(np.diff(due[1:]) == 4) and len(due) == 11
    assert contact_state(np.array([0, 0, 1, 0]), 1) == 1   # motor slides forward
    assert contact_state(np.array([2, 0, 0, 0]), 0) == 2
    assert contact_state(np.array([0, 1, 0, 0]), 0) == 3
    assert contact_state(np.array([0, 0, 0, 0]), 0) == 0


def test_gait_commands_are_clamped_and_reported_once(mapper, params):
    assert mapper.gait(10.0, 2.0, True, 0.0) == (params.max_crank_hz, params.max_theta_rad)
    assert mapper.gait(11.0, -2.0, True, 0.0) == (params.max_crank_hz, -params.max_theta_rad)
    assert mapper.reports.count('gait_hz') == 1 and mapper.reports.count('gait_theta') == 1
    assert mapper.gait(math.nan, 0.0, True, 0.0) is None
    assert mapper.gait(3.0, 0.2, False, 0.1) == (0.0, 0.1)


def test_cmd_vel_follows_the_model_curves(mapper, params):
    curve = SpeedFrequencyMap(params)
    crank_hz, theta = mapper.velocity(0.05, 0.0)
    assert crank_hz == pytest.approx(curve.frequency_for(0.05)) and theta == 0.0
    hz, left = mapper.velocity(0.08, 0.3)
    assert hz > crank_hz and 0.0 < left < params.max_theta_rad
    # The chosen angle turns the model at the asked rate (within the curve's resolution).
    run = simulate(params, CommandSchedule.constant(hz, left), 4.0)
    yaw_rate = (run.poses[-1, 2] - np.interp(1.0, run.t, run.poses[:, 2])) / 3.0
    assert yaw_rate == pytest.approx(0.3, rel=0.1)
    assert mapper.velocity(0.08, -0.3)[1] == pytest.approx(-left, rel=0.05)
    assert mapper.velocity(1.0, 0.0)[0] == params.max_crank_hz
    assert mapper.velocity(-1.0, 0.0) == (0.0, 0.0)
    assert mapper.velocity(0.0, 0.3) == (0.0, params.max_theta_rad)
    assert mapper.velocity(math.inf, 0.0) is None
    for key in ('vel_fast', 'vel_reverse', 'vel_turn', 'vel_nan'):
        assert mapper.reports.count(key) == 1, key


@pytest.mark.parametrize(('change', 'words'), [
    ({'surface': 'ice'}, ['surface', "'ice'", 'carpet']),
    ({'robot': 'mmir_v9'}, ['robot', 'mmir_v9']),
    ({'imu_rate_hz': -5.0}, ['imu_rate_hz', '> 0']),
    ({'real_time_factor': math.nan}, ['real_time_factor', 'finite']),
    ({'state_rate_hz': 400.0}, ['state_rate_hz', 'exceeds']),
    ({'gyro_bias': [0.0, 0.1]}, ['gyro_bias', '3 numbers']),
    ({'effects': ['no_such_effect']}, ['effects', 'no_such_effect']),
    ({'effects': ['mass_split'], 'effect_params': ['mass_split.front_fraction=2']},
     ['front_fraction']),
])
def test_bad_settings_name_the_parameter(change, words):
    with pytest.raises(SettingsError) as error:
        validate(defaults(**change))
    text = str(error.value)
    assert '\n' not in text
    for word in words:
        assert word in text


def test_effects_are_applied():
    settings = validate(defaults(effects=['mass_split'],
                                 effect_params=['mass_split.front_fraction=0.45']))
    assert [e.name for e in settings.effects] == ['mass_split']
    assert settings.effects[0].values['front_fraction'] == 0.45


def test_joint_names_are_the_urdf_movable_joints():
    import xml.etree.ElementTree as ET

    from mmir_description.params import load_robot
    from mmir_description.urdf import robot_urdf
    from mmir_sim.robot_topics import JOINT_NAMES

    root = ET.fromstring(robot_urdf(load_robot('mmir_v2')))
    movable = {j.get('name') for j in root.iter('joint') if j.get('type') != 'fixed'}
    assert set(JOINT_NAMES) == movable


def test_every_parameter_is_documented_in_the_readme():
    from pathlib import Path

    readme = Path(__file__).resolve().parents[4] / 'README.md'
    if not readme.is_file():
        pytest.skip('README.md not beside the workspace (installed elsewhere)')
    text = readme.read_text(encoding='utf-8')
    section = text[text.index('### Simulator node'):text.index('### Robot description')]
    for spec in PARAMETERS:
        assert f'| `{spec.name}` |' in section, spec.name


def test_config_file_holds_every_default_and_the_launch_file_compiles():
    from pathlib import Path

    import yaml

    package = Path(__file__).resolve().parents[1]
    config = yaml.safe_load((package / 'config' / 'sim.yaml').read_text(encoding='utf-8'))
    values = config['sim_node']['ros__parameters']
    assert values == defaults()
    launch = package / 'launch' / 'sim.launch.py'
    compile(launch.read_text(encoding='utf-8'), str(launch), 'exec')
