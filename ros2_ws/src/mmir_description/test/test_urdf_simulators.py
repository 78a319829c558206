"""The URDF loads in the tools users reach for: an independent parser (yourdfpy) and MuJoCo.

Both must see the model's joints, limits and frames, and place every frame where
mmir_description.frames (what the state publisher publishes) places it.
"""

import math

import mujoco
import numpy as np
import pytest
import yourdfpy

from mmir_description.frames import JointTree
from mmir_description.params import load_robot, robot_names
from mmir_description.urdf import urdf_dir

FRAMES = (
    'base_link',
    'slider_link',
    'motor_module_link',
    'crank_link',
    'imu_link',
    'camera_link',
    'camera_optical_frame',
)


def expected_joints(robot):
    """Moving joints of the model: name -> (type, lower, upper); None = no limit."""
    crank = robot.slider_crank
    joints = {
        'slider_joint': (
            'prismatic',
            crank.coupler_length_m - crank.crank_radius_m,
            crank.coupler_length_m + crank.crank_radius_m,
        ),
        'crank_joint': ('continuous', None, None),
    }
    if robot.servo is not None:
        joints['servo_joint'] = ('revolute', -robot.servo.max_angle_rad, robot.servo.max_angle_rad)
    return joints


def sample_positions(robot, rng):
    """Joint positions inside the model's limits."""
    positions = {}
    for name, (_, lower, upper) in expected_joints(robot).items():
        low, high = (lower, upper) if lower is not None else (-math.pi, math.pi)
        positions[name] = float(rng.uniform(low, high))
    return positions


def urdf_path(name):
    return urdf_dir() / f'{name}.urdf'


@pytest.mark.parametrize('name', robot_names())
def test_yourdfpy_reads_the_models_joints_and_frames(name):
    robot = load_robot(name)
    model = yourdfpy.URDF.load(str(urdf_path(name)), build_scene_graph=True, load_meshes=False)
    assert model.validate()
    assert model.base_link == 'base_link'
    assert set(model.link_map) == set(FRAMES)
    expected = expected_joints(robot)
    assert set(model.actuated_joint_names) == set(expected)
    for joint_name, (kind, lower, upper) in expected.items():
        joint = model.joint_map[joint_name]
        assert joint.type == kind
        if lower is not None:
            assert (joint.limit.lower, joint.limit.upper) == pytest.approx((lower, upper))
    tree = JointTree.from_urdf(urdf_path(name).read_text(encoding='utf-8'))
    rng = np.random.default_rng(7)
    for _ in range(5):
        positions = sample_positions(robot, rng)
        model.update_cfg(positions)
        for frame in FRAMES:
            np.testing.assert_allclose(
                model.get_transform(frame, 'base_link'), tree.pose(frame, positions), atol=1e-12
            )


@pytest.mark.parametrize('name', robot_names())
def test_mujoco_compiles_with_the_same_joints_limits_and_frames(name):
    robot = load_robot(name)
    spec = mujoco.MjSpec.from_string(urdf_path(name).read_text(encoding='utf-8'))
    spec.compiler.fusestatic = False  # keep the sensor frames as bodies, to check them
    model = spec.compile()  # refused massless moving bodies before they had an inertia
    data = mujoco.MjData(model)
    kinds = {
        mujoco.mjtJoint.mjJNT_HINGE: ('revolute', 'continuous'),
        mujoco.mjtJoint.mjJNT_SLIDE: ('prismatic',),
    }
    expected = expected_joints(robot)
    assert {model.joint(k).name for k in range(model.njnt)} == set(expected)
    for joint_name, (kind, lower, upper) in expected.items():
        joint = model.joint(joint_name)
        assert kind in kinds[int(joint.type[0])]
        assert bool(model.jnt_limited[joint.id]) == (lower is not None)
        if lower is not None:
            assert tuple(joint.range) == pytest.approx((lower, upper))
        body = model.body(int(model.jnt_bodyid[joint.id]))
        assert body.mass[0] > 0.0 and min(body.inertia) > 0.0, body.name

    tree = JointTree.from_urdf(urdf_path(name).read_text(encoding='utf-8'))
    world_from_base = np.eye(4)
    rng = np.random.default_rng(11)
    for _ in range(5):
        positions = sample_positions(robot, rng)
        for joint_name, value in positions.items():
            data.qpos[model.jnt_qposadr[model.joint(joint_name).id]] = value
        mujoco.mj_kinematics(model, data)
        base = model.body('base_link').id
        world_from_base[:3, :3] = data.xmat[base].reshape(3, 3)
        world_from_base[:3, 3] = data.xpos[base]
        for frame in FRAMES:
            body = model.body(frame).id
            pose = np.eye(4)
            pose[:3, :3] = data.xmat[body].reshape(3, 3)
            pose[:3, 3] = data.xpos[body]
            np.testing.assert_allclose(
                np.linalg.inv(world_from_base) @ pose, tree.pose(frame, positions), atol=1e-9
            )
