"""``odom``: dead reckoning from crank cycles and the gyro, the same on every backend.

Dead reckoning of base_link in the odom frame. Distance comes from crank cycles: each
cycle advances the robot by the distance per cycle of the robot's speed-frequency curve
for the surface, speed(f) / f at the current crank frequency f; heading is the integral
of the gyro's z rate. Position advances along the heading (midpoint rule). It knows
nothing of slip beyond what the curve holds, so it drifts; the covariances say so.
Plain Python and numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import wrap_angle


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

    def __init__(
        self,
        frequencies_hz,
        speeds_m_s,
        distance_stddev_fraction: float = 0.1,
        gyro_variance_rad2_s2: float = 0.0,
        initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ):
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
        self._started = False

    def distance_per_cycle_m(self, crank_hz: float) -> float:
        """Forward distance of one crank cycle at this frequency (m)."""
        return float(np.interp(crank_hz, self._freq, self._per_cycle))

    def update(self, dt_s: float, crank_angle_rad: float, yaw_rate_rad_s: float) -> None:
        """Advance by one sample: dt_s (s) since the last, crank angle (rad, any wrap), gyro z.

        The first call records the crank angle and turns by its gyro sample (a servo
        setting its angle at the start turns the robot before the crank has moved); after a
        gap (skip_gap) the first call only records the crank angle. Crank increments are
        taken modulo 2 pi into [-pi, pi), so samples must come faster than half a crank
        cycle.
        """
        if not (
            dt_s > 0.0
            and math.isfinite(dt_s)
            and math.isfinite(crank_angle_rad)
            and math.isfinite(yaw_rate_rad_s)
        ):
            return
        if self._last_crank is None:
            self._last_crank = crank_angle_rad
            if not self._started:
                self.yaw = wrap_angle(self.yaw + yaw_rate_rad_s * dt_s)
                self.yaw_rate = yaw_rate_rad_s
                self._started = True
            return
        cycles = wrap_angle(crank_angle_rad - self._last_crank) / (2.0 * math.pi)
        self._last_crank = crank_angle_rad
        crank_hz = abs(cycles) / dt_s
        distance = cycles * self.distance_per_cycle_m(crank_hz)
        yaw_mid = self.yaw + 0.5 * yaw_rate_rad_s * dt_s
        cos, sin = math.cos(yaw_mid), math.sin(yaw_mid)
        self._propagate(
            -distance * sin,
            distance * cos,
            cos,
            sin,
            (self.distance_stddev_fraction * distance) ** 2,
            self.gyro_variance * dt_s**2,
        )
        self.x += distance * cos
        self.y += distance * sin
        self.yaw = wrap_angle(self.yaw + yaw_rate_rad_s * dt_s)
        self.speed = distance / dt_s
        self.yaw_rate = yaw_rate_rad_s
        self._speed_variance = (self.distance_stddev_fraction * self.speed) ** 2

    def _propagate(
        self, a: float, b: float, cos: float, sin: float, distance_var: float, yaw_var: float
    ) -> None:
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
        return OdometryEstimate(
            self.x,
            self.y,
            self.yaw,
            self.speed,
            self.yaw_rate,
            self.covariance.copy(),
            self._speed_variance,
            self.gyro_variance,
        )
