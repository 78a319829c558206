"""Generate the robot's URDF from its parameter file, so the two cannot drift apart.

The URDF follows the dynamic model's kinematics (mmir_sim.model.kernel): the
slider axis is fixed in the motor module and passes through the electronics
module's centre, where the servo axis is; ``r1 = r2 + K(psi) e(phi2)``,
``phi1 = phi2 + theta``. So the tree is::

    base_link (electronics module, on the floor plane)
      servo_joint   revolute about -z: position theta (rad, positive = left turn)
        slider_link
          slider_joint  prismatic along -x: position K = distance between module centres (m)
            motor_module_link (motor module)
              crank_joint  continuous about z: position psi (rad, 0 = full extension)
                crank_link
      imu_joint, camera_joint  fixed, from the sensor mounts -> imu_link, camera_link
        camera_optical_joint  fixed -> camera_optical_frame (REP-103 optical frame:
                              z forward, x right, y down; the camera topics' frame)

Module boxes have the modules' dimensions (visual and collision), their origin
raised by half the height; inertias are a uniform box's of the module's mass: the
modules are the robot's real bodies and carry its whole mass, as in the dynamic
model. slider_link and crank_link are kinematic stand-ins: the paper treats the
slider-crank as massless (its mass is in the modules), so each gets a token
STAND_IN_MASS_KG (1 g, 0.5 % of an mmir_v2 module) with the inertia of a uniform
sphere of STAND_IN_RADIUS_M, only so that simulators accept them (MuJoCo refuses
moving bodies without mass, Gazebo drops massless links). Sensor frames are fixed
and carry no inertia. Joint limits come from the servo (angle, speed, torque), the
slider-crank (K between l - r and l + r) and the DC motor (crank torque and speed),
where the robot has them.

Run ``generate_urdf --robot mmir_v2`` to print the URDF, ``--out FILE`` to write it,
``--check FILE`` to exit non-zero if FILE differs from what the data gives.
"""

from __future__ import annotations

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from .generated import emit
from .params import ModuleSpec, ParameterError, RobotSpec, load_robot

STAND_IN_MASS_KG = 0.001  # token mass of a kinematic stand-in link (slider_link, crank_link)
STAND_IN_RADIUS_M = 0.005  # radius of the uniform sphere whose inertia a stand-in gets
CAMERA_OPTICAL_FRAME = 'camera_optical_frame'
# camera_link (x forward, y left, z up) -> optical frame (z forward, x right, y down), REP-103.
OPTICAL_RPY_RAD = (-0.5 * math.pi, 0.0, -0.5 * math.pi)


def _fmt(value: float) -> str:
    text = f'{value:.9g}'
    return '0' if text == '-0' else text


def _vec(values) -> str:
    return ' '.join(_fmt(v) for v in values)


def _box_inertia(module: ModuleSpec) -> dict[str, str]:
    m, lx, wy, hz = module.mass_kg, module.length_m, module.width_m, module.height_m
    return {
        'ixx': _fmt(m * (wy**2 + hz**2) / 12.0),
        'ixy': '0',
        'ixz': '0',
        'iyy': _fmt(m * (lx**2 + hz**2) / 12.0),
        'iyz': '0',
        'izz': _fmt(m * (lx**2 + wy**2) / 12.0),
    }


def _module_link(robot_el: ET.Element, name: str, module: ModuleSpec) -> None:
    link = ET.SubElement(robot_el, 'link', name=name)
    origin = {'xyz': _vec((0.0, 0.0, 0.5 * module.height_m)), 'rpy': '0 0 0'}
    size = _vec((module.length_m, module.width_m, module.height_m))
    for tag in ('visual', 'collision'):
        element = ET.SubElement(link, tag)
        ET.SubElement(element, 'origin', **origin)
        geometry = ET.SubElement(element, 'geometry')
        ET.SubElement(geometry, 'box', size=size)
    inertial = ET.SubElement(link, 'inertial')
    ET.SubElement(inertial, 'origin', **origin)
    ET.SubElement(inertial, 'mass', value=_fmt(module.mass_kg))
    ET.SubElement(inertial, 'inertia', **_box_inertia(module))


def _stand_in_link(robot_el: ET.Element, name: str) -> None:
    link = ET.SubElement(robot_el, 'link', name=name)
    inertial = ET.SubElement(link, 'inertial')
    ET.SubElement(inertial, 'origin', xyz='0 0 0', rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value=_fmt(STAND_IN_MASS_KG))
    moment = _fmt(0.4 * STAND_IN_MASS_KG * STAND_IN_RADIUS_M**2)
    ET.SubElement(
        inertial, 'inertia', ixx=moment, ixy='0', ixz='0', iyy=moment, iyz='0', izz=moment
    )


def _joint(
    robot_el: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz=(0.0, 0.0, 0.0),
    rpy=(0.0, 0.0, 0.0),
    axis=None,
    limit=None,
) -> None:
    joint = ET.SubElement(robot_el, 'joint', name=name, type=kind)
    ET.SubElement(joint, 'origin', xyz=_vec(xyz), rpy=_vec(rpy))
    ET.SubElement(joint, 'parent', link=parent)
    ET.SubElement(joint, 'child', link=child)
    if axis is not None:
        ET.SubElement(joint, 'axis', xyz=_vec(axis))
    if limit is not None:
        ET.SubElement(joint, 'limit', **{k: _fmt(v) for k, v in limit.items()})


def robot_urdf(robot: RobotSpec) -> str:
    """The URDF (XML text, ending in a newline) of a robot's parameter data."""
    root = ET.Element('robot', name=robot.name)
    root.append(
        ET.Comment(
            f' Generated by mmir_description.urdf from {Path(robot.source).name}'
            ': do not edit, run generate_urdf. '
        )
    )
    crank = robot.slider_crank
    _module_link(root, 'base_link', robot.electronics)
    _stand_in_link(root, 'slider_link')
    _module_link(root, 'motor_module_link', robot.motor)
    _stand_in_link(root, 'crank_link')
    if robot.servo is not None:
        _joint(
            root,
            'servo_joint',
            'revolute',
            'base_link',
            'slider_link',
            axis=(0, 0, -1),
            limit={
                'lower': -robot.servo.max_angle_rad,
                'upper': robot.servo.max_angle_rad,
                'effort': robot.servo.torque_N_m,
                'velocity': robot.servo.max_speed_rad_s,
            },
        )
    else:
        _joint(root, 'servo_joint', 'fixed', 'base_link', 'slider_link')
    motor = robot.dc_motor
    slider_limit = {
        'lower': crank.coupler_length_m - crank.crank_radius_m,
        'upper': crank.coupler_length_m + crank.crank_radius_m,
        # Force at the slider of the motor's stall torque on the crank radius
        # (0: unknown, the robot has no DC motor data).
        'effort': motor.stall_torque_N_m / crank.crank_radius_m if motor else 0.0,
        # Peak slider speed: crank radius times the crank's fastest rate.
        'velocity': crank.crank_radius_m * 2.0 * math.pi * crank.max_crank_hz,
    }
    _joint(
        root,
        'slider_joint',
        'prismatic',
        'slider_link',
        'motor_module_link',
        axis=(-1, 0, 0),
        limit=slider_limit,
    )
    _joint(
        root,
        'crank_joint',
        'continuous',
        'motor_module_link',
        'crank_link',
        axis=(0, 0, 1),
        limit={'effort': motor.stall_torque_N_m, 'velocity': motor.no_load_speed_rad_s}
        if motor
        else None,
    )
    for mount in (robot.imu, robot.camera):
        ET.SubElement(root, 'link', name=mount.frame_id)
        _joint(
            root,
            mount.frame_id.removesuffix('_link') + '_joint',
            'fixed',
            'base_link',
            mount.frame_id,
            xyz=mount.xyz_m,
            rpy=mount.rpy_rad,
        )
    ET.SubElement(root, 'link', name=CAMERA_OPTICAL_FRAME)
    _joint(
        root,
        'camera_optical_joint',
        'fixed',
        robot.camera.frame_id,
        CAMERA_OPTICAL_FRAME,
        rpy=OPTICAL_RPY_RAD,
    )
    ET.indent(root, space='  ')
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding='unicode') + '\n'


def urdf_dir() -> Path:
    """The folder of the generated URDF files (installed share, else the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory('mmir_description')) / 'urdf'
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - ament index absent or package not installed
        pass
    return Path(__file__).resolve().parent.parent / 'urdf'


def main(argv=None) -> int:
    """Command line: print, write or check a robot's URDF."""
    parser = argparse.ArgumentParser(prog='generate_urdf', description=__doc__.split('\n')[0])
    parser.add_argument('--robot', default='mmir_v2', help='robot name or YAML path')
    group = parser.add_mutually_exclusive_group()
    group.add_argument('--out', help='write the URDF to this file')
    group.add_argument('--check', help='exit 1 if this URDF file differs from the data')
    args = parser.parse_args(argv)
    try:
        text = robot_urdf(load_robot(args.robot))
    except ParameterError as error:
        print(f'generate_urdf: error: {error}', file=sys.stderr)
        return 2
    return emit(
        'generate_urdf',
        text,
        args.out,
        args.check,
        f'{args.robot} data',
        f'generate_urdf --robot {args.robot} --out {args.check}',
    )


if __name__ == '__main__':
    sys.exit(main())
