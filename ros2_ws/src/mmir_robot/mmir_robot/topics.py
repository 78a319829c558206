"""The MMIR backends' topic set: names, message types, frames, QoS, built from plain values.

Both backends publish through :class:`RobotTopics`, so they cannot differ in topic names,
types, frames, covariances or QoS. Nothing here knows where the values come from.

Typical use by a backend node::

    topics = RobotTopics(node, RobotFrames(), ImuNoise(accel_variance_m2_s4=...,
                                                        gyro_variance_rad2_s2=...,
                                                        mag_variance_t2=...))
    # per IMU sample (stamp in integer nanoseconds of the node's time base):
    topics.publish_imu(stamp_ns, accel_m_s2, gyro_rad_s)
    topics.publish_odometry(stamp_ns, odometry.estimate())   # mmir_robot.odometry

Frames: with the robot's URDF, ``publish_joints`` also publishes what robot_state_publisher
would (``mmir_description.state_publisher``): robot_description and /tf_static at once, the
module frames on /tf with the joint states' stamp; ``publish_odometry`` publishes
odom -> base_link on /tf with the odometry's stamp (the same one).

QoS: every topic is reliable, volatile, keep-last; SENSOR_QOS_DEPTH samples for the
streams (a slow reader of a 200 Hz topic can catch up), CAMERA_QOS_DEPTH for the stills,
COMMAND_QOS_DEPTH for the command subscriptions; the frames as robot_state_publisher's.
Every publisher and subscription takes QoS overrides from parameters
(``mmir_common.qos.OVERRIDABLE``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState, MagneticField
from tf2_msgs.msg import TFMessage

from mmir_common.qos import OVERRIDABLE
from mmir_description.state_publisher import TF_QOS, StatePublisher
from mmir_msgs.msg import GaitState

from .geometry import yaw_quaternion
from .odometry import OdometryEstimate

JOINT_NAMES = ('slider_joint', 'servo_joint', 'crank_joint')  # the URDF's movable joints
SENSOR_QOS_DEPTH = 50
CAMERA_QOS_DEPTH = 2
COMMAND_QOS_DEPTH = 10


def time_from_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


@dataclass(frozen=True)
class RobotFrames:
    """Frame ids of the standard topics (REP-105)."""

    odom: str = 'odom'
    base: str = 'base_link'
    imu: str = 'imu_link'
    camera: str = 'camera_optical_frame'  # REP-103 optical frame: z forward, x right, y down


@dataclass(frozen=True)
class ImuNoise:
    """Per-sample variances the IMU and magnetometer messages carry.

    accel_variance_m2_s4 ((m/s^2)^2) and gyro_variance_rad2_s2 ((rad/s)^2) are the
    white-noise variances of one sample (density^2 * sample rate); mag_variance_t2
    (T^2) that of one magnetometer sample. Diagonal, the same on every axis.
    """

    accel_variance_m2_s4: float
    gyro_variance_rad2_s2: float
    mag_variance_t2: float


def imu_message(stamp_ns: int, frame_id: str, accel_m_s2, gyro_rad_s, noise: ImuNoise) -> Imu:
    """sensor_msgs/Imu with accel and gyro, no orientation (covariance[0] = -1, REP-145)."""
    msg = Imu()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frame_id
    msg.orientation_covariance[0] = -1.0
    (msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z) = (
        float(v) for v in gyro_rad_s
    )
    (msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z) = (
        float(v) for v in accel_m_s2
    )
    for i in (0, 4, 8):
        msg.angular_velocity_covariance[i] = noise.gyro_variance_rad2_s2
        msg.linear_acceleration_covariance[i] = noise.accel_variance_m2_s4
    return msg


def magnetic_field_message(
    stamp_ns: int, frame_id: str, field_t, noise: ImuNoise
) -> MagneticField:
    """sensor_msgs/MagneticField in tesla."""
    msg = MagneticField()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frame_id
    msg.magnetic_field.x, msg.magnetic_field.y, msg.magnetic_field.z = (float(v) for v in field_t)
    for i in (0, 4, 8):
        msg.magnetic_field_covariance[i] = noise.mag_variance_t2
    return msg


def odometry_message(stamp_ns: int, frames: RobotFrames, estimate: OdometryEstimate) -> Odometry:
    """nav_msgs/Odometry of base_link in odom; twist in base_link (6x6 covariances, z etc. 0)."""
    msg = Odometry()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frames.odom
    msg.child_frame_id = frames.base
    msg.pose.pose.position.x = estimate.x_m
    msg.pose.pose.position.y = estimate.y_m
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = yaw_quaternion(estimate.yaw_rad)
    pose_cov = np.zeros((6, 6))
    index = [0, 1, 5]  # x, y, yaw among x, y, z, roll, pitch, yaw
    pose_cov[np.ix_(index, index)] = estimate.pose_covariance
    msg.pose.covariance = [float(v) for v in pose_cov.ravel()]
    msg.twist.twist.linear.x = estimate.speed_m_s
    msg.twist.twist.angular.z = estimate.yaw_rate_rad_s
    twist_cov = [0.0] * 36
    twist_cov[0] = estimate.speed_variance
    twist_cov[35] = estimate.yaw_rate_variance
    msg.twist.covariance = twist_cov
    return msg


def transform_message(
    stamp_ns: int, frames: RobotFrames, estimate: OdometryEstimate
) -> TransformStamped:
    """The odom -> base_link transform of an odometry estimate."""
    msg = TransformStamped()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frames.odom
    msg.child_frame_id = frames.base
    msg.transform.translation.x = estimate.x_m
    msg.transform.translation.y = estimate.y_m
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = yaw_quaternion(estimate.yaw_rad)
    return msg


def joint_state_message(
    stamp_ns: int,
    slider_extension_m: float,
    servo_angle_rad: float,
    crank_angle_rad: float,
    crank_rate_rad_s: float,
) -> JointState:
    """sensor_msgs/JointState: slider_joint (m), servo_joint (rad), crank_joint (rad).

    Velocities: only the crank's is known (rad/s); the others are NaN (not measured).
    """
    msg = JointState()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.name = list(JOINT_NAMES)
    msg.position = [float(slider_extension_m), float(servo_angle_rad), float(crank_angle_rad)]
    msg.velocity = [math.nan, math.nan, float(crank_rate_rad_s)]
    return msg


def gait_state_message(
    stamp_ns: int,
    frames: RobotFrames,
    crank_angle_rad: float,
    crank_hz: float,
    slider_extension_m: float,
    servo_angle_rad: float,
    theta_cmd_rad: float,
    contacts: tuple[int, int] = (0, 0),
    friction_force_n: tuple[float, float] = (math.nan, math.nan),
) -> GaitState:
    """mmir_msgs/GaitState; crank angle wrapped to [0, 2 pi).

    contacts: GaitState.STICK..SLIP_SIDEWAYS of module 1 and 2 (STICK when unknown);
    friction_force_n: each module's longitudinal friction (N), NaN when not measured.
    """
    msg = GaitState()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frames.base
    msg.crank_angle_rad = float(crank_angle_rad % (2.0 * math.pi))
    msg.crank_hz = float(crank_hz)
    msg.slider_extension_m = float(slider_extension_m)
    msg.servo_angle_rad = float(servo_angle_rad)
    msg.theta_cmd_rad = float(theta_cmd_rad)
    msg.module1_contact, msg.module2_contact = (int(c) for c in contacts)
    msg.friction_force_n = [float(f) for f in friction_force_n]
    return msg


def camera_info_message(
    stamp_ns: int, frame_id: str, width_px: int, height_px: int, horizontal_fov_rad: float
) -> CameraInfo:
    """sensor_msgs/CameraInfo of an ideal pinhole camera (no distortion, square pixels)."""
    msg = CameraInfo()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frame_id
    msg.width, msg.height = int(width_px), int(height_px)
    focal = 0.5 * width_px / math.tan(0.5 * horizontal_fov_rad)
    cx, cy = 0.5 * (width_px - 1), 0.5 * (height_px - 1)
    msg.distortion_model = 'plumb_bob'
    msg.d = [0.0] * 5
    msg.k = [focal, 0.0, cx, 0.0, focal, cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [focal, 0.0, cx, 0.0, 0.0, focal, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def image_message(stamp_ns: int, frame_id: str, rgb: np.ndarray) -> Image:
    """sensor_msgs/Image rgb8 from an (height, width, 3) uint8 array."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f'image: expected (h, w, 3) uint8, got {rgb.shape} {rgb.dtype}')
    msg = Image()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(rgb.shape[0]), int(rgb.shape[1])
    msg.encoding = 'rgb8'
    msg.is_bigendian = 0
    msg.step = 3 * msg.width
    msg.data = np.ascontiguousarray(rgb).tobytes()
    return msg


class RobotTopics:
    """Publishers of the standard backend topics on a node, fed with plain values.

    Topics (relative names): imu/data_raw, imu/mag, odom, joint_states, gait_state,
    camera/image_raw, camera/camera_info; /tf (odom -> base_link) when publish_tf is true;
    with ``urdf`` (the robot's URDF text) robot_description, /tf_static and the module
    frames on /tf (see the module docstring). Stamps are integer nanoseconds of the node's
    time base.
    """

    def __init__(
        self,
        node,
        frames: RobotFrames,
        noise: ImuNoise,
        publish_tf: bool = True,
        urdf: str | None = None,
    ):
        self.frames = frames
        self.noise = noise
        depth = SENSOR_QOS_DEPTH

        def publisher(msg_type, topic, qos):
            return node.create_publisher(msg_type, topic, qos, qos_overriding_options=OVERRIDABLE)

        self.imu = publisher(Imu, 'imu/data_raw', depth)
        self.mag = publisher(MagneticField, 'imu/mag', depth)
        self.odom = publisher(Odometry, 'odom', depth)
        self.joints = publisher(JointState, 'joint_states', depth)
        self.gait = publisher(GaitState, 'gait_state', depth)
        self.image = publisher(Image, 'camera/image_raw', CAMERA_QOS_DEPTH)
        self.camera_info = publisher(CameraInfo, 'camera/camera_info', CAMERA_QOS_DEPTH)
        self.robot_state = StatePublisher(node, urdf) if urdf is not None else None
        if self.robot_state is not None:
            self.tf = self.robot_state.tf if publish_tf else None
        else:
            self.tf = publisher(TFMessage, '/tf', TF_QOS) if publish_tf else None

    def publish_imu(self, stamp_ns: int, accel_m_s2, gyro_rad_s) -> None:
        """imu/data_raw: specific force (m/s^2) and angular rate (rad/s) in the IMU frame."""
        self.imu.publish(
            imu_message(stamp_ns, self.frames.imu, accel_m_s2, gyro_rad_s, self.noise)
        )

    def publish_mag(self, stamp_ns: int, field_t) -> None:
        """imu/mag: magnetic field (T) in the IMU frame."""
        self.mag.publish(magnetic_field_message(stamp_ns, self.frames.imu, field_t, self.noise))

    def publish_odometry(self, stamp_ns: int, estimate: OdometryEstimate) -> None:
        """Odom (and the odom -> base_link transform on /tf with publish_tf)."""
        self.odom.publish(odometry_message(stamp_ns, self.frames, estimate))
        if self.tf is not None:
            self.tf.publish(
                TFMessage(transforms=[transform_message(stamp_ns, self.frames, estimate)])
            )

    def publish_joints(
        self,
        stamp_ns: int,
        slider_extension_m: float,
        servo_angle_rad: float,
        crank_angle_rad: float,
        crank_rate_rad_s: float,
    ) -> None:
        """joint_states (see joint_state_message); the module frames on /tf with a URDF."""
        msg = joint_state_message(
            stamp_ns, slider_extension_m, servo_angle_rad, crank_angle_rad, crank_rate_rad_s
        )
        self.joints.publish(msg)
        if self.robot_state is not None:
            self.robot_state.publish_joint_state(msg)

    def publish_gait_state(self, stamp_ns: int, **values) -> None:
        """gait_state; keyword arguments as gait_state_message takes them."""
        self.gait.publish(gait_state_message(stamp_ns, self.frames, **values))

    def publish_camera(self, stamp_ns: int, rgb: np.ndarray, horizontal_fov_rad: float) -> None:
        """camera/image_raw (rgb8) and the matching camera/camera_info, same stamp."""
        self.image.publish(image_message(stamp_ns, self.frames.camera, rgb))
        self.camera_info.publish(
            camera_info_message(
                stamp_ns, self.frames.camera, rgb.shape[1], rgb.shape[0], horizontal_fov_rad
            )
        )
