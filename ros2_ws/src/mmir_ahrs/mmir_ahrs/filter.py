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
from dataclasses import dataclass

from mmir_robot.earth import STANDARD_GRAVITY
from mmir_robot.geometry import wrap_angle

from . import quaternion as quat

REFERENCE_ENU = 0
REFERENCE_START = 1
_UP = (0.0, 0.0, 1.0)
HISTORY_S = 0.5  # how late a magnetometer sample may arrive behind the IMU, s
MAG_USED, MAG_REJECTED, MAG_TOO_OLD, MAG_OFF = 'used', 'rejected', 'too old', 'off'
MAG_PENDING = 'pending'
_PEAK_RATE_MEMORY_S = 1.0  # decay time of the recent peak z rate (lost-sample uncertainty)


@dataclass(frozen=True)
class AhrsConfig:
    """Tuning and calibration of :class:`AhrsFilter` (SI units; see README for each).

    Attributes:
        tilt_gain: Mahony proportional gain of the accelerometer tilt correction, 1/s.
        tilt_bias_gain: Mahony integral gain (x/y gyro bias), 1/s^2.
        startup_s: for this long after the first sample the tilt gain falls linearly from
            startup_tilt_gain to tilt_gain and the x/y bias is not learned, s (the first
            sample may be taken while the robot still moves: the servo settling, say).
        startup_tilt_gain: the tilt gain at the first sample, 1/s.
        turn_gate_rad_s: the tilt correction and the x/y bias fade out linearly as the
            low-passed yaw rate rises to this, rad/s (in a turn the accelerometer also feels
            the centripetal acceleration, speed times yaw rate, which is not gravity).
        accel_lowpass_s: time constant of the accelerometer low-pass used for tilt, s.
        accel_gate_low, accel_gate_high: relative departure of the low-passed |a| from g below
            which the tilt gain is full and above which it is zero (linear in between).
        gyro_noise_density: gyro white noise, rad/s/sqrt(Hz) (yaw process noise; the
            integration error of a rate change within a sample interval is added to it).
        gyro_bias_walk: z gyro bias random walk, rad/s/sqrt(s).
        initial_bias_std: prior standard deviation of the z gyro bias, rad/s.
        use_mag: correct yaw with the magnetometer (world = ENU), else yaw from start.
        mag_noise_t: magnetometer noise per axis, T (one sample's standard deviation).
        mag_bias_t: hard-iron offset subtracted from every magnetometer sample, T (x, y, z).
        declination_rad: magnetic declination, east positive, rad.
        mag_gate_sigma: magnetometer yaw innovations beyond this many standard deviations
            are rejected (magnetic disturbance), unless mag_gate_count follow in a row.
        mag_gate_count: consecutive rejections after which the filter trusts the magnetometer
            again (its own yaw is then the suspect: its variance is raised to the innovation's
            square).
        still_window_s: window over which stillness is judged, s.
        still_gyro_std: per-axis gyro standard deviation under which the IMU may be still,
            rad/s.
        still_accel_std: standard deviation of |a| under which the IMU may be still, m/s^2.
        max_dt_s: a gap between IMU samples longer than this is not integrated, s.
        gravity_m_s2: local gravity, m/s^2.
    """

    tilt_gain: float = 0.2
    tilt_bias_gain: float = 0.02
    startup_s: float = 3.0
    startup_tilt_gain: float = 2.0
    turn_gate_rad_s: float = 0.1
    accel_lowpass_s: float = 0.5
    accel_gate_low: float = 0.1
    accel_gate_high: float = 0.2
    gyro_noise_density: float = 0.003
    gyro_bias_walk: float = 2e-4
    initial_bias_std: float = 0.03
    use_mag: bool = True
    mag_noise_t: float = 1.0e-6
    mag_bias_t: tuple[float, float, float] = (0.0, 0.0, 0.0)
    declination_rad: float = 0.0
    mag_gate_sigma: float = 5.0
    mag_gate_count: int = 20
    still_window_s: float = 0.5
    still_gyro_std: float = 0.01
    still_accel_std: float = 0.1
    max_dt_s: float = 0.1
    gravity_m_s2: float = STANDARD_GRAVITY

    def __post_init__(self):
        positive = (
            'tilt_gain',
            'startup_tilt_gain',
            'turn_gate_rad_s',
            'accel_lowpass_s',
            'gyro_noise_density',
            'initial_bias_std',
            'mag_noise_t',
            'mag_gate_sigma',
            'still_window_s',
            'still_gyro_std',
            'still_accel_std',
            'max_dt_s',
            'gravity_m_s2',
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be finite and > 0, got {value}')
        for name in ('tilt_bias_gain', 'gyro_bias_walk', 'startup_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be finite and >= 0, got {value}')
        if not 0.0 <= self.accel_gate_low < self.accel_gate_high:
            raise ValueError(
                'accel gates need 0 <= accel_gate_low < accel_gate_high, got '
                f'{self.accel_gate_low}, {self.accel_gate_high}'
            )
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
    quaternion_xyzw: tuple[float, float, float, float]
    yaw_rad: float
    yaw_variance_rad2: float
    tilt_variance_rad2: float
    gyro_bias_rad_s: tuple[float, float, float]
    bias_variance: float
    reference: int
    still: bool
    accel_weight: float


class _StillnessWindow:
    """Running mean and variance of the gyro axes and |a| over the last `size` samples."""

    def __init__(self, size: int):
        self.size = size
        self._samples: deque = deque()
        self._sum = [0.0] * 4
        self._sum_sq = [0.0] * 4

    def push(self, values: tuple[float, float, float, float]) -> None:
        self._samples.append(values)
        for i, v in enumerate(values):
            self._sum[i] += v
            self._sum_sq[i] += v * v
        if len(self._samples) > self.size:
            for i, v in enumerate(self._samples.popleft()):
                self._sum[i] -= v
                self._sum_sq[i] -= v * v

    def clear(self) -> None:
        self._samples.clear()
        self._sum = [0.0] * 4
        self._sum_sq = [0.0] * 4

    def still(self, gyro_std: float, accel_std: float) -> bool:
        n = len(self._samples)
        if n < self.size:
            return False
        limits = (gyro_std, gyro_std, gyro_std, accel_std)
        return all(
            self._sum_sq[i] / n - (self._sum[i] / n) ** 2 < limits[i] ** 2 for i in range(4)
        )


def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class AhrsFilter:
    """Fuse IMU samples (:meth:`update_imu`) and magnetometer samples (:meth:`update_mag`).

    Samples must be finite and in time order; :meth:`check_imu` / :meth:`check_mag` say why
    one is not (the node logs it and drops the sample). Before the first IMU sample the
    orientation is undefined (:attr:`initialized` is False). IMU samples further apart than
    1.5 / imu_rate_hz count as lost samples (:attr:`missing_s` sums the time missed); the yaw
    variance grows by the rotation the recent peak rate could have made meanwhile.
    """

    def __init__(self, config: AhrsConfig | None = None, imu_rate_hz: float = 200.0):
        self.config = config or AhrsConfig()
        self.t: float | None = None
        self._t_start: float | None = None
        self.t_mag: float | None = None
        self._q = quat.IDENTITY
        self._bias = [0.0, 0.0, 0.0]
        self._accel_lp = [0.0, 0.0, 0.0]
        self._yaw_rate_lp = 0.0
        self._accel_weight = 0.0
        self._tilt_var = 0.1**2
        self._still = False
        self._last_rate: tuple[float, float, float] | None = None
        self._nominal_dt = 1.0 / imu_rate_hz
        # (stamp, yaw minus the corrections applied so far): the yaw at a past stamp is its
        # entry plus every correction since (a yaw correction shifts the past alike).
        self._history: deque = deque(maxlen=max(2, round(HISTORY_S * imu_rate_hz)))
        self._yaw_corrections = 0.0
        self._peak_rate = 0.0
        self.missing_s = 0.0
        self._window = _StillnessWindow(max(2, round(self.config.still_window_s * imu_rate_hz)))
        # Yaw error Kalman filter: state (yaw error, z bias error), covariance [[a, b], [b, c]].
        self._Pyy = math.pi**2 if self.config.use_mag else 0.0
        self._Pyb = 0.0
        self._Pbb = self.config.initial_bias_std**2
        self._mag_initialized = False
        self._mag_rejections = 0
        self.mag_rejected_total = 0
        self.mag_used_total = 0
        self.t_mag_used: float | None = None
        # Magnetometer samples stamped after the last IMU sample wait for the IMU to catch up.
        self._pending_mag: deque = deque(maxlen=max(2, round(HISTORY_S * imu_rate_hz)))

    @property
    def initialized(self) -> bool:
        return self.t is not None

    # --- input checks -----------------------------------------------------------------

    def check_imu(self, t: float, accel, gyro) -> str | None:
        """Why this IMU sample cannot be used (None if it can)."""
        if not math.isfinite(t):
            return 'IMU stamp is not finite'
        if not all(math.isfinite(v) for v in (*accel, *gyro)):
            return 'IMU sample holds NaN or inf'
        if self.t is not None and t <= self.t:
            return f'IMU stamp {t:.6f} s not after the previous one ({self.t:.6f} s)'
        if math.hypot(*accel) < 1e-3 * self.config.gravity_m_s2:
            return 'IMU acceleration is zero (no gravity: sensor not reporting)'
        return None

    def check_mag(self, t: float, mag) -> str | None:
        """Why this magnetometer sample cannot be used (None if it can)."""
        if not math.isfinite(t):
            return 'magnetometer stamp is not finite'
        if not all(math.isfinite(v) for v in mag):
            return 'magnetometer sample holds NaN or inf'
        if self.t_mag is not None and t <= self.t_mag:
            return f'magnetometer stamp {t:.6f} s not after the previous one ({self.t_mag:.6f} s)'
        if not self.initialized:
            return 'magnetometer sample before the first IMU sample'
        return None

    # --- IMU --------------------------------------------------------------------------

    def update_imu(self, t: float, accel, gyro) -> AhrsEstimate:
        """Propagate with one IMU sample: accel (m/s^2, specific force), gyro (rad/s)."""
        reason = self.check_imu(t, accel, gyro)
        if reason:
            raise ValueError(reason)
        accel = tuple(float(v) for v in accel)
        gyro = tuple(float(v) for v in gyro)
        cfg = self.config
        if self.t is None:
            self._start(accel)
            self.t = self._t_start = t
            self._history.append((t, quat.yaw(self._q)))
            return self.estimate()
        dt = t - self.t
        self.t = t
        if dt > cfg.max_dt_s:
            # A gap: the motion in it is unknown. Restart the stillness window, keep the
            # state, and count the rotation at the last rate as yaw uncertainty.
            self._window.clear()
            last_z = self._last_rate[2] if self._last_rate is not None else 0.0
            self._predict_yaw(dt, 0.0)
            self._Pyy += (last_z * dt) ** 2
            self._last_rate = None
            self._history.clear()
            self._history.append((t, quat.yaw(self._q) - self._yaw_corrections))
            return self.estimate()
        self._window.push((*gyro, math.hypot(*accel)))
        self._peak_rate = max(
            abs(gyro[2] - self._bias[2]), self._peak_rate * math.exp(-dt / _PEAK_RATE_MEMORY_S)
        )
        if dt > 1.5 * self._nominal_dt:
            # Samples lost: the rotation in between is known only to within the recent peak
            # rate times the missing time.
            self.missing_s += dt - self._nominal_dt
            self._Pyy += (self._peak_rate * (dt - self._nominal_dt)) ** 2
        b = self._bias
        rate = (gyro[0] - b[0], gyro[1] - b[1], gyro[2] - b[2])
        correction = self._tilt_correction(accel, rate[2], dt, t - self._t_start)
        # Trapezoidal: the mean of this and the previous rate (point-sampled gyros).
        last = self._last_rate if self._last_rate is not None else rate
        self._last_rate = rate
        step = [(0.5 * (rate[i] + last[i]) + correction[i]) * dt for i in range(3)]
        self._q = quat.normalized(quat.multiply(self._q, quat.from_rotation_vector(*step)))
        self._predict_yaw(dt, 0.5 * abs(rate[2] - last[2]) * dt)
        self._still = self._window.still(cfg.still_gyro_std, cfg.still_accel_std)
        if self._still:
            self._update_still(gyro, dt)
        self._history.append((t, quat.yaw(self._q) - self._yaw_corrections))
        while self._pending_mag and self._pending_mag[0][0] <= t:
            self._fuse_mag(*self._pending_mag.popleft())
        return self.estimate()

    def _start(self, accel) -> None:
        """Initial tilt from the accelerometer, yaw 0 (or the first magnetometer's)."""
        self._accel_lp = list(accel)
        n = math.hypot(*accel)
        up = (accel[0] / n, accel[1] / n, accel[2] / n)
        # The rotation taking the measured up direction (body) onto world up: yaw-free.
        axis = _cross(up, _UP)
        s = math.hypot(*axis)
        if s > 1e-12:
            angle = math.atan2(s, up[2])
            self._q = quat.from_rotation_vector(*(a / s * angle for a in axis))

    def _tilt_correction(
        self, accel, yaw_rate: float, dt: float, age_s: float
    ) -> tuple[float, float, float]:
        """Mahony accelerometer term (rad/s, body frame); updates the x/y bias.

        yaw_rate: the bias-corrected z rate (rad/s), low-passed like the accelerometer: the
        correction fades out in a turn.
        age_s: time since the first sample. Within startup_s the gain starts higher (so a tilt
        taken from a first sample that was not at rest converges in about a second) and the
        bias integral waits (else it would take that convergence for a bias and keep it).
        """
        cfg = self.config
        starting = age_s < cfg.startup_s
        tilt_gain = cfg.tilt_gain
        if starting:
            share = age_s / cfg.startup_s
            tilt_gain = cfg.startup_tilt_gain + share * (cfg.tilt_gain - cfg.startup_tilt_gain)
        alpha = dt / (cfg.accel_lowpass_s + dt)
        lp = self._accel_lp
        for i in range(3):
            lp[i] += alpha * (accel[i] - lp[i])
        self._yaw_rate_lp += alpha * (yaw_rate - self._yaw_rate_lp)
        norm = math.hypot(*lp)
        departure = abs(norm - cfg.gravity_m_s2) / cfg.gravity_m_s2
        weight = min(
            1.0,
            max(
                0.0, (cfg.accel_gate_high - departure) / (cfg.accel_gate_high - cfg.accel_gate_low)
            ),
        ) * max(0.0, 1.0 - abs(self._yaw_rate_lp) / cfg.turn_gate_rad_s)
        self._accel_weight = weight
        up_est = quat.rotate_inverse(self._q, _UP)
        error = (
            _cross((lp[0] / norm, lp[1] / norm, lp[2] / norm), up_est)
            if norm > 0.0
            else (0.0, 0.0, 0.0)
        )
        gain = weight * tilt_gain
        # Tilt variance: a first-order filter of gain k driven by gyro noise, corrected by
        # the accelerometer's residual direction error.
        residual = error[0] ** 2 + error[1] ** 2 + error[2] ** 2
        self._tilt_var += (
            cfg.gyro_noise_density**2 + gain**2 * residual - 2.0 * gain * self._tilt_var
        ) * dt
        self._tilt_var = max(self._tilt_var, 1e-12)
        k = 0.0 if starting else weight * cfg.tilt_bias_gain * dt
        self._bias[0] -= k * error[0]
        self._bias[1] -= k * error[1]
        return (gain * error[0], gain * error[1], gain * error[2])

    # --- yaw Kalman filter ------------------------------------------------------------

    def _yaw_bias_coupling(self) -> float:
        """d(world yaw rate)/d(body z rate): the world-z component of body z."""
        return quat.rotate(self._q, _UP)[2]

    def _predict_yaw(self, dt: float, integration_error_rad: float) -> None:
        """P <- F P F' + Q with F = [[1, -c dt], [0, 1]]."""
        cfg = self.config
        f = -dt * self._yaw_bias_coupling()
        Pyy = self._Pyy + 2.0 * f * self._Pyb + f * f * self._Pbb
        self._Pyy = Pyy + cfg.gyro_noise_density**2 * dt + integration_error_rad**2
        self._Pyb += f * self._Pbb
        self._Pbb += cfg.gyro_bias_walk**2 * dt

    def _correct(self, innovation: float, on_yaw: bool, r: float) -> None:
        """Kalman update with a measurement of the yaw error (on_yaw) or the z bias error."""
        Pyy, Pyb, Pbb = self._Pyy, self._Pyb, self._Pbb
        if on_yaw:
            S = Pyy + r
            ky, kb = Pyy / S, Pyb / S
        else:
            S = Pbb + r
            ky, kb = Pyb / S, Pbb / S
        self._turn(ky * innovation)
        self._bias[2] += kb * innovation
        # Joseph form for H = e_yaw or e_bias: P' = (I - K H) P (I - K H)' + K K' r.
        if on_yaw:
            a, b = 1.0 - ky, -kb
            self._Pyy = a * a * Pyy + ky * ky * r
            self._Pyb = a * (b * Pyy + Pyb) + ky * kb * r
            self._Pbb = b * b * Pyy + 2.0 * b * Pyb + Pbb + kb * kb * r
        else:
            a, b = -ky, 1.0 - kb
            self._Pyy = Pyy + 2.0 * a * Pyb + a * a * Pbb + ky * ky * r
            self._Pyb = b * (Pyb + a * Pbb) + ky * kb * r
            self._Pbb = b * b * Pbb + kb * kb * r

    def _turn(self, yaw_rad: float) -> None:
        """Correct the yaw by yaw_rad (a rotation about world z)."""
        self._q = quat.normalized(quat.multiply(quat.about_z(yaw_rad), self._q))
        self._yaw_corrections += yaw_rad

    def _yaw_at(self, t: float) -> float | None:
        """The estimated yaw at a recent stamp t (None if older than the history)."""
        history = self._history
        if not history or t < history[0][0]:
            return None
        if t >= history[-1][0]:
            last_z = self._last_rate[2] if self._last_rate is not None else 0.0
            return quat.yaw(self._q) + (t - history[-1][0]) * last_z
        i = len(history) - 1
        while history[i - 1][0] > t:
            i -= 1
        (t0, y0), (t1, y1) = history[i - 1], history[i]
        y1 = y0 + float(wrap_angle(y1 - y0))
        return y0 + (y1 - y0) * (t - t0) / (t1 - t0) + self._yaw_corrections

    def _update_still(self, gyro, dt: float) -> None:
        """Zero angular rate: the rate measured is the bias (plus noise).

        z through the yaw Kalman filter; x and y by a low-pass over the stillness window.
        """
        alpha = dt / self.config.still_window_s
        self._bias[0] += alpha * (gyro[0] - self._bias[0])
        self._bias[1] += alpha * (gyro[1] - self._bias[1])
        r = self.config.gyro_noise_density**2 / dt
        self._correct(gyro[2] - self._bias[2], on_yaw=False, r=r)

    # --- magnetometer -----------------------------------------------------------------

    def update_mag(self, t: float, mag) -> str:
        """Correct yaw with a magnetometer sample (T, IMU frame).

        Returns MAG_USED, MAG_REJECTED (disagrees with the heading beyond the gate: magnetic
        disturbance), MAG_TOO_OLD (stamped more than HISTORY_S before the last IMU sample),
        MAG_PENDING (stamped after the last IMU sample: fused when the IMU gets there) or
        MAG_OFF (use_mag false). A late sample is compared with the yaw at its stamp.
        mag_used_total, mag_rejected_total and t_mag_used count the outcomes.
        """
        reason = self.check_mag(t, mag)
        if reason:
            raise ValueError(reason)
        self.t_mag = t
        if not self.config.use_mag:
            return MAG_OFF
        if t > self.t:
            self._pending_mag.append((t, tuple(mag)))
            return MAG_PENDING
        return self._fuse_mag(t, mag)

    def _fuse_mag(self, t: float, mag) -> str:
        yaw_then = self._yaw_at(t)
        if yaw_then is None:
            return MAG_TOO_OLD
        hard = self.config.mag_bias_t
        world = quat.rotate(self._q, (mag[0] - hard[0], mag[1] - hard[1], mag[2] - hard[2]))
        horizontal = math.hypot(world[0], world[1])
        if horizontal < 1e-9:
            self.mag_rejected_total += 1
            return MAG_REJECTED
        # Field direction in the current level frame, then the heading it gives at stamp t.
        field_in_body = math.atan2(world[1], world[0]) - quat.yaw(self._q)
        measured = math.pi / 2.0 - self.config.declination_rad - field_in_body
        innovation = float(wrap_angle(measured - yaw_then))
        r = (self.config.mag_noise_t / horizontal) ** 2
        if not self._mag_initialized:
            self._turn(innovation)
            self._Pyy, self._Pyb = r, 0.0
            self._mag_initialized = True
            return self._used(t)
        if innovation**2 > self.config.mag_gate_sigma**2 * (self._Pyy + r):
            self._mag_rejections += 1
            self.mag_rejected_total += 1
            if self._mag_rejections < self.config.mag_gate_count:
                return MAG_REJECTED
            # The magnetometer has disagreed for long: the filter's own yaw is the suspect.
            self._Pyy = max(self._Pyy, innovation**2)
        self._mag_rejections = 0
        self._correct(innovation, on_yaw=True, r=r)
        return self._used(t)

    def _used(self, t: float) -> str:
        self.mag_used_total += 1
        self.t_mag_used = t
        return MAG_USED

    # --- output -----------------------------------------------------------------------

    def estimate(self) -> AhrsEstimate:
        """The current state."""
        w, x, y, z = self._q
        return AhrsEstimate(
            t=self.t if self.t is not None else math.nan,
            quaternion_xyzw=(x, y, z, w),
            yaw_rad=float(wrap_angle(quat.yaw(self._q))),
            yaw_variance_rad2=self._Pyy,
            tilt_variance_rad2=self._tilt_var,
            gyro_bias_rad_s=tuple(self._bias),
            bias_variance=self._Pbb,
            reference=REFERENCE_ENU if self.config.use_mag else REFERENCE_START,
            still=self._still,
            accel_weight=self._accel_weight,
        )
