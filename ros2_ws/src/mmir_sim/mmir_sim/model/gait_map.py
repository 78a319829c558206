"""The model's command curves: speed against crank frequency, yaw rate against frequency and angle.

Computed by simulating the robot (with any effects) and returned as the data types of
:mod:`mmir_robot.curves`, which the command mapping and odometry of both backends use.
``mmir-model curves`` writes them as mmir_description's tables; the simulator node
computes them live for its robot, surface and effects. The runs are independent:
speed_points and turn_points list them, forward_speed_at and yaw_rate_at make one, and
speed_curve_from and turn_curves_from assemble the results (mmir-model curves runs them as
one batch over every surface).
"""

from __future__ import annotations

import math

import numpy as np

from mmir_robot.curves import CommandCurves, SpeedCurve, TurnCurves

from .commands import CommandSchedule
from .effects import Effect
from .metrics import average_path_velocity
from .parameters import ModelParameters
from .simulate import simulate

SPEED_POINTS = 13  # frequencies from 0 to the maximum
SPEED_RUN_S = 4.0
TURN_FREQUENCIES = 7
TURN_ANGLES = 7  # per side, from 0 to the servo's limit
TURN_RUN_S = 3.0
TURN_SKIP_S = 1.0  # start-up left out of the yaw rate
HOW = (
    f'Speed: straight runs of {SPEED_RUN_S:g} s from rest at {SPEED_POINTS} frequencies. '
    f'Yaw rate: straight-start runs of {TURN_RUN_S:g} s at {TURN_FREQUENCIES} frequencies x '
    f'{TURN_ANGLES} angles per side, heading change over whole cycles after '
    f'{TURN_SKIP_S:g} s.'
)


def _frequencies(params: ModelParameters, count: int) -> np.ndarray:
    return np.linspace(0.0, params.max_crank_hz, count)


def _angles(params: ModelParameters) -> np.ndarray:
    """Servo angles from 0 to the limit; one angle, 0, for a robot without a servo."""
    if params.max_theta_rad > 0.0:
        return np.linspace(0.0, params.max_theta_rad, TURN_ANGLES)
    return np.zeros(1)


def speed_points(params: ModelParameters) -> list[float]:
    """The crank frequencies (Hz) of the speed curve's runs (0 Hz needs none)."""
    return [float(f) for f in _frequencies(params, SPEED_POINTS)[1:]]


def turn_points(params: ModelParameters) -> list[tuple[float, float]]:
    """(crank Hz, signed angle in rad) of the turn curves' runs, left then right per cell."""
    return [
        (float(f), sign * float(theta))
        for f in _frequencies(params, TURN_FREQUENCIES)[1:]
        for theta in _angles(params)[1:]
        for sign in (1.0, -1.0)
    ]


def forward_speed_at(params: ModelParameters, effects, crank_hz: float) -> float:
    """Average forward speed (m/s) of a straight run of SPEED_RUN_S from rest.

    Along the robot's own heading: with a servo offset a "straight" run curves.
    """
    run = simulate(params, CommandSchedule.constant(crank_hz), SPEED_RUN_S, effects=effects)
    return average_path_velocity(run.t, run.poses, np.full(run.t.size, crank_hz))


def yaw_rate_at(params: ModelParameters, effects, crank_hz: float, theta_rad: float) -> float:
    """Average yaw rate (rad/s) of the electronics module over whole cycles after start-up."""
    run = simulate(
        params,
        CommandSchedule.constant(crank_hz, theta_rad),
        TURN_RUN_S,
        effects=effects,
        sample_hz=100.0,
    )
    span = math.floor((TURN_RUN_S - TURN_SKIP_S) * crank_hz) / crank_hz
    yaw = np.unwrap(run.poses[:, 2])
    return float(
        (np.interp(TURN_SKIP_S + span, run.t, yaw) - np.interp(TURN_SKIP_S, run.t, yaw)) / span
    )


def speed_curve_from(params: ModelParameters, speeds) -> SpeedCurve:
    """The speed curve from the speeds (m/s) at speed_points, in order."""
    values = np.concatenate([[0.0], np.asarray(speeds, dtype=float)])
    return SpeedCurve(
        _frequencies(params, SPEED_POINTS), np.maximum.accumulate(np.maximum(values, 0.0))
    )


def turn_curves_from(params: ModelParameters, yaw_rates) -> TurnCurves:
    """The turn curves from the yaw rates (rad/s) at turn_points, in order.

    Right-turn rates are stored positive (the negated rate of the run to the right).
    """
    frequencies = _frequencies(params, TURN_FREQUENCIES)
    angles = _angles(params)
    left = np.zeros((frequencies.size, angles.size))
    right = np.zeros_like(left)
    rates = iter(yaw_rates)
    for i in range(1, frequencies.size):
        for j in range(1, angles.size):
            left[i, j] = next(rates)
            right[i, j] = -next(rates)
    return TurnCurves(frequencies, angles, left, right)


def speed_curve(params: ModelParameters, effects: tuple[Effect, ...] | list = ()) -> SpeedCurve:
    """Average forward speed at SPEED_POINTS frequencies from 0 to the robot's maximum."""
    return speed_curve_from(
        params, [forward_speed_at(params, effects, f) for f in speed_points(params)]
    )


def turn_curves(params: ModelParameters, effects: tuple[Effect, ...] | list = ()) -> TurnCurves:
    """Yaw rate at TURN_FREQUENCIES frequencies x TURN_ANGLES angles to each side.

    A robot without a servo (max_theta_rad 0) gets one angle, 0, and no runs.
    """
    return turn_curves_from(
        params, [yaw_rate_at(params, effects, f, theta) for f, theta in turn_points(params)]
    )


def command_curves(
    params: ModelParameters, effects: tuple[Effect, ...] | list = ()
) -> CommandCurves:
    """Both curves of the robot on the surface of params, with effects."""
    return CommandCurves(
        params.robot, params.surface, speed_curve(params, effects), turn_curves(params, effects)
    )
