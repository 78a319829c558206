"""The URDF files are what the generator makes from the robot data, and mean what they should."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mmir_description.params import load_robot, robot_names
from mmir_description.urdf import main, robot_urdf, urdf_dir

SOURCE_URDF = Path(__file__).resolve().parent.parent / 'urdf'


def floats(text):
    return [float(v) for v in text.split()]


@pytest.mark.parametrize('name', robot_names())
def test_checked_in_and_installed_urdf_equal_the_generated(name):
    generated = robot_urdf(load_robot(name))
    assert (SOURCE_URDF / f'{name}.urdf').read_text(encoding='utf-8') == generated, (
        f'regenerate: generate_urdf --robot {name} --out urdf/{name}.urdf')
    assert (urdf_dir() / f'{name}.urdf').read_text(encoding='utf-8') == generated


def test_urdf_structure_follows_the_data():
    robot = load_robot('mmir_v2')
    root = ET.fromstring(robot_urdf(robot))
    links = {link.get('name'): link for link in root.iter('link')}
    joints = {joint.get('name'): joint for joint in root.iter('joint')}
    assert set(links) == {'base_link', 'slider_link', 'motor_module_link', 'crank_link',
                          'imu_link', 'camera_link'}
    assert {n: j.get('type') for n, j in joints.items()} == {
        'servo_joint': 'revolute', 'slider_joint': 'prismatic', 'crank_joint': 'continuous',
        'imu_joint': 'fixed', 'camera_joint': 'fixed'}
    # One tree rooted at base_link.
    children = [j.find('child').get('link') for j in joints.values()]
    assert sorted(children) == sorted(set(links) - {'base_link'})

    for link_name, module in (('base_link', robot.electronics),
                              ('motor_module_link', robot.motor)):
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
    assert float(slider.get('lower')) == pytest.approx(crank.coupler_length_m
                                                       - crank.crank_radius_m)
    assert float(slider.get('upper')) == pytest.approx(crank.coupler_length_m
                                                       + crank.crank_radius_m)
    for mount in (robot.imu, robot.camera):
        origin = joints[mount.frame_id.removesuffix('_link') + '_joint'].find('origin')
        assert floats(origin.get('xyz')) == pytest.approx(list(mount.xyz_m))
        assert floats(origin.get('rpy')) == pytest.approx(list(mount.rpy_rad))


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
