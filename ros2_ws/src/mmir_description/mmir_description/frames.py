"""The transforms robot_state_publisher publishes for a URDF, computed without ROS.

``JointTree.from_urdf(text)`` reads the joints of a URDF; then

- ``static_transforms()``: one transform per fixed joint, parent -> child (for /tf_static);
- ``moving_transforms(positions)``: one per revolute, continuous or prismatic joint named in
  ``positions`` (rad or m, as in sensor_msgs/JointState), parent -> child (for /tf);
- ``pose(frame, positions)``: the 4x4 pose of any frame in the root frame (for checks and
  for consumers that want a chain without a TF listener).

A transform maps child coordinates into the parent's: ``p_parent = R p_child + t`` with R
the joint origin's rotation (URDF ``rpy``: roll about x, pitch about y, yaw about z, fixed
axes) times the joint's motion (rotation by q about ``axis``, or translation q along it).

Written here because robot_state_publisher (C++, urdfdom and KDL) is not available without a
full ROS install, and the URDF parsers on PyPI bring mesh and scene libraries a robot computer
does not need; the rotations are a few lines of unit-quaternion algebra in numpy (the driver's
computer installs no scipy). Mimic joints and floating/planar joints are not used by the
MMIR URDF and are rejected.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

MOVING_TYPES = ('revolute', 'continuous', 'prismatic')


def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of quaternions (x, y, z, w): the rotation b, then a."""
    (ax, ay, az, aw), (bx, by, bz, bw) = a, b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def axis_angle_quaternion(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """(x, y, z, w) of a rotation by angle_rad about the unit vector axis."""
    return np.array([*(np.asarray(axis) * np.sin(0.5 * angle_rad)), np.cos(0.5 * angle_rad)])


def rpy_quaternion(rpy: tuple[float, float, float]) -> np.ndarray:
    """(x, y, z, w) of URDF rpy: roll about x, then pitch about y, then yaw about z (fixed)."""
    roll, pitch, yaw = rpy
    return quaternion_product(
        axis_angle_quaternion((0.0, 0.0, 1.0), yaw),
        quaternion_product(
            axis_angle_quaternion((0.0, 1.0, 0.0), pitch),
            axis_angle_quaternion((1.0, 0.0, 0.0), roll),
        ),
    )


def quaternion_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


class UrdfError(ValueError):
    """The URDF cannot be read as a tree of supported joints."""


@dataclass(frozen=True)
class Transform:
    """A parent -> child transform: translation (m) and rotation quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]

    def matrix(self) -> np.ndarray:
        """4x4 homogeneous matrix mapping child coordinates to the parent's."""
        out = np.eye(4)
        out[:3, :3] = quaternion_matrix(self.rotation)
        out[:3, 3] = self.translation
        return out


@dataclass(frozen=True)
class Joint:
    """One URDF joint: kind, frames, origin (m, rad) and unit axis."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]

    def transform(self, position: float = 0.0) -> Transform:
        """Parent -> child at joint position (rad or m; ignored for a fixed joint)."""
        rotation = rpy_quaternion(self.rpy)
        translation = np.array(self.xyz, dtype=float)
        axis = np.array(self.axis, dtype=float)
        if self.kind in ('revolute', 'continuous'):
            rotation = quaternion_product(rotation, axis_angle_quaternion(axis, position))
        elif self.kind == 'prismatic':
            translation = translation + quaternion_matrix(rotation) @ (axis * position)
        if rotation[3] < 0.0:  # -q is the same rotation: keep w >= 0
            rotation = -rotation
        return Transform(
            self.parent,
            self.child,
            tuple(float(v) for v in translation),
            tuple(float(v) for v in rotation),
        )


def _floats(text: str | None, default: tuple[float, ...], where: str) -> tuple[float, ...]:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        raise UrdfError(f'{where}: not numbers: {text!r}') from None
    if len(values) != len(default):
        raise UrdfError(f'{where}: expected {len(default)} numbers, got {text!r}')
    return values


class JointTree:
    """The joints of a URDF, by name, with the root link (see the module docstring)."""

    def __init__(self, joints: list[Joint]):
        self.joints = {joint.name: joint for joint in joints}
        self._by_child = {joint.child: joint for joint in joints}
        roots = {joint.parent for joint in joints} - set(self._by_child)
        if len(roots) != 1:
            raise UrdfError(f'expected one root link, found {sorted(roots) or "none"}')
        self.root = roots.pop()

    @classmethod
    def from_urdf(cls, text: str) -> JointTree:
        """Parse URDF XML text; raises UrdfError naming the joint of anything unsupported."""
        try:
            robot = ET.fromstring(text)
        except ET.ParseError as error:
            raise UrdfError(f'not XML: {error}') from None
        joints = []
        for element in robot.findall('joint'):
            name = element.get('name', '')
            kind = element.get('type', '')
            if kind not in ('fixed', *MOVING_TYPES):
                raise UrdfError(f'joint {name}: type {kind!r} is not supported')
            if element.find('mimic') is not None:
                raise UrdfError(f'joint {name}: mimic joints are not supported')
            parent, child = element.find('parent'), element.find('child')
            if parent is None or child is None:
                raise UrdfError(f'joint {name}: needs a parent and a child link')
            origin = element.find('origin')
            axis = element.find('axis')
            axis_xyz = np.array(
                _floats(
                    None if axis is None else axis.get('xyz'),
                    (1.0, 0.0, 0.0),
                    f'joint {name} axis',
                )
            )
            if kind != 'fixed' and not np.linalg.norm(axis_xyz) > 0.0:
                raise UrdfError(f'joint {name}: axis is zero')
            joints.append(
                Joint(
                    name,
                    kind,
                    parent.get('link', ''),
                    child.get('link', ''),
                    _floats(
                        None if origin is None else origin.get('xyz'),
                        (0.0, 0.0, 0.0),
                        f'joint {name} origin xyz',
                    ),
                    _floats(
                        None if origin is None else origin.get('rpy'),
                        (0.0, 0.0, 0.0),
                        f'joint {name} origin rpy',
                    ),
                    tuple(float(v) for v in axis_xyz / (np.linalg.norm(axis_xyz) or 1.0)),
                )
            )
        return cls(joints)

    def static_transforms(self) -> list[Transform]:
        """Every fixed joint's transform, in URDF order (robot_state_publisher's /tf_static)."""
        return [j.transform() for j in self.joints.values() if j.kind == 'fixed']

    def moving_transforms(self, positions: Mapping[str, float]) -> list[Transform]:
        """The moving joints named in positions, at those positions (rad, m), for /tf."""
        return [
            j.transform(float(positions[name]))
            for name, j in self.joints.items()
            if j.kind in MOVING_TYPES and name in positions
        ]

    def pose(self, frame: str, positions: Mapping[str, float] | None = None) -> np.ndarray:
        """4x4 pose of ``frame`` in the root link; moving joints not given are at 0."""
        positions = positions or {}
        pose = np.eye(4)
        while frame != self.root:
            joint = self._by_child.get(frame)
            if joint is None:
                raise UrdfError(f'no frame {frame!r} in the URDF')
            pose = joint.transform(float(positions.get(joint.name, 0.0))).matrix() @ pose
            frame = joint.parent
        return pose

    def frames(self) -> list[str]:
        """Every link: the root, then each joint's child."""
        return [self.root, *self._by_child]
