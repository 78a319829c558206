"""The MMIR backends' standard topics, built and published from plain values.

Backend-neutral: the simulator node and the hardware driver both publish through
:class:`RobotTopics`, so the two cannot differ in topic names, types, frames or
covariances. Nothing here knows where the values come from.

Typical use by a backend node::

    topics = RobotTopics(node, RobotFrames(), ImuNoise(accel_variance_m2_s4=...,
                                                        gyro_variance_rad2_s2=...,
                                                        mag_variance_t2=...))
    odometry = CrankOdometry(frequencies_hz, speeds_m_s)   # from the speed-frequency curve
    # per IMU sample (stamp in integer nanoseconds of the node's time base):
    topics.publish_imu(stamp_ns, accel_m_s2, gyro_rad_s)
    odometry.update(dt_s, crank_angle_rad, gyro_rad_s[2])
    topics.publish_odometry(stamp_ns, odometry.estimate())

Odometry meaning (the same on every backend): dead reckoning of base_link in the
odom frame. Distance comes from crank cycles: each cycle advances the robot by the
distance per cycle of the model's speed-frequency curve for the surface,
speed(f) / f at the current crank frequency f; heading is the integral of the
gyro's z rate. Position advances along the heading (midpoint rule). It knows
nothing of slip beyond what the curve holds, so it drifts; the covariances say so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState, MagneticField

from mmir_msgs.msg import GaitState

try:  # tf2_msgs is on a full ROS install, not among the PyPI wheels of the default environment
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None

JOINT_NAMES = ('slider_joint', 'servo_joint', 'crank_joint')


def time_from_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time from integer nanoseconds."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by yaw_rad about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad))


def wrap_angle(angle_rad: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class RobotFrames:
    """Frame ids of the standard topics (REP-105)."""

    odom: str = 'odom'
    base: str = 'base_link'
    imu: str = 'imu_link'
    camera: str = 'camera_link'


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


@dataclass(frozen=True)
class OdometryEstimate:
    """A dead-reckoned planar pose and velocity of base_link in odom.

    x_m, y_m, yaw_rad; speed_m_s forward along base_link x; yaw_rate_rad_s;
    pose_covariance (3, 3) over (x, y, yaw) in m^2, m rad, rad^2;
    speed_variance (m/s)^2; yaw_rate_variance (rad/s)^2.
    """

    x_m: float
    y_m: float
    yaw_rad: float
    speed_m_s: float
    yaw_rate_rad_s: float
    pose_covariance: np.ndarray
    speed_variance: float
    yaw_rate_variance: float


class CrankOdometry:
    """Dead reckoning from crank cycles and the gyro (the meaning of ``odom``; module docstring).

    frequencies_hz / speeds_m_s: the speed-frequency curve of the robot on the surface
    (average forward speed, m/s, at each crank frequency, Hz; rising frequencies from 0).
    distance_stddev_fraction: relative standard deviation of the distance per cycle
    (slip the curve does not know), used for the covariances; gyro_variance_rad2_s2: the
    variance of one gyro sample.
    """

    def __init__(self, frequencies_hz, speeds_m_s, distance_stddev_fraction: float = 0.1,
                 gyro_variance_rad2_s2: float = 0.0,
                 initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        freq = np.asarray(frequencies_hz, dtype=float)
        speed = np.asarray(speeds_m_s, dtype=float)
        if freq.ndim != 1 or freq.shape != speed.shape or freq.size < 2 or freq[0] != 0.0:
            raise ValueError('speed-frequency curve: need matching 1-D arrays from 0 Hz')
        per_cycle = np.empty_like(freq)
        per_cycle[1:] = speed[1:] / freq[1:]
        per_cycle[0] = per_cycle[1]  # the limit at 0 Hz: the first point's distance per cycle
        self._freq, self._per_cycle = freq, per_cycle
        self.distance_stddev_fraction = float(distance_stddev_fraction)
        self.gyro_variance = float(gyro_variance_rad2_s2)
        self.x, self.y, self.yaw = (float(v) for v in initial_pose)
        self.speed = 0.0
        self.yaw_rate = 0.0
        self._speed_variance = 0.0
        self.covariance = np.zeros((3, 3))
        self._last_crank = None

    def distance_per_cycle_m(self, crank_hz: float) -> float:
        """Forward distance of one crank cycle at this frequency (m)."""
        return float(np.interp(crank_hz, self._freq, self._per_cycle))

    def update(self, dt_s: float, crank_angle_rad: float, yaw_rate_rad_s: float) -> None:
        """Advance by one sample: dt_s (s) since the last, crank angle (rad, any wrap), gyro z.

        The first call only records the crank angle. Crank increments are taken modulo
        2 pi into [-pi, pi), so samples must come faster than half a crank cycle.
        """
        if not (dt_s > 0.0 and math.isfinite(dt_s) and math.isfinite(crank_angle_rad)
                and math.isfinite(yaw_rate_rad_s)):
            return
        if self._last_crank is None:
            self._last_crank = crank_angle_rad
            return
        cycles = wrap_angle(crank_angle_rad - self._last_crank) / (2.0 * math.pi)
        self._last_crank = crank_angle_rad
        crank_hz = abs(cycles) / dt_s
        distance = cycles * self.distance_per_cycle_m(crank_hz)
        yaw_mid = self.yaw + 0.5 * yaw_rate_rad_s * dt_s
        cos, sin = math.cos(yaw_mid), math.sin(yaw_mid)
        self._propagate(-distance * sin, distance * cos, cos, sin,
                        (self.distance_stddev_fraction * distance) ** 2,
                        self.gyro_variance * dt_s ** 2)
        self.x += distance * cos
        self.y += distance * sin
        self.yaw = wrap_angle(self.yaw + yaw_rate_rad_s * dt_s)
        self.speed = distance / dt_s
        self.yaw_rate = yaw_rate_rad_s
        self._speed_variance = (self.distance_stddev_fraction * self.speed) ** 2

    def _propagate(self, a: float, b: float, cos: float, sin: float, distance_var: float,
                   yaw_var: float) -> None:
        """P <- J P J^T + Q, J = [[1, 0, a], [0, 1, b], [0, 0, 1]] (plain floats: 200 Hz)."""
        (pxx, pxy, pxt), (_, pyy, pyt), (_, _, ptt) = self.covariance.tolist()
        xt = pxt + a * ptt
        yt = pyt + b * ptt
        xx = pxx + 2.0 * a * pxt + a * a * ptt + distance_var * cos * cos
        xy = pxy + a * pyt + b * pxt + a * b * ptt + distance_var * cos * sin
        yy = pyy + 2.0 * b * pyt + b * b * ptt + distance_var * sin * sin
        tt = ptt + yaw_var
        self.covariance = np.array([[xx, xy, xt], [xy, yy, yt], [xt, yt, tt]])

    def skip_gap(self) -> None:
        """Forget the last crank angle after a gap in the samples (a lost link, a new session).

        The next update only records the crank angle, as the first one does: the crank's
        motion during the gap is unknown and not added (the covariance does not say so).
        """
        self._last_crank = None

    def estimate(self) -> OdometryEstimate:
        """The current estimate."""
        return OdometryEstimate(self.x, self.y, self.yaw, self.speed, self.yaw_rate,
                                self.covariance.copy(), self._speed_variance,
                                self.gyro_variance)


def imu_message(stamp_ns: int, frame_id: str, accel_m_s2, gyro_rad_s, noise: ImuNoise) -> Imu:
    """sensor_msgs/Imu with accel and gyro, no orientation (covariance[0] = -1, REP-145)."""
    msg = Imu()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = frame_id
    msg.orientation_covariance[0] = -1.0
    (msg.angular_velocity.x, msg.angular_velocity.y,
     msg.angular_velocity.z) = (float(v) for v in gyro_rad_s)
    (msg.linear_acceleration.x, msg.linear_acceleration.y,
     msg.linear_acceleration.z) = (float(v) for v in accel_m_s2)
    for i in (0, 4, 8):
        msg.angular_velocity_covariance[i] = noise.gyro_variance_rad2_s2
        msg.linear_acceleration_covariance[i] = noise.accel_variance_m2_s4
    return msg


def magnetic_field_message(stamp_ns: int, frame_id: str, field_t,
                           noise: ImuNoise) -> MagneticField:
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


def transform_message(stamp_ns: int, frames: RobotFrames,
                      estimate: OdometryEstimate) -> TransformStamped:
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


def joint_state_message(stamp_ns: int, slider_extension_m: float, servo_angle_rad: float,
                        crank_angle_rad: float, crank_rate_rad_s: float) -> JointState:
    """sensor_msgs/JointState: slider_joint (m), servo_joint (rad), crank_joint (rad).

    Velocities: only the crank's is known (rad/s); the others are NaN (not measured).
    """
    msg = JointState()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.name = list(JOINT_NAMES)
    msg.position = [float(slider_extension_m), float(servo_angle_rad), float(crank_angle_rad)]
    msg.velocity = [math.nan, math.nan, float(crank_rate_rad_s)]
    return msg


def gait_state_message(stamp_ns: int, frames: RobotFrames, crank_angle_rad: float,
                       crank_hz: float, slider_extension_m: float, servo_angle_rad: float,
                       theta_cmd_rad: float, contacts: tuple[int, int] = (0, 0),
                       friction_force_n: tuple[float, float] = (math.nan, math.nan)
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


def camera_info_message(stamp_ns: int, frame_id: str, width_px: int, height_px: int,
                        horizontal_fov_rad: float) -> CameraInfo:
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
    camera/image_raw, camera/camera_info; /tf (odom -> base_link) when tf2_msgs is
    installed and publish_tf is true. Stamps are integer nanoseconds of the node's time base.
    qos_depth: history of the reliable publishers (deep enough for a slow reader to catch up
    on 200 Hz topics; camera topics keep 2).
    """

    def __init__(self, node, frames: RobotFrames, noise: ImuNoise, qos_depth: int = 50,
                 publish_tf: bool = True):
        self.frames = frames
        self.noise = noise
        self.imu = node.create_publisher(Imu, 'imu/data_raw', qos_depth)
        self.mag = node.create_publisher(MagneticField, 'imu/mag', qos_depth)
        self.odom = node.create_publisher(Odometry, 'odom', qos_depth)
        self.joints = node.create_publisher(JointState, 'joint_states', qos_depth)
        self.gait = node.create_publisher(GaitState, 'gait_state', qos_depth)
        self.image = node.create_publisher(Image, 'camera/image_raw', 2)
        self.camera_info = node.create_publisher(CameraInfo, 'camera/camera_info', 2)
        self.tf = (node.create_publisher(TFMessage, '/tf', qos_depth)
                   if publish_tf and TFMessage is not None else None)

    def publish_imu(self, stamp_ns: int, accel_m_s2, gyro_rad_s) -> None:
        """imu/data_raw: specific force (m/s^2) and angular rate (rad/s) in the IMU frame."""
        self.imu.publish(imu_message(stamp_ns, self.frames.imu, accel_m_s2, gyro_rad_s,
                                     self.noise))

    def publish_mag(self, stamp_ns: int, field_t) -> None:
        """imu/mag: magnetic field (T) in the IMU frame."""
        self.mag.publish(magnetic_field_message(stamp_ns, self.frames.imu, field_t, self.noise))

    def publish_odometry(self, stamp_ns: int, estimate: OdometryEstimate) -> None:
        """Odom (and the odom -> base_link transform on /tf when available)."""
        self.odom.publish(odometry_message(stamp_ns, self.frames, estimate))
        if self.tf is not None:
            self.tf.publish(TFMessage(transforms=[transform_message(stamp_ns, self.frames,
                                                                    estimate)]))

    def publish_joints(self, stamp_ns: int, slider_extension_m: float, servo_angle_rad: float,
                       crank_angle_rad: float, crank_rate_rad_s: float) -> None:
        """joint_states (see joint_state_message)."""
        self.joints.publish(joint_state_message(stamp_ns, slider_extension_m, servo_angle_rad,
                                                crank_angle_rad, crank_rate_rad_s))

    def publish_gait_state(self, stamp_ns: int, **values) -> None:
        """gait_state; keyword arguments as gait_state_message takes them."""
        self.gait.publish(gait_state_message(stamp_ns, self.frames, **values))

    def publish_camera(self, stamp_ns: int, rgb: np.ndarray, horizontal_fov_rad: float) -> None:
        """camera/image_raw (rgb8) and the matching camera/camera_info, same stamp."""
        self.image.publish(image_message(stamp_ns, self.frames.camera, rgb))
        self.camera_info.publish(camera_info_message(stamp_ns, self.frames.camera,
                                                     rgb.shape[1], rgb.shape[0],
                                                     horizontal_fov_rad))

