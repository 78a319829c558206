"""The steering trim: the relative angle at which MMIR crawls straight, learned as it drives.

The robot turns by crawling with its modules at an angle, so its path's curvature kappa (rad/m)
grows with the servo angle theta: kappa = a (theta - theta_0). A servo offset or an uneven mass
split moves theta_0, the angle of a straight path; the trim is theta_0. Every ``window_m`` of
travel during which the servo held still (its angle varied by less than ``steady_rad``), but
the first such window after it moved (the curvature still settles), the heading's change
over the distance gives one (theta, kappa) point; a least-squares line through the recent
points (each ``memory_m`` of travel halves a point's weight), pulled towards a prior slope
(1 / ``turn_length_m``) and a zero trim by a little pseudo-data, gives a and
theta_0 = -b / a. Only windows curving less than 0.15 rad of angle's worth (a radius of
more than about 27 cm for MMIR V2) count: tighter turns curve less than the line says, and a
long circle would pull its intercept away. Near a straight path kappa is small, so theta_0
hardly depends on the slope: the points that matter most are those the robot drives most.
Unlike integrating the heading error, this does not wind up after a turn: the error's decay
towards a new setpoint is curvature the line expects from the angle commanded.

Plain Python, no ROS; SI units (m, rad).
"""

from __future__ import annotations

import math

PRIOR_POINTS = 0.5  # weight of the prior slope and trim, in points' worth
LINEAR_RAD = 0.15  # windows curving more than this angle's worth are left out (not linear)


class CurvatureTrim:
    """Learns theta_0 from samples of distance travelled, heading, command and servo angle.

    window_m: travel per point (m); memory_m: travel that halves a point's weight (m);
    steady_rad: the servo's spread within a window that still counts as still (rad);
    turn_length_m: the prior slope's length (curvature = angle / length); max_trim_rad:
    the trim is clipped to +-this (rad).
    """

    def __init__(
        self,
        window_m: float = 0.03,
        memory_m: float = 0.6,
        steady_rad: float = 0.02,
        turn_length_m: float = 0.04,
        max_trim_rad: float = 0.15,
    ):
        self.window_m = window_m
        self.steady_rad = steady_rad
        self.max_trim_rad = max_trim_rad
        self.keep = 0.5 ** (window_m / memory_m)  # a point's weight after one more window
        self.prior_slope = 1.0 / turn_length_m
        self.max_curvature = LINEAR_RAD * self.prior_slope
        # Weighted sums over points: n, theta, kappa, theta^2, theta kappa.
        self._sums = [0.0] * 5
        self._start: tuple[float, float] | None = None  # (distance, heading) at window start
        self._servo_range = (0.0, 0.0)  # lowest and highest servo angle in the window
        self._commands = (0.0, 0)  # sum and count of the commands in the window
        self._settled = False  # a window has passed since the servo last moved
        self.trim_rad = 0.0
        self.points = 0

    def add(
        self, distance_m: float, heading_rad: float, command_rad: float, servo_rad: float
    ) -> None:
        """A sample: distance travelled so far (m), heading, commanded and measured angle (rad).

        The line is in the command's terms (the trim is added to commands); the measured angle
        only says whether the servo held still.
        """
        if self._start is not None:
            low, high = self._servo_range
            low, high = min(low, servo_rad), max(high, servo_rad)
            if high - low <= self.steady_rad:
                self._servo_range = (low, high)
                self._commands = (self._commands[0] + command_rad, self._commands[1] + 1)
                travelled = distance_m - self._start[0]
                if travelled < self.window_m:
                    return
                kappa = math.remainder(heading_rad - self._start[1], math.tau) / travelled
                if self._settled and abs(kappa) <= self.max_curvature:
                    self._add_point(self._commands[0] / self._commands[1], kappa)
                self._settled = True
            else:
                # The servo moved, and swung the module with it: start again from here, and
                # leave the next window out too (the path's curvature still settles in it).
                self._settled = False
        self._start = (distance_m, heading_rad)
        self._servo_range = (servo_rad, servo_rad)
        self._commands = (command_rad, 1)

    def _add_point(self, theta: float, kappa: float) -> None:
        sums = [self.keep * value for value in self._sums]
        for i, value in enumerate((1.0, theta, kappa, theta * theta, theta * kappa)):
            sums[i] += value
        self._sums = sums
        self.points += 1
        self.trim_rad = self._solve()

    def _solve(self) -> float:
        """theta_0 of the line kappa = a theta + b through the points and the prior."""
        n, st, sk, stt, stk = self._sums
        # Prior pseudo-data: PRIOR_POINTS of slope prior_slope through theta_0 = 0 (b = 0),
        # spread over +-0.1 rad so that they carry the slope.
        spread = 0.1
        p = PRIOR_POINTS
        n += p
        stt += p * spread * spread
        stk += p * spread * spread * self.prior_slope
        determinant = n * stt - st * st
        if determinant <= 0.0:
            return self.trim_rad
        a = (n * stk - st * sk) / determinant
        b = (sk - a * st) / n
        if a <= 0.0:
            return self.trim_rad  # a path that curves against the servo: not this robot
        return min(max(-b / a, -self.max_trim_rad), self.max_trim_rad)
