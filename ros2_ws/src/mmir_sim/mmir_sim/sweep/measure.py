"""One design point simulated and measured: the numbers a sweep's table holds.

Every measure is taken after SKIP_S of start-up from rest, over whole crank
cycles where it is an average:

- speed_m_s: average forward velocity of the modules' midpoint along the
  robot's own heading (Table II's measure on a straight run; on a turn, the
  progress along the path); body_lengths_per_s: that over the
  robot's length, both modules end to end (Table III's measure: 0.689 1/s
  for MMIR V2's 137.9 mm/s over 200 mm); distance_per_cycle_m: speed over
  the crank frequency;
- slip shares: the share of time each module's longitudinal contact slides
  forward and backward (the rest it sticks); back_slip_percent: each
  module's backward speed peak as a share of its forward speed peak (the
  paper's slip measure, Section 7.2.1.1);
- peak_module_speed_m_s: the faster module's peak forward speed;
- yaw_rate_deg_s: the electronics module's heading change over whole cycles
  per second (kept where the sweep steers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mmir_description.params import load_robot

from ..model import (
    CommandSchedule,
    ModelParameters,
    back_slip_percent,
    peak_module_speed,
    simulate,
)
from ..model import layout as L
from ..model.metrics import average_path_velocity
from .grid import design_effects, design_params

SKIP_S = 1.0
MODULES = ('electronics', 'motor')
MEASURES = {  # column: (unit, what it is), in table order
    'speed_m_s': ('m/s', 'average forward speed'),
    'body_lengths_per_s': ('1/s', 'body lengths per second'),
    'distance_per_cycle_m': ('m', 'distance per crank cycle'),
    'slip_forward_share_electronics': ('1', 'electronics module sliding forward'),
    'slip_back_share_electronics': ('1', 'electronics module sliding backward'),
    'slip_forward_share_motor': ('1', 'motor module sliding forward'),
    'slip_back_share_motor': ('1', 'motor module sliding backward'),
    'back_slip_percent_electronics': ('%', 'electronics backward peak / forward peak'),
    'back_slip_percent_motor': ('%', 'motor backward peak / forward peak'),
    'peak_module_speed_m_s': ('m/s', 'peak module speed'),
    'yaw_rate_deg_s': ('deg/s', 'turning rate'),
}


@dataclass
class SweepSetup:
    """What every point of a sweep shares: the base models, fixed effects, run length."""

    robot: str
    base: dict[str, ModelParameters]  # surface -> base-model parameters
    fixed_effects: list[tuple[str, dict]]  # (effect, {parameter: value}) always on
    duration_s: float
    body_length_m: float

    @classmethod
    def create(
        cls, robot: str, surfaces: list[str], fixed_effects, duration_s: float
    ) -> SweepSetup:
        """Load the robot on each surface."""
        spec = load_robot(robot)
        return cls(
            robot,
            {s: ModelParameters.load(robot, s) for s in surfaces},
            list(fixed_effects),
            duration_s,
            spec.electronics.length_m + spec.motor.length_m,
        )


def _whole_cycles(t: np.ndarray, crank_hz: float, duration_s: float) -> tuple[float, float]:
    """(start, end) s of the whole cycles after start-up."""
    start = min(SKIP_S, 0.5 * duration_s)
    span = duration_s - start
    if crank_hz > 0.0 and span * crank_hz >= 1.0:
        span = math.floor(span * crank_hz) / crank_hz
    return start, start + span


def measure_point(point: dict, setup: SweepSetup) -> dict:
    """Simulate one point ({'surface', 'crank_hz', 'theta_deg', names...}) and measure it."""
    params = design_params(setup.base[point['surface']], point)
    effects = design_effects(setup.fixed_effects, point)
    crank_hz = point['crank_hz']
    run = simulate(
        params,
        CommandSchedule.constant(crank_hz, math.radians(point['theta_deg'])),
        setup.duration_s,
        effects=effects,
    )
    speed = average_path_velocity(run.t, run.poses, np.full(run.t.size, crank_hz), SKIP_S)
    keep = run.t >= min(SKIP_S, 0.5 * setup.duration_s)
    out = {
        'speed_m_s': speed,
        'body_lengths_per_s': speed / setup.body_length_m,
        'distance_per_cycle_m': speed / crank_hz if crank_hz > 0.0 else 0.0,
    }
    for module, contact in zip(MODULES, (L.CONTACT_1L, L.CONTACT_2L), strict=True):
        modes = run.modes[keep, contact]
        out[f'slip_forward_share_{module}'] = float(np.mean(modes == L.SLIDE_POS))
        out[f'slip_back_share_{module}'] = float(np.mean(modes == L.SLIDE_NEG))
    for module, percent in zip(
        MODULES, back_slip_percent(run.velocities, run.t, SKIP_S), strict=True
    ):
        out[f'back_slip_percent_{module}'] = percent
    out['peak_module_speed_m_s'] = peak_module_speed(run.velocities, run.t, SKIP_S)
    start, end = _whole_cycles(run.t, crank_hz, setup.duration_s)
    yaw = np.unwrap(run.poses[:, 2])
    out['yaw_rate_deg_s'] = math.degrees(
        (np.interp(end, run.t, yaw) - np.interp(start, run.t, yaw)) / (end - start)
    )
    return out
