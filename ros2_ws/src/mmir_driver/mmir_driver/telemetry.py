"""The robot's telemetry as the backend topics: stamps, odometry, rate division (no rclpy).

:class:`TelemetryPublisher` turns each accepted TELEMETRY frame into imu/data_raw and,
at their rates, imu/mag and odom + joint_states + gait_state, through a
:class:`mmir_robot.topics.RobotTopics` (or anything with its ``publish_*`` methods).
A new MCU session (the MCU may have rebooted, its clock restarting from 0) restarts the
clock mapping, the rate grids and the crank counting; a link loss restarts the crank
counting (the crank's motion during the gap is unknown).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from mmir_robot.geometry import rotation_from_rpy, wrap_angle
from mmir_robot.odometry import CrankOdometry
from mmir_robot.rates import RateSchedule
from mmir_robot.slider_crank import extension

from .timebase import McuClock

TWO_PI = 2.0 * math.pi


class TelemetryPublisher:
    """Publishes what each telemetry frame reports.

    topics: the backend topics; odometry: the crank odometry; crank_radius_m and
    coupler_length_m: the slider-crank (joint_states' slider); imu_rpy_rad: the IMU's
    mounting (its gyro z is turned into the body's yaw rate); telemetry_rate_hz and the
    rates of imu/mag and the state topics (Hz); theta_cmd(): the relative angle commanded
    now (rad), which gait_state reports.
    """

    def __init__(
        self,
        topics,
        odometry: CrankOdometry,
        *,
        crank_radius_m: float,
        coupler_length_m: float,
        imu_rpy_rad,
        telemetry_rate_hz: float,
        mag_rate_hz: float,
        state_rate_hz: float,
        theta_cmd: Callable[[], float] = lambda: 0.0,
    ):
        self.topics = topics
        self.odometry = odometry
        self.clock = McuClock()
        self._crank = (crank_radius_m, coupler_length_m)
        self._imu_to_body = rotation_from_rpy(*imu_rpy_rad)
        self._sample_period_s = 1.0 / telemetry_rate_hz
        self._schedule = RateSchedule({'mag': mag_rate_hz, 'state': state_rate_hz})
        self._theta_cmd = theta_cmd
        self.gap()

    def new_session(self) -> None:
        """A new MCU session: its clock, the topics' rate grids and the crank restart."""
        self.clock.reset()
        self._schedule.reset()
        self.gap()

    def gap(self) -> None:
        """Samples are missing from here (a link loss): crank counting restarts."""
        self._last_mcu_s: float | None = None
        self._state_crank: tuple[float, float] | None = None  # (mcu time s, crank angle)
        self._crank_rate = 0.0

    def publish(self, header, telemetry, arrival_ns: int) -> None:
        """One accepted TELEMETRY frame (its header and message) that arrived at arrival_ns."""
        stamp = self.clock.stamp_ns(header.timestamp_us, arrival_ns)
        mcu_s = self.clock.unwrap_us(header.timestamp_us) * 1e-6
        gyro = telemetry.gyro_radps
        self.topics.publish_imu(stamp, telemetry.accel_mps2, gyro)
        gap = self._last_mcu_s is None or mcu_s <= self._last_mcu_s
        if gap:  # first sample, or after a gap: crank counting restarts
            self.odometry.skip_gap()
        dt_s = self._sample_period_s if gap else mcu_s - self._last_mcu_s
        yaw_rate = float((self._imu_to_body @ np.asarray(gyro))[2])
        self.odometry.update(dt_s, telemetry.crank_angle_rad, yaw_rate)
        self._last_mcu_s = mcu_s
        due = self._schedule.due(mcu_s)
        if 'mag' in due:
            self.topics.publish_mag(stamp, telemetry.mag_t)
        if 'state' in due:
            self._publish_state(stamp, mcu_s, telemetry)

    def _publish_state(self, stamp: int, mcu_s: float, telemetry) -> None:
        crank = telemetry.crank_angle_rad
        if self._state_crank is not None and mcu_s > self._state_crank[0]:
            previous_s, previous = self._state_crank
            self._crank_rate = wrap_angle(crank - previous) / (mcu_s - previous_s)
        self._state_crank = (mcu_s, crank)
        slider = float(extension(crank, *self._crank))
        servo = telemetry.servo_angle_rad
        self.topics.publish_odometry(stamp, self.odometry.estimate())
        self.topics.publish_joints(stamp, slider, servo, crank, self._crank_rate)
        self.topics.publish_gait_state(
            stamp,
            crank_angle_rad=crank,
            crank_hz=self._crank_rate / TWO_PI,
            slider_extension_m=slider,
            servo_angle_rad=servo,
            theta_cmd_rad=self._theta_cmd(),
        )
