"""mmir_description.frames: the transforms robot_state_publisher would publish (no ROS)."""

import math

import numpy as np
import pytest

from mmir_description.frames import JointTree, UrdfError
from mmir_description.params import load_robot
from mmir_description.urdf import robot_urdf

ROBOT = load_robot('mmir_v2')
TREE = JointTree.from_urdf(robot_urdf(ROBOT))


def test_fixed_joints_are_static_and_moving_joints_follow_positions():
    static = {(t.parent, t.child): t for t in TREE.static_transforms()}
    assert set(static) == {
        ('base_link', 'imu_link'),
        ('base_link', 'camera_link'),
        ('camera_link', 'camera_optical_frame'),
    }
    assert static['base_link', 'camera_link'].translation == pytest.approx(ROBOT.camera.xyz_m)
    assert static['base_link', 'imu_link'].rotation == pytest.approx((0, 0, 0, 1))

    moving = TREE.moving_transforms({'servo_joint': 0.2, 'crank_joint': 1.0, 'other': 5.0})
    assert [(t.parent, t.child) for t in moving] == [
        ('base_link', 'slider_link'),
        ('motor_module_link', 'crank_link'),
    ]
    servo = moving[0]
    # axis -z: a positive theta (left turn) turns the slider, and the motor module, clockwise
    assert servo.rotation == pytest.approx((0, 0, math.sin(-0.1), math.cos(-0.1)))
    assert TREE.moving_transforms({}) == []


@pytest.mark.parametrize(('theta', 'k'), [(0.0, 0.044), (0.3, 0.05), (-0.6, 0.032)])
def test_module_poses_match_the_dynamic_models_kinematics(theta, k):
    """r1 = r2 + K e(phi2), phi1 = phi2 + theta (mmir_sim.model.kernel), base_link = module 1."""
    pose = TREE.pose('motor_module_link', {'servo_joint': theta, 'slider_joint': k})
    phi2 = -theta  # phi1 = 0: base_link is the reference
    np.testing.assert_allclose(pose[:2, 3], [-k * math.cos(phi2), -k * math.sin(phi2)], atol=1e-15)
    assert math.atan2(pose[1, 0], pose[0, 0]) == pytest.approx(phi2)


def test_crank_turns_about_z_of_the_motor_module():
    at = {'slider_joint': 0.044, 'crank_joint': 0.5}
    relative = np.linalg.inv(TREE.pose('motor_module_link', at)) @ TREE.pose('crank_link', at)
    assert math.atan2(relative[1, 0], relative[0, 0]) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ('text', 'problem'),
    [
        (
            '<robot><joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>'
            '</robot>',
            "type 'floating'",
        ),
        (
            '<robot><joint name="j" type="fixed"><parent link="a"/><child link="b"/>'
            '<origin xyz="0 zero 0"/></joint></robot>',
            'not numbers',
        ),
        ('<robot><joint name="j" type="fixed"><parent link="a"/></joint></robot>', 'a child'),
        ('<robot', 'not XML'),
    ],
)
def test_bad_urdf_is_one_clear_error(text, problem):
    with pytest.raises(UrdfError, match=problem):
        JointTree.from_urdf(text)


def test_unknown_frame_is_named():
    with pytest.raises(UrdfError, match="'laser'"):
        TREE.pose('laser')


def test_joint_transforms_agree_with_scipy():
    """The hand-written quaternion algebra against scipy's rotations (URDF rpy: fixed xyz)."""
    from scipy.spatial.transform import Rotation

    from mmir_description.frames import Joint

    rng = np.random.default_rng(7)
    for kind in ('revolute', 'prismatic', 'fixed'):
        for _ in range(20):
            rpy = tuple(rng.uniform(-math.pi, math.pi, 3))
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            xyz, q = tuple(rng.normal(size=3)), float(rng.uniform(-2.0, 2.0))
            t = Joint('j', kind, 'a', 'b', xyz, rpy, tuple(axis)).transform(q)
            rotation = Rotation.from_euler('xyz', rpy)
            translation = np.array(xyz)
            if kind == 'revolute':
                rotation = rotation * Rotation.from_rotvec(axis * q)
            elif kind == 'prismatic':
                translation = translation + rotation.apply(axis * q)
            np.testing.assert_allclose(t.matrix()[:3, :3], rotation.as_matrix(), atol=1e-12)
            np.testing.assert_allclose(t.translation, translation, atol=1e-12)
            assert t.rotation[3] >= 0.0
