"""The URDF files are what the generator makes from the robot data, and mean what they should."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from mmir_description.frames import JointTree
from mmir_description.params import load_robot, robot_names
from mmir_description.urdf import main, robot_urdf, urdf_dir

SOURCE_URDF = Path(__file__).resolve().parent.parent / 'urdf'


def floats(text):
    return [float(v) for v in text.split()]


@pytest.mark.parametrize('name', robot_names())
def test_checked_in_and_installed_urdf_equal_the_generated(name):
    generated = robot_urdf(load_robot(name))
    assert (SOURCE_URDF / f'{name}.urdf').read_text(encoding='utf-8') == generated, (
        f'regenerate: generate_urdf --robot {name} --out urdf/{name}.urdf'
    )
    assert (urdf_dir() / f'{name}.urdf').read_text(encoding='utf-8') == generated


def test_urdf_structure_follows_the_data():
    robot = load_robot('mmir_v2')
    root = ET.fromstring(robot_urdf(robot))
    links = {link.get('name'): link for link in root.iter('link')}
    joints = {joint.get('name'): joint for joint in root.iter('joint')}
    assert set(links) == {
        'base_link',
        'slider_link',
        'motor_module_link',
        'crank_link',
        'imu_link',
        'camera_link',
        'camera_optical_frame',
    }
    assert {n: j.get('type') for n, j in joints.items()} == {
        'servo_joint': 'revolute',
        'slider_joint': 'prismatic',
        'crank_joint': 'continuous',
        'imu_joint': 'fixed',
        'camera_joint': 'fixed',
        'camera_optical_joint': 'fixed',
    }
    # One tree rooted at base_link.
    children = [j.find('child').get('link') for j in joints.values()]
    assert sorted(children) == sorted(set(links) - {'base_link'})

    for link_name, module in (
        ('base_link', robot.electronics),
        ('motor_module_link', robot.motor),
    ):
        link = links[link_name]
        for tag in ('visual', 'collision'):
            size = floats(link.find(f'{tag}/geometry/box').get('size'))
            assert size == pytest.approx([module.length_m, module.width_m, module.height_m])
        assert float(link.find('inertial/mass').get('value')) == pytest.approx(module.mass_kg)
        izz = float(link.find('inertial/inertia').get('izz'))
        assert izz == pytest.approx(module.yaw_inertia_kg_m2, rel=1e-6)

    servo = joints['servo_joint'].find('limit')
    assert float(servo.get('upper')) == pytest.approx(math.radians(robot.servo.max_angle_deg))
    assert float(servo.get('lower')) == pytest.approx(-math.radians(robot.servo.max_angle_deg))
    assert float(servo.get('velocity')) == pytest.approx(robot.servo.max_speed_rad_s)
    slider = joints['slider_joint'].find('limit')
    crank = robot.slider_crank
    assert float(slider.get('lower')) == pytest.approx(
        crank.coupler_length_m - crank.crank_radius_m
    )
    assert float(slider.get('upper')) == pytest.approx(
        crank.coupler_length_m + crank.crank_radius_m
    )
    for mount in (robot.imu, robot.camera):
        origin = joints[mount.frame_id.removesuffix('_link') + '_joint'].find('origin')
        assert floats(origin.get('xyz')) == pytest.approx(list(mount.xyz_m))
        assert floats(origin.get('rpy')) == pytest.approx(list(mount.rpy_rad))


@pytest.mark.parametrize('name', robot_names())
def test_every_moving_link_has_mass_and_inertia(name):
    """What MuJoCo and Gazebo need: a positive mass and a positive-definite inertia."""
    robot = load_robot(name)
    root = ET.fromstring(robot_urdf(robot))
    links = {link.get('name'): link for link in root.iter('link')}
    moving = [j.find('child').get('link') for j in root.iter('joint') if j.get('type') != 'fixed']
    assert moving
    for link_name in ['base_link', *moving]:
        inertial = links[link_name].find('inertial')
        assert inertial is not None, link_name
        mass = float(inertial.find('mass').get('value'))
        i = inertial.find('inertia')
        tensor = np.array(
            [
                [float(i.get('ixx')), float(i.get('ixy')), float(i.get('ixz'))],
                [float(i.get('ixy')), float(i.get('iyy')), float(i.get('iyz'))],
                [float(i.get('ixz')), float(i.get('iyz')), float(i.get('izz'))],
            ]
        )
        eigen = np.linalg.eigvalsh(tensor)
        assert mass > 0.0 and eigen.min() > 0.0, link_name
        assert eigen.max() <= eigen.sum() - eigen.max() + 1e-15, link_name  # triangle rule
    # The stand-ins are tokens: the modules keep the robot's mass.
    stand_ins = sum(
        float(links[n].find('inertial/mass').get('value')) for n in ('slider_link', 'crank_link')
    )
    assert stand_ins < 0.02 * (robot.electronics.mass_kg + robot.motor.mass_kg)


def test_camera_optical_frame_follows_rep_103():
    """z forward, x right, y down, in camera_link's axes (x forward, y left, z up)."""
    tree = JointTree.from_urdf(robot_urdf(load_robot('mmir_v2')))
    camera = tree.pose('camera_link')
    optical = np.linalg.inv(camera) @ tree.pose('camera_optical_frame')
    x, y, z = optical[:3, 0], optical[:3, 1], optical[:3, 2]
    # the URDF writes angles with 9 significant digits: pi/2 to within 4e-9 rad
    np.testing.assert_allclose(z, [1, 0, 0], atol=1e-8)  # forward
    np.testing.assert_allclose(x, [0, -1, 0], atol=1e-8)  # right
    np.testing.assert_allclose(y, [0, 0, -1], atol=1e-8)  # down
    np.testing.assert_allclose(optical[:3, 3], 0.0, atol=1e-15)  # same origin as the mount


def test_robot_without_servo_has_a_fixed_servo_joint():
    root = ET.fromstring(robot_urdf(load_robot('mmir_v1')))
    types = {j.get('name'): j.get('type') for j in root.iter('joint')}
    assert types['servo_joint'] == 'fixed'


def test_generate_urdf_check_detects_drift(tmp_path, capsys):
    good = tmp_path / 'good.urdf'
    assert main(['--robot', 'mmir_v2', '--out', str(good)]) == 0
    assert main(['--robot', 'mmir_v2', '--check', str(good)]) == 0
    stale = tmp_path / 'stale.urdf'
    stale.write_text(good.read_text().replace('0.195', '0.2'))
    assert main(['--robot', 'mmir_v2', '--check', str(stale)]) == 1
    assert 'differs' in capsys.readouterr().err
    assert main(['--robot', 'no_such_robot']) == 2
    assert 'no_such_robot' in capsys.readouterr().err


def test_description_launch_file_compiles():
    path = Path(__file__).resolve().parent.parent / 'launch' / 'description.launch.py'
    source = path.read_text(encoding='utf-8')
    compile(source, str(path), 'exec')
    assert "executable='robot_state_publisher'" in source
