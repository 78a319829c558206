"""From command messages to the robot's two inputs, crank frequency and relative angle.

Backend-neutral (the hardware driver maps commands the same way). Two sources:

* a gait command (crank_hz, theta_rad, enable) is taken as it is, clamped to the
  robot's limits;
* a velocity command (linear.x m/s, angular.z rad/s, as geometry_msgs/Twist) goes
  through the model's own curves for the robot, surface and effects:
  linear.x -> crank frequency by the speed-frequency curve (SpeedFrequencyMap);
  angular.z -> relative angle by the turning-rate curve at that crank frequency
  (:class:`TurnRateMap`: the yaw rate the model reaches at each frequency and angle).
  The robot crawls forward only and turns only while crawling, so a negative speed,
  a speed above the curve's maximum, or a yaw rate the angle cannot reach at that
  frequency (any yaw rate at 0 Hz) is clamped to the nearest reachable command.

Every clamp and every rejected (NaN/inf) command is reported once per kind through
the ``report`` callback, so a teleop streaming at 10 Hz does not flood the log.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .model import CommandSchedule, ModelParameters, SpeedFrequencyMap, simulate
from .model.effects import Effect


class TurnRateMap:
    """Average yaw rate (rad/s) of the model over crank frequency and relative angle.

    Built from straight-start runs at n_freq frequencies (0 to the maximum) and
    n_theta angles on each side (0 to the limit); the yaw rate is the heading change
    of the electronics module over whole crank cycles after skip_s of start-up.
    """

    def __init__(self, params: ModelParameters, effects: tuple[Effect, ...] | list = (),
                 n_freq: int = 7, n_theta: int = 7, run_s: float = 3.0, skip_s: float = 1.0):
        self.max_theta_rad = params.max_theta_rad
        self.frequencies_hz = np.linspace(0.0, params.max_crank_hz, n_freq)
        self.thetas_rad = np.linspace(0.0, self.max_theta_rad, n_theta)
        self.left = np.zeros((n_freq, n_theta))   # yaw rate for theta >= 0
        self.right = np.zeros((n_freq, n_theta))  # minus the yaw rate for theta <= 0
        for i, f in enumerate(self.frequencies_hz[1:], start=1):
            for j, theta in enumerate(self.thetas_rad[1:], start=1):
                self.left[i, j] = self._yaw_rate(params, effects, f, theta, run_s, skip_s)
                self.right[i, j] = -self._yaw_rate(params, effects, f, -theta, run_s, skip_s)

    @staticmethod
    def _yaw_rate(params, effects, crank_hz, theta, run_s, skip_s) -> float:
        run = simulate(params, CommandSchedule.constant(crank_hz, theta), run_s,
                       effects=effects, sample_hz=100.0)
        span = math.floor((run_s - skip_s) * crank_hz) / crank_hz
        yaw = np.unwrap(run.poses[:, 2])
        return float((np.interp(skip_s + span, run.t, yaw) - np.interp(skip_s, run.t, yaw))
                     / span)

    def _curve(self, crank_hz: float, side: np.ndarray) -> np.ndarray:
        f = min(max(crank_hz, 0.0), self.frequencies_hz[-1])
        return np.array([np.interp(f, self.frequencies_hz, side[:, j])
                         for j in range(self.thetas_rad.size)])

    def max_yaw_rate(self, crank_hz: float, left: bool = True) -> float:
        """Largest yaw rate magnitude reachable at this frequency to one side (rad/s)."""
        return float(np.max(self._curve(crank_hz, self.left if left else self.right)))

    def theta_for(self, crank_hz: float, yaw_rate_rad_s: float) -> float:
        """Smallest |theta| (rad, signed) giving this yaw rate, or the best reachable."""
        left = yaw_rate_rad_s >= 0.0
        rising = np.maximum.accumulate(self._curve(crank_hz, self.left if left else self.right))
        if rising[-1] <= 0.0:
            return 0.0 if yaw_rate_rad_s == 0.0 else math.copysign(self.max_theta_rad,
                                                                   yaw_rate_rad_s)
        target = min(abs(yaw_rate_rad_s), rising[-1])
        keep = np.concatenate([[True], np.diff(rising) > 0.0])
        theta = float(np.interp(target, rising[keep], self.thetas_rad[keep]))
        return theta if left else -theta


class CommandMapper:
    """Turns gait and velocity commands into clamped (crank_hz, theta_rad) for one robot.

    report(key, text): called once per kind of problem (key) with a one-line text.
    """

    def __init__(self, params: ModelParameters, effects: tuple[Effect, ...] | list = (),
                 report: Callable[[str, str], None] | None = None):
        self.max_crank_hz = params.max_crank_hz
        self.max_theta_rad = params.max_theta_rad
        self.speed_map = SpeedFrequencyMap(params, effects)
        self.turn_map = TurnRateMap(params, effects)
        self._report = report or (lambda key, text: None)
        self._reported: set[str] = set()

    def report_once(self, key: str, text: str) -> None:
        """Pass text to the report callback the first time this key comes up."""
        if key not in self._reported:
            self._reported.add(key)
            self._report(key, text)

    def gait(self, crank_hz: float, theta_rad: float, enable: bool,
             held_theta_rad: float) -> tuple[float, float] | None:
        """(crank_hz, theta_rad) for a gait command, or None if it holds NaN/inf.

        enable false stops the crank and keeps held_theta_rad (the servo holds).
        """
        if not (math.isfinite(crank_hz) and math.isfinite(theta_rad)):
            self.report_once('gait_nan', f'gait_command ignored: crank_hz={crank_hz}, '
                             f'theta_rad={theta_rad} (NaN/inf; reported once)')
            return None
        if not enable:
            return 0.0, held_theta_rad
        return self._clamp_gait(crank_hz, theta_rad)

    def _clamp_gait(self, crank_hz: float, theta_rad: float) -> tuple[float, float]:
        clamped_hz = min(max(crank_hz, 0.0), self.max_crank_hz)
        if clamped_hz != crank_hz:
            self.report_once('gait_hz', f'gait_command crank_hz={crank_hz:g} clamped to '
                             f'[0, {self.max_crank_hz:g}] Hz (reported once)')
        clamped_theta = min(max(theta_rad, -self.max_theta_rad), self.max_theta_rad)
        if clamped_theta != theta_rad:
            self.report_once('gait_theta', f'gait_command theta_rad={theta_rad:g} clamped to '
                             f'+/-{self.max_theta_rad:g} rad (reported once)')
        return clamped_hz, clamped_theta

    def velocity(self, linear_x_m_s: float, angular_z_rad_s: float) -> tuple[float, float] | None:
        """(crank_hz, theta_rad) for a velocity command, or None if it holds NaN/inf."""
        if not (math.isfinite(linear_x_m_s) and math.isfinite(angular_z_rad_s)):
            self.report_once('vel_nan', f'cmd_vel ignored: linear.x={linear_x_m_s}, '
                             f'angular.z={angular_z_rad_s} (NaN/inf; reported once)')
            return None
        max_speed = self.speed_map.max_speed_m_s
        if linear_x_m_s < 0.0:
            self.report_once('vel_reverse', f'cmd_vel linear.x={linear_x_m_s:g} m/s: the '
                             'robot cannot reverse, clamped to 0 (reported once)')
        elif linear_x_m_s > max_speed:
            self.report_once('vel_fast', f'cmd_vel linear.x={linear_x_m_s:g} m/s clamped to '
                             f'the maximum {max_speed:.4g} m/s on this surface (reported once)')
        crank_hz = self.speed_map.frequency_for(linear_x_m_s) if linear_x_m_s > 0.0 else 0.0
        if angular_z_rad_s == 0.0:
            return crank_hz, 0.0
        reachable = self.turn_map.max_yaw_rate(crank_hz, angular_z_rad_s > 0.0)
        if abs(angular_z_rad_s) > reachable:
            self.report_once('vel_turn', f'cmd_vel angular.z={angular_z_rad_s:g} rad/s is '
                             f'beyond the {reachable:.3g} rad/s reachable at '
                             f'{crank_hz:.3g} Hz; steering clamped (reported once)')
        return crank_hz, self.turn_map.theta_for(crank_hz, angular_z_rad_s)
