"""The robot's topics offline, for closed-loop tests and benchmarks of the controllers.

:class:`RobotLoop` adds to :class:`mmir_model_rig.ModelRig` what the stack computes on the
robot's side: the heading (mmir_ahrs.filter.AhrsFilter on the IMU and magnetometer, as
ahrs_node), the odometry (mmir_robot.odometry.CrankOdometry on the crank and gyro, as the
simulator's and the driver's odom, with the model's speed-frequency curve for the surface
alone: the effects stay hidden from it as from the backends' odometry) and the gait state;
each call advances one IMU period (5 ms) with the command held.
The controller under test sees only these, never the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mmir_ahrs.filter import AhrsConfig, AhrsFilter
from mmir_model_rig import ModelRig, RigSample
from mmir_robot.odometry import CrankOdometry
from mmir_sim.model.gait_map import speed_curve


@dataclass
class LoopSample:
    """What the topics carry after one IMU period: heading, odom and crank when published."""

    rig: RigSample
    heading_yaw_rad: float | None
    odom: tuple[float, float, float] | None  # x, y (m), yaw (rad), at the state rate


class RobotLoop:
    """ModelRig + heading estimation + odometry; the same keyword arguments as ModelRig."""

    def __init__(self, surface: str = 'carpet', **rig_options):
        self.rig = ModelRig(surface, **rig_options)
        speed = speed_curve(self.rig.params)  # as the backends: the effects are hidden
        x, y, yaw = rig_options.get('initial_pose', (0.0, 0.0, 0.0))
        extension = self.rig.params.crank_radius_m + self.rig.params.coupler_length_m
        self.odometry = CrankOdometry(
            speed.frequencies_hz,
            speed.speeds_m_s,
            0.1,
            self.rig.gyro_variance,
            (x + extension * math.cos(yaw), y + extension * math.sin(yaw), yaw),
        )
        self.ahrs = AhrsFilter(AhrsConfig())

    @property
    def t(self) -> float:
        """Simulated time (s)."""
        return self.rig.t

    def step(self, crank_hz: float, theta_rad: float) -> LoopSample:
        """One IMU period with this command."""
        sample = self.rig.step(crank_hz, theta_rad)
        estimate = self.ahrs.update_imu(sample.t_s, sample.accel, sample.gyro)
        if sample.mag is not None:
            self.ahrs.update_mag(sample.t_s, sample.mag)
        self.odometry.update(1.0 / 200.0, sample.crank_angle_rad, float(sample.gyro[2]))
        odom = None
        if sample.crank is not None:
            e = self.odometry.estimate()
            odom = (e.x_m, e.y_m, e.yaw_rad)
        return LoopSample(sample, float(estimate.yaw_rad), odom)


@dataclass
class NavigatorRun:
    """Outcome of :func:`run_navigator`: truth poses after the rest, per-goal results."""

    navigator: object
    truth: list  # (t, x1, y1, phi1, x2, y2, phi2) from the end of the rest
    reached: list  # per goal: (distance of base_link from it when done (m), seconds)
    states: list  # per goal: the navigator's final state name and reason


def run_navigator(
    config,
    seconds: float,
    operator=None,
    legs=(),
    rest_s: float = 5.0,
    surface: str = 'carpet',
    effects=None,
    seed: int = 2,
) -> NavigatorRun:
    """mmir_control's navigator (and slip estimator) closed on the model's topics.

    operator: a navigation.Command the operator sends from rest_s on (every 0.1 s); legs:
    (dx, dy) of successive goals (m), each from the previous goal, the first from base_link
    at rest_s. The navigator runs at 20 Hz, as the node's command_rate_hz.
    """
    from mmir_control.kinematics import SliderCrank
    from mmir_control.navigation import (
        DRIVING,
        FAILED,
        OVERRIDE,
        REACHED,
        STATE_NAMES,
        Command,
        Navigator,
    )
    from mmir_control.slip import SlipEstimator

    loop = RobotLoop(surface, effects=effects, seed=seed)
    params = loop.rig.params
    nav = Navigator(config, SliderCrank(params.crank_radius_m, params.coupler_length_m))
    estimator = SlipEstimator()
    command, pending, corner, started = Command(False, 0.0, 0.0), list(legs), None, 0.0
    run = NavigatorRun(nav, [], [], [])
    for k in range(loop.rig.samples(rest_s + seconds)):
        t = loop.t
        if k % 10 == 0:
            if operator is not None and t >= rest_s and k % 20 == 0:
                nav.on_operator(t, operator)
            command = nav.update(t)
            done = len(legs) - len(pending)
            if nav.state in (REACHED, FAILED) and len(run.reached) < done:
                x, y = run.truth[-1][1:3]
                run.reached.append((math.hypot(x - corner[0], y - corner[1]), t - started))
                run.states.append((STATE_NAMES[nav.state], nav.reason))
                if nav.state == FAILED:
                    break
            if pending and t >= rest_s and nav.state not in (DRIVING, OVERRIDE):
                corner = corner or nav.position()
                corner = (corner[0] + pending[0][0], corner[1] + pending[0][1])
                nav.set_goal(t, *corner)
                started = t
                pending.pop(0)
                command = nav.update(t)
            elif not pending and len(run.reached) == len(legs) and legs:
                break
        sample = loop.step(command.crank_hz if command.enable else 0.0, command.theta_rad)
        t_s = sample.rig.t_s
        nav.on_imu(t_s)
        nav.on_heading(t_s, sample.heading_yaw_rad)
        if sample.odom:
            nav.on_odom(t_s, *sample.odom)
            nav.on_crank(t_s, sample.rig.crank[0], sample.rig.crank[2])
            estimator.add_crank(t_s, *sample.rig.crank)
        for cycle in estimator.add_imu(t_s, float(sample.rig.accel[0]), loop.rig.accel_variance):
            if cycle.valid:
                nav.on_cycle(
                    cycle.t_start_s, cycle.t_end_s, cycle.distance_m, cycle.servo_angle_rad
                )
        if t_s >= rest_s:
            run.truth.append((t_s, *sample.rig.poses))
    return run
