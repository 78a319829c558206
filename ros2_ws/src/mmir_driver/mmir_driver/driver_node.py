"""The MMIR hardware driver node: the robot's MCU over UDP or serial, as the standard topics.

Subscribes gait_command (mmir_msgs/GaitCommand) and cmd_vel (geometry_msgs/Twist,
or TwistStamped with cmd_vel_stamped), mapped exactly as the simulator maps them
(``mmir_sim.commanding``); publishes the standard backend topics through
``mmir_sim.robot_topics.RobotTopics`` (imu/data_raw, imu/mag, odom, joint_states,
gait_state, camera/image_raw, camera/camera_info, /tf), plus link_status
(mmir_msgs/LinkStatus) and /diagnostics. The link itself is
:class:`mmir_driver.link.DriverLink`, run by a thread that waits on the transport.
Parameters: :mod:`mmir_driver.driver_settings` and README.md.
"""

from __future__ import annotations

import io
import math
import select
import statistics
import sys
import threading
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.node import Node

from mmir_common.node_runner import declare_parameters, run_node
from mmir_msgs.msg import GaitCommand, LinkStatus

from .driver_settings import PARAMETERS, SettingsError, validate
from .keys import (
    TEST_KEY,
    TEST_KEY_WARNING,
    PskError,
    is_loopback_host,
    key_file_too_open,
    key_id,
    load_psk,
)
from .link import DriverLink, LinkChange, LinkEvent, StillEvent, TelemetryEvent
from .protocol import ImageEncoding, Reason
from .timebase import McuClock, RateDivider
from .transport import SerialTransport, UdpTransport

TWO_PI = 2.0 * math.pi
MAX_WAIT_S = 0.05  # the link thread wakes at least this often


class DriverNode(Node):
    """Runs a DriverLink over a transport and publishes what the robot reports."""

    def __init__(self):
        super().__init__('driver_node')
        from mmir_description.params import load_robot
        from mmir_sim.commanding import CommandMapper
        from mmir_sim.model import ModelParameters
        from mmir_sim.robot_topics import CrankOdometry, ImuNoise, RobotFrames, RobotTopics
        from mmir_sim.sensors import rotation_from_rpy

        v = validate(declare_parameters(self, PARAMETERS))
        self.values = v
        robot = load_robot(v['robot'])
        model = ModelParameters.load(v['robot'], v['surface'])
        self.crank_radius_m = model.crank_radius_m
        self.coupler_length_m = model.coupler_length_m
        self.camera_fov_rad = math.radians(robot.camera.horizontal_fov_deg)
        self.mapper = CommandMapper(model, (), self._report_command)
        self.frames = RobotFrames(
            v['odom_frame_id'], v['base_frame_id'], v['imu_frame_id'], v['camera_frame_id']
        )
        rate = float(v['telemetry_rate_hz'])
        gyro_variance = v['gyro_noise_density'] ** 2 * rate
        noise = ImuNoise(v['accel_noise_density'] ** 2 * rate, gyro_variance, v['mag_noise'] ** 2)
        self.topics = RobotTopics(self, self.frames, noise, publish_tf=v['publish_tf'])
        self.odometry = CrankOdometry(
            self.mapper.speed_map.frequencies_hz,
            self.mapper.speed_map.speeds_m_s,
            v['odom_distance_stddev_fraction'],
            gyro_variance,
        )
        self._imu_to_body = rotation_from_rpy(*robot.imu.rpy_rad)
        self.status_pub = self.create_publisher(LinkStatus, 'link_status', 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)

        self.transport = self._open_transport(v)
        psk = self._load_key(v, self._is_loopback(v))
        self.link = DriverLink(psk, v['link_config'], command_timeout_s=v['command_timeout_s'])
        self.clock_sync = McuClock()
        self._mag_divider = RateDivider(v['mag_rate_hz'])
        self._state_divider = RateDivider(v['state_rate_hz'])
        self._last_mcu_s: float | None = None  # MCU time of the last telemetry, s
        self._sample_period_s = 1.0 / rate
        self._state_crank: tuple[float, float] | None = None  # (mcu time s, crank angle)
        self._crank_rate = 0.0
        self._lock = threading.Lock()
        self._running = True

        self.create_subscription(GaitCommand, 'gait_command', self._on_gait_command, 10)
        twist_type = TwistStamped if v['cmd_vel_stamped'] else Twist
        self.create_subscription(twist_type, 'cmd_vel', self._on_cmd_vel, 10)
        self.create_timer(1.0 / v['status_rate_hz'], self._publish_status)
        self.create_timer(1.0, self._publish_diagnostics)
        self._thread = threading.Thread(target=self._run_link, name='mcu_link', daemon=True)
        self._thread.start()
        local = getattr(self.transport, 'local_address', None)
        self.get_logger().info(
            f'ready: {self.transport.description}'
            + (f' from local port {local[1]}' if local else '')
            + f', robot {robot.name} on {model.surface}, telemetry {rate:g} Hz'
        )

    # ------------------------------------------------------------------ set-up

    @staticmethod
    def _is_loopback(v: dict) -> bool:
        if v['transport'] == 'udp':
            return is_loopback_host(v['robot_host'])
        return v['serial_port'].startswith('/dev/pts/')

    def _open_transport(self, v: dict):
        try:
            if v['transport'] == 'udp':
                local_host = '127.0.0.1' if is_loopback_host(v['robot_host']) else '0.0.0.0'
                return UdpTransport(
                    v['robot_host'], v['robot_port'], local_host, local_port=v['local_port']
                )
            return SerialTransport(v['serial_port'], v['serial_baud'])
        except (OSError, ValueError) as err:  # serial.SerialException is an OSError
            raise SettingsError(f'cannot open the {v["transport"]} link: {err}') from None

    def _load_key(self, v: dict, loopback: bool) -> bytes:
        path = v['psk_file']
        if not path:
            if not loopback:
                raise SettingsError(
                    'parameter psk_file: required for a robot that is not on loopback '
                    '(the public test key is only for the MCU emulator)'
                )
            self.get_logger().warning(TEST_KEY_WARNING)
            return TEST_KEY
        try:
            psk = load_psk(path)
        except PskError as err:
            raise SettingsError(f'parameter psk_file: {err}') from None
        if key_file_too_open(path):
            self.get_logger().warning(f'key file {path} is readable by others: chmod 600 it')
        self.get_logger().info(f'key {key_id(psk)} from {path}')
        return psk

    # ------------------------------------------------------------------ commands

    def _report_command(self, key: str, text: str):
        self.get_logger().warning(text)

    def _held_theta(self) -> float:
        command = self.link.active_command
        return command.theta_rad if command is not None else 0.0

    def _command(self, command: tuple[float, float] | None, enable: bool):
        if command is None:
            return
        crank_hz, theta_rad = command
        with self._lock:
            now = time.monotonic()
            try:
                frames = self.link.send_command(crank_hz, theta_rad, enable, now)
            except ValueError as err:  # beyond the protocol's limits (a robot file beyond 6 Hz)
                self.get_logger().warning(f'command not sent: {err}', throttle_duration_sec=2.0)
                return
            dropped = not frames
            for frame in frames:
                self.transport.send(frame)
        if dropped:
            self.get_logger().warning(
                'link down: command dropped (the robot moves only on commands sent while '
                'the link is up)',
                throttle_duration_sec=2.0,
            )

    def _on_gait_command(self, msg: GaitCommand):
        command = self.mapper.gait(msg.crank_hz, msg.theta_rad, msg.enable, self._held_theta())
        self._command(command, bool(msg.enable))

    def _on_cmd_vel(self, msg):
        twist = msg.twist if isinstance(msg, TwistStamped) else msg
        command = self.mapper.velocity(twist.linear.x, twist.angular.z)
        self._command(command, command is not None and command[0] > 0.0)

    # ------------------------------------------------------------------ the link thread

    def _run_link(self):
        transport = self.transport
        while self._running:
            with self._lock:
                wait = self.link.next_deadline_s() - time.monotonic()
            try:
                ready, _, _ = select.select([transport], [], [], min(max(wait, 0.0), MAX_WAIT_S))
            except (OSError, ValueError):  # closed at shutdown
                return
            events = []
            with self._lock:
                now = time.monotonic()
                if ready:
                    for frame in transport.receive():
                        events.extend(self.link.receive(frame, now))
                frames, link_events = self.link.poll(now)
                events.extend(link_events)
                for frame in frames:
                    transport.send(frame)
            for event in events:
                self._handle(event)

    def _handle(self, event):
        try:
            if isinstance(event, TelemetryEvent):
                self._publish_telemetry(event)
            elif isinstance(event, StillEvent):
                self._publish_still(event)
            elif isinstance(event, LinkEvent):
                self._log_link_event(event)
        except Exception as err:  # noqa: BLE001 - one bad frame must never stop the link
            if not self.context.ok():  # shutting down: the publishers are gone
                self._running = False
                return
            self.get_logger().error(f'dropped a {type(event).__name__}: {err}')

    def _log_link_event(self, event: LinkEvent):
        log = self.get_logger()
        change = event.change
        if change is LinkChange.UP:
            if event.detail.startswith('session'):
                self.clock_sync.reset()
            self._last_mcu_s = None  # a gap in the samples
            self._state_crank = None
            log.info(f'link up: {event.detail}')
        elif change is LinkChange.LOST:
            log.warning(
                f'link lost: {event.detail}; stopped commanding, a new command is '
                'needed once it returns'
            )
        elif change is LinkChange.REFUSED:
            log.error(f'robot refused: {event.detail}')
        else:
            log.warning(event.detail)
        self._publish_status()

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _publish_telemetry(self, event: TelemetryEvent):
        telemetry = event.telemetry
        stamp = self.clock_sync.stamp_ns(event.header.timestamp_us, self._now_ns())
        mcu_s = self.clock_sync.unwrap_us(event.header.timestamp_us) * 1e-6
        topics = self.topics
        gyro = telemetry.gyro_radps
        topics.publish_imu(stamp, telemetry.accel_mps2, gyro)
        gap = self._last_mcu_s is None or mcu_s <= self._last_mcu_s
        if gap:  # first sample, or after a link loss / new session: crank counting restarts
            self.odometry.skip_gap()
        dt_s = self._sample_period_s if gap else mcu_s - self._last_mcu_s
        yaw_rate = float((self._imu_to_body @ np.asarray(gyro))[2])
        self.odometry.update(dt_s, telemetry.crank_angle_rad, yaw_rate)
        self._last_mcu_s = mcu_s
        if self._mag_divider.due(mcu_s):
            topics.publish_mag(stamp, telemetry.mag_t)
        if self._state_divider.due(mcu_s):
            self._publish_state(stamp, mcu_s, telemetry)

    def _publish_state(self, stamp: int, mcu_s: float, telemetry):
        from mmir_sim.model.slider_crank import extension
        from mmir_sim.robot_topics import wrap_angle

        crank = telemetry.crank_angle_rad
        if self._state_crank is not None and mcu_s > self._state_crank[0]:
            previous_s, previous = self._state_crank
            self._crank_rate = wrap_angle(crank - previous) / (mcu_s - previous_s)
        self._state_crank = (mcu_s, crank)
        slider = float(extension(crank, self.crank_radius_m, self.coupler_length_m))
        servo = telemetry.servo_angle_rad
        self.topics.publish_odometry(stamp, self.odometry.estimate())
        self.topics.publish_joints(stamp, slider, servo, crank, self._crank_rate)
        self.topics.publish_gait_state(
            stamp,
            crank_angle_rad=crank,
            crank_hz=self._crank_rate / TWO_PI,
            slider_extension_m=slider,
            servo_angle_rad=servo,
            theta_cmd_rad=self._held_theta(),
        )

    def _publish_still(self, event: StillEvent):
        still = event.still
        stamp = self.clock_sync.stamp_ns(still.timestamp_us, self._now_ns())
        if still.encoding is ImageEncoding.GRAY8:
            gray = np.frombuffer(still.data, np.uint8).reshape(still.height_px, still.width_px)
            rgb = np.repeat(gray[:, :, None], 3, axis=2)
        else:
            from PIL import Image

            rgb = np.asarray(Image.open(io.BytesIO(still.data)).convert('RGB'))
        self.topics.publish_camera(stamp, rgb, self.camera_fov_rad)

    # ------------------------------------------------------------------ status

    def _status(self) -> LinkStatus:
        with self._lock:
            link = self.link
            stats = link.codec.stats
            msg = LinkStatus()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.connected = link.connected
            msg.transport = self.transport.description
            msg.packets_received = stats.received
            msg.packets_lost = stats.lost
            msg.rejected_crc = stats.rejected[Reason.CRC]
            msg.rejected_auth = stats.rejected[Reason.AUTH]
            msg.rejected_version = stats.rejected[Reason.VERSION]
            msg.rejected_length = stats.rejected[Reason.LENGTH]
            msg.rejected_range = stats.rejected[Reason.RANGE]
            msg.rejected_replay = stats.rejected[Reason.REPLAY]
            msg.rtt_ms = link.rtt_s * 1e3
            msg.last_packet_age_s = link.last_packet_age_s(time.monotonic())
        return msg

    def _publish_status(self):
        self.status_pub.publish(self._status())

    def _publish_diagnostics(self):
        status = self._status()
        with self._lock:
            link = self.link
            rtts = list(link.rtt_samples)
            refusal = link.refusal
            faults = link.mcu_faults
            dropped = link.commands_dropped
        diag = DiagnosticStatus()
        diag.name = 'mmir_driver: MCU link'
        diag.hardware_id = status.transport
        if refusal:
            diag.level, diag.message = DiagnosticStatus.ERROR, refusal
        elif not status.connected:
            diag.level, diag.message = DiagnosticStatus.ERROR, 'link down'
        elif faults:
            diag.level, diag.message = DiagnosticStatus.WARN, f'MCU faults: {faults!r}'
        else:
            diag.level, diag.message = DiagnosticStatus.OK, 'link up'
        fields = {
            'packets received': status.packets_received,
            'packets lost': status.packets_lost,
            **{
                f'rejected {reason}': getattr(status, f'rejected_{reason}')
                for reason in ('crc', 'auth', 'version', 'length', 'range', 'replay')
            },
            'rtt last (ms)': f'{status.rtt_ms:.2f}',
            'rtt median (ms)': f'{statistics.median(rtts) * 1e3:.2f}' if rtts else 'nan',
            'last packet age (s)': f'{status.last_packet_age_s:.3f}',
            'commands dropped while down': dropped,
            'mcu faults': int(faults),
        }
        diag.values = [KeyValue(key=k, value=str(value)) for k, value in fields.items()]
        array = DiagnosticArray()
        array.header.stamp = status.header.stamp
        array.status = [diag]
        self.diagnostics_pub.publish(array)

    def destroy_node(self):
        """Stop the link thread and close the transport, then destroy the node."""
        self._running = False
        self._thread.join(timeout=1.0)
        self.transport.close()
        super().destroy_node()


def main(args=None) -> int:
    """Run the driver node; a bad parameter or key exits 2 after one line on stderr."""
    return run_node('driver_node', DriverNode, args, bad_parameter_errors=(SettingsError,))


if __name__ == '__main__':
    sys.exit(main())
