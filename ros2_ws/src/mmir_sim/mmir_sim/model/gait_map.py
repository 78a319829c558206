"""The model's command curves: speed against crank frequency, yaw rate against frequency and angle.

Computed by simulating the robot (with any effects) and returned as the data types of
:mod:`mmir_robot.curves`, which the command mapping and odometry of both backends use.
``mmir-model curves`` writes them as mmir_description's tables; the simulator node
computes them live for its robot, surface and effects.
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


def speed_curve(params: ModelParameters, effects: tuple[Effect, ...] | list = ()) -> SpeedCurve:
    """Average forward speed at SPEED_POINTS frequencies from 0 to the robot's maximum."""
    frequencies = np.linspace(0.0, params.max_crank_hz, SPEED_POINTS)
    speeds = [0.0]
    for f in frequencies[1:]:
        run = simulate(params, CommandSchedule.constant(float(f)), SPEED_RUN_S, effects=effects)
        # Along the robot's own heading: with a servo offset a "straight" run curves.
        speeds.append(average_path_velocity(run.t, run.poses, np.full(run.t.size, f)))
    return SpeedCurve(frequencies, np.maximum.accumulate(np.maximum(np.array(speeds), 0.0)))


def _yaw_rate(params, effects, crank_hz: float, theta_rad: float) -> float:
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


def turn_curves(params: ModelParameters, effects: tuple[Effect, ...] | list = ()) -> TurnCurves:
    """Yaw rate at TURN_FREQUENCIES frequencies x TURN_ANGLES angles to each side.

    A robot without a servo (max_theta_rad 0) gets one angle, 0, and no runs.
    """
    frequencies = np.linspace(0.0, params.max_crank_hz, TURN_FREQUENCIES)
    angles = (
        np.linspace(0.0, params.max_theta_rad, TURN_ANGLES)
        if params.max_theta_rad > 0.0
        else np.zeros(1)
    )
    left = np.zeros((frequencies.size, angles.size))
    right = np.zeros_like(left)
    for i, f in enumerate(frequencies[1:], start=1):
        for j, theta in enumerate(angles[1:], start=1):
            left[i, j] = _yaw_rate(params, effects, float(f), float(theta))
            right[i, j] = -_yaw_rate(params, effects, float(f), -float(theta))
    return TurnCurves(frequencies, angles, left, right)


def command_curves(
    params: ModelParameters, effects: tuple[Effect, ...] | list = ()
) -> CommandCurves:
    """Both curves of the robot on the surface of params, with effects."""
    return CommandCurves(
        params.robot, params.surface, speed_curve(params, effects), turn_curves(params, effects)
    )
