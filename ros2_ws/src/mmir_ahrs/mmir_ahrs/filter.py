"""Attitude and heading filter for a 9-axis IMU on a shaking inchworm module (no ROS).

Orientation is a quaternion propagated with the bias-corrected gyro. Two corrections act on it:

* tilt (roll, pitch): a Mahony complementary term from the accelerometer, which is low-passed
  first (the slider-crank shakes the module with ~2 g at 6 Hz) and de-weighted linearly when
  the low-passed magnitude departs from g (the adaptive gain of imu_complementary_filter); its
  integral estimates the x/y gyro bias;
* yaw: a two-state error Kalman filter (yaw error, z gyro bias error). The gyro drives its
  prediction; a magnetometer sample, tilt-compensated with the current roll and pitch and
  corrected for hard iron, is a yaw measurement of variance (noise / horizontal field)^2; a
  still IMU (zero angular rate) is a measurement of the z bias. The filter's yaw variance and
  bias variance are what the node reports.

Frames: body = IMU (x forward, y left, z up; accelerometer reads +g on z at rest, REP-103).
World: ENU (x east, y north, z up) when the magnetometer is used, yaw 0 = facing east; without
it, the world's yaw is the heading at start. Units SI: s, rad, rad/s, m/s^2, T.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

STANDARD_GRAVITY = 9.80665
REFERENCE_ENU = 0
REFERENCE_START = 1
_UP = np.array([0.0, 0.0, 1.0])


def wrap_angle(angle_rad):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(angle_rad) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class AhrsConfig:
    """Tuning and calibration of :class:`AhrsFilter` (SI units; see README for each).

    Attributes:
        tilt_gain: Mahony proportional gain of the accelerometer tilt correction, 1/s.
        tilt_bias_gain: Mahony integral gain (x/y gyro bias), 1/s^2.
        accel_lowpass_s: time constant of the accelerometer low-pass used for tilt, s.
        accel_gate_low, accel_gate_high: relative departure of the low-passed |a| from g below
            which the tilt gain is full and above which it is zero (linear in between).
        gyro_noise_density: gyro white noise, rad/s/sqrt(Hz) (yaw process noise).
        gyro_bias_walk: z gyro bias random walk, rad/s/sqrt(s).
        initial_bias_std: prior standard deviation of the z gyro bias, rad/s.
        use_mag: correct yaw with the magnetometer (world = ENU), else yaw from start.
        mag_noise_t: magnetometer noise per axis, T (one sample's standard deviation).
        mag_bias_t: hard-iron offset subtracted from every magnetometer sample, T (x, y, z).
        declination_rad: magnetic declination, east positive, rad.
        mag_gate_sigma: magnetometer yaw innovations beyond this many standard deviations
            are rejected (magnetic disturbance), unless mag_gate_count follow in a row.
        mag_gate_count: consecutive rejections after which the filter trusts the magnetometer
            again (its own yaw is then the suspect).
        still_window_s: window over which stillness is judged, s.
        still_gyro_std: per-axis gyro standard deviation under which the IMU may be still,
            rad/s.
        still_accel_std: standard deviation of |a| under which the IMU may be still, m/s^2.
        max_dt_s: a gap between IMU samples longer than this is not integrated, s.
        gravity_m_s2: local gravity, m/s^2.
    """

    tilt_gain: float = 0.2
    tilt_bias_gain: float = 0.02
    accel_lowpass_s: float = 0.5
    accel_gate_low: float = 0.1
    accel_gate_high: float = 0.2
    gyro_noise_density: float = 0.01
    gyro_bias_walk: float = 2e-4
    initial_bias_std: float = 0.03
    use_mag: bool = True
    mag_noise_t: float = 1.0e-6
    mag_bias_t: tuple[float, float, float] = (0.0, 0.0, 0.0)
    declination_rad: float = 0.0
    mag_gate_sigma: float = 5.0
    mag_gate_count: int = 50
    still_window_s: float = 0.5
    still_gyro_std: float = 0.01
    still_accel_std: float = 0.1
    max_dt_s: float = 0.1
    gravity_m_s2: float = STANDARD_GRAVITY

    def __post_init__(self):
        positive = ('tilt_gain', 'accel_lowpass_s', 'gyro_noise_density', 'initial_bias_std',
                    'mag_noise_t', 'mag_gate_sigma', 'still_window_s', 'still_gyro_std',
                    'still_accel_std', 'max_dt_s', 'gravity_m_s2')
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be finite and > 0, got {value}')
        for name in ('tilt_bias_gain', 'gyro_bias_walk'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be finite and >= 0, got {value}')
        if not 0.0 <= self.accel_gate_low < self.accel_gate_high:
            raise ValueError('accel gates need 0 <= accel_gate_low < accel_gate_high, got '
                             f'{self.accel_gate_low}, {self.accel_gate_high}')
        bias = tuple(float(v) for v in self.mag_bias_t)
        if len(bias) != 3 or not all(math.isfinite(v) for v in bias):
            raise ValueError(f'mag_bias_t must be 3 finite values (T), got {self.mag_bias_t}')
        object.__setattr__(self, 'mag_bias_t', bias)
        if not math.isfinite(self.declination_rad):
            raise ValueError(f'declination_rad must be finite, got {self.declination_rad}')
        if self.mag_gate_count < 1:
            raise ValueError(f'mag_gate_count must be >= 1, got {self.mag_gate_count}')


@dataclass(frozen=True)
class AhrsEstimate:
    """The filter's state after a sample.

    quaternion_xyzw: body (IMU) to world rotation; yaw_rad in the world given by reference
    (REFERENCE_ENU or REFERENCE_START); yaw_variance_rad2; roll/pitch variance, rad^2;
    gyro_bias_rad_s (x, y, z) and the z bias variance, (rad/s)^2; still: the IMU was judged
    still; accel_weight: the tilt correction's weight in [0, 1].
    """

    t: float
    quaternion_xyzw: np.ndarray
    yaw_rad: float
    yaw_variance_rad2: float
    tilt_variance_rad2: float
    gyro_bias_rad_s: np.ndarray
    bias_variance: float
    reference: int
    still: bool
    accel_weight: float


@dataclass
class _StillnessWindow:
    """Recent gyro vectors and |a|, to judge whether the IMU is still."""

    size: int
    gyro: deque = field(default_factory=deque)
    accel_norm: deque = field(default_factory=deque)

    def push(self, gyro: np.ndarray, accel_norm: float) -> None:
        self.gyro.append(gyro)
        self.accel_norm.append(accel_norm)
        if len(self.gyro) > self.size:
            self.gyro.popleft()
            self.accel_norm.popleft()

    def clear(self) -> None:
        self.gyro.clear()
        self.accel_norm.clear()

    def still(self, gyro_std: float, accel_std: float) -> bool:
        if len(self.gyro) < self.size:
            return False
        return bool(np.all(np.std(np.array(self.gyro), axis=0) < gyro_std)
                    and np.std(np.array(self.accel_norm)) < accel_std)


class AhrsFilter:
    """Fuse IMU samples (:meth:`update_imu`) and magnetometer samples (:meth:`update_mag`).

    Samples must be finite and in time order; :meth:`check_imu` / :meth:`check_mag` say why
    one is not (the node logs it and drops the sample). Before the first IMU sample the
    orientation is undefined (:attr:`initialized` is False).
    """

    def __init__(self, config: AhrsConfig | None = None, imu_rate_hz: float = 200.0):
        self.config = config or AhrsConfig()
        self.t: float | None = None
        self.t_mag: float | None = None
        self._rotation = Rotation.identity()
        self._bias = np.zeros(3)
        self._accel_lp: np.ndarray | None = None
        self._accel_weight = 0.0
        self._tilt_var = 0.1 ** 2
        self._still = False
        self._last_yaw_rate = 0.0
        self._last_rate: np.ndarray | None = None
        self._window = _StillnessWindow(max(2, round(self.config.still_window_s * imu_rate_hz)))
        yaw_var = math.pi ** 2 if self.config.use_mag else 0.0
        self._P = np.diag([yaw_var, self.config.initial_bias_std ** 2])
        self._mag_initialized = False
        self._mag_rejections = 0
        self.mag_rejected_total = 0

    @property
    def initialized(self) -> bool:
        return self.t is not None

    # --- input checks -----------------------------------------------------------------

    def check_imu(self, t: float, accel: np.ndarray, gyro: np.ndarray) -> str | None:
        """Why this IMU sample cannot be used (None if it can)."""
        if not math.isfinite(t):
            return 'IMU stamp is not finite'
        if not (np.all(np.isfinite(accel)) and np.all(np.isfinite(gyro))):
            return 'IMU sample holds NaN or inf'
        if self.t is not None and t <= self.t:
            return f'IMU stamp {t:.6f} s not after the previous one ({self.t:.6f} s)'
        if np.linalg.norm(accel) < 1e-3 * self.config.gravity_m_s2:
            return 'IMU acceleration is zero (no gravity: sensor not reporting)'
        return None

    def check_mag(self, t: float, mag: np.ndarray) -> str | None:
        """Why this magnetometer sample cannot be used (None if it can)."""
        if not math.isfinite(t):
            return 'magnetometer stamp is not finite'
        if not np.all(np.isfinite(mag)):
            return 'magnetometer sample holds NaN or inf'
        if self.t_mag is not None and t <= self.t_mag:
            return f'magnetometer stamp {t:.6f} s not after the previous one ({self.t_mag:.6f} s)'
        if not self.initialized:
            return 'magnetometer sample before the first IMU sample'
        return None

    # --- IMU --------------------------------------------------------------------------

    def update_imu(self, t: float, accel: np.ndarray, gyro: np.ndarray) -> AhrsEstimate:
        """Propagate with one IMU sample: accel (m/s^2, specific force), gyro (rad/s)."""
        reason = self.check_imu(t, accel, gyro)
        if reason:
            raise ValueError(reason)
        accel = np.asarray(accel, dtype=float)
        gyro = np.asarray(gyro, dtype=float)
        cfg = self.config
        if self.t is None:
            self._start(accel)
            self.t = t
            return self.estimate()
        dt = t - self.t
        self.t = t
        if dt > cfg.max_dt_s:
            # A gap: the motion in it is unknown. Restart the stillness window, keep the
            # state, and count the rotation at the last rate as yaw uncertainty.
            self._window.clear()
            self._last_rate = None
            self._predict_yaw(dt)
            self._P[0, 0] += (self._last_yaw_rate * dt) ** 2
            return self.estimate()
        self._window.push(gyro, float(np.linalg.norm(accel)))
        correction = self._tilt_correction(accel, dt)
        # Trapezoidal: the mean of this and the previous rate (point-sampled gyros).
        rate = gyro - self._bias
        mean_rate = 0.5 * (rate + self._last_rate) if self._last_rate is not None else rate
        self._last_rate = rate
        self._last_yaw_rate = float(rate[2])
        self._rotation = self._rotation * Rotation.from_rotvec((mean_rate + correction) * dt)
        self._predict_yaw(dt)
        self._still = self._window.still(cfg.still_gyro_std, cfg.still_accel_std)
        if self._still:
            self._update_still(gyro, dt)
        return self.estimate()

    def _start(self, accel: np.ndarray) -> None:
        """Initial tilt from the accelerometer, yaw 0 (or the first magnetometer's)."""
        self._accel_lp = accel.copy()
        up = accel / np.linalg.norm(accel)
        # The rotation taking the measured up direction (body) onto world up: yaw-free.
        axis = np.cross(up, _UP)
        angle = math.atan2(np.linalg.norm(axis), float(up @ _UP))
        norm = np.linalg.norm(axis)
        self._rotation = (Rotation.from_rotvec(axis / norm * angle) if norm > 1e-12
                          else Rotation.identity())

    def _tilt_correction(self, accel: np.ndarray, dt: float) -> np.ndarray:
        """Mahony accelerometer term (rad/s, body frame); updates the x/y bias."""
        cfg = self.config
        alpha = dt / (cfg.accel_lowpass_s + dt)
        self._accel_lp += alpha * (accel - self._accel_lp)
        norm = float(np.linalg.norm(self._accel_lp))
        departure = abs(norm - cfg.gravity_m_s2) / cfg.gravity_m_s2
        weight = float(np.clip((cfg.accel_gate_high - departure)
                               / (cfg.accel_gate_high - cfg.accel_gate_low), 0.0, 1.0))
        self._accel_weight = weight
        up_est = self._rotation.inv().apply(_UP)
        error = np.cross(self._accel_lp / norm, up_est) if norm > 0.0 else np.zeros(3)
        gain = weight * cfg.tilt_gain
        # Tilt variance: a first-order filter of gain k driven by gyro noise, corrected by
        # the accelerometer's residual direction error.
        residual = float(error @ error)
        self._tilt_var += (cfg.gyro_noise_density ** 2 + gain ** 2 * residual
                           - 2.0 * gain * self._tilt_var) * dt
        self._tilt_var = max(self._tilt_var, 1e-12)
        self._bias[:2] -= weight * cfg.tilt_bias_gain * error[:2] * dt
        return gain * error

    # --- yaw Kalman filter ------------------------------------------------------------

    def _yaw_bias_coupling(self) -> float:
        """d(world yaw rate)/d(body z rate): the world-z component of body z."""
        return float(self._rotation.apply(_UP)[2])

    def _predict_yaw(self, dt: float) -> None:
        cfg = self.config
        F = np.array([[1.0, -dt * self._yaw_bias_coupling()], [0.0, 1.0]])
        Q = np.diag([cfg.gyro_noise_density ** 2 * dt, cfg.gyro_bias_walk ** 2 * dt])
        self._P = F @ self._P @ F.T + Q

    def _apply_yaw_correction(self, innovation: float, H: np.ndarray, r: float) -> None:
        S = float(H @ self._P @ H) + r
        K = self._P @ H / S
        delta = K * innovation
        self._rotation = Rotation.from_rotvec(_UP * delta[0]) * self._rotation
        self._bias[2] += delta[1]
        I_KH = np.eye(2) - np.outer(K, H)
        self._P = I_KH @ self._P @ I_KH.T + np.outer(K, K) * r
        self._P = 0.5 * (self._P + self._P.T)

    def _update_still(self, gyro: np.ndarray, dt: float) -> None:
        """Zero angular rate: the rate measured is the bias (plus noise).

        z through the yaw Kalman filter; x and y by a low-pass over the stillness window.
        """
        alpha = dt / self.config.still_window_s
        self._bias[:2] += alpha * (gyro[:2] - self._bias[:2])
        r = self.config.gyro_noise_density ** 2 / dt
        innovation = float(gyro[2]) - self._bias[2]
        self._apply_yaw_correction(innovation, np.array([0.0, 1.0]), r)

    # --- magnetometer -----------------------------------------------------------------

    def update_mag(self, t: float, mag: np.ndarray) -> bool:
        """Correct yaw with a magnetometer sample (T, IMU frame); False if rejected."""
        reason = self.check_mag(t, mag)
        if reason:
            raise ValueError(reason)
        self.t_mag = t
        if not self.config.use_mag:
            return False
        m = np.asarray(mag, dtype=float) - np.asarray(self.config.mag_bias_t)
        world = self._rotation.apply(m)
        horizontal = math.hypot(world[0], world[1])
        if horizontal < 1e-9:
            self.mag_rejected_total += 1
            return False
        magnetic_north = math.pi / 2.0 - self.config.declination_rad
        # The state is at the last IMU stamp: carry it to the magnetometer's at the last rate.
        ahead = (t - self.t) * self._last_yaw_rate * self._yaw_bias_coupling()
        innovation = float(wrap_angle(magnetic_north - math.atan2(world[1], world[0]) - ahead))
        r = (self.config.mag_noise_t / horizontal) ** 2
        if not self._mag_initialized:
            self._rotation = Rotation.from_rotvec(_UP * innovation) * self._rotation
            self._P[0, 0] = r
            self._P[0, 1] = self._P[1, 0] = 0.0
            self._mag_initialized = True
            return True
        H = np.array([1.0, 0.0])
        S = self._P[0, 0] + r
        if innovation ** 2 > self.config.mag_gate_sigma ** 2 * S:
            self._mag_rejections += 1
            self.mag_rejected_total += 1
            if self._mag_rejections < self.config.mag_gate_count:
                return False
        self._mag_rejections = 0
        self._apply_yaw_correction(innovation, H, r)
        return True

    # --- output -----------------------------------------------------------------------

    def estimate(self) -> AhrsEstimate:
        """The current state."""
        yaw = float(self._rotation.as_euler('ZYX')[0])
        return AhrsEstimate(
            t=self.t if self.t is not None else math.nan,
            quaternion_xyzw=self._rotation.as_quat(),
            yaw_rad=float(wrap_angle(yaw)),
            yaw_variance_rad2=float(self._P[0, 0]),
            tilt_variance_rad2=float(self._tilt_var),
            gyro_bias_rad_s=self._bias.copy(),
            bias_variance=float(self._P[1, 1]),
            reference=REFERENCE_ENU if self.config.use_mag else REFERENCE_START,
            still=self._still,
            accel_weight=self._accel_weight,
        )
