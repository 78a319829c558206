"""Numeric parameters of one simulation, built from mmir_description's data.

:class:`ModelParameters` is the one structure effects modify and the kernel
reads. Fields are SI; ``friction`` is the per-contact friction table whose
columns are named in :mod:`.layout`.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from mmir_description.params import (
    ParameterError,
    RobotSpec,
    SurfaceSpec,
    load_robot,
    load_surface,
)
from mmir_robot.earth import STANDARD_GRAVITY

from . import layout as L


@dataclass
class ModelParameters:
    """Everything the dynamic model needs, in SI units.

    Attributes other than ``friction`` are scalars; ``friction`` has one row
    per contact (electronics L/T, motor L/T) and the columns of layout.
    """

    robot: str
    surface: str
    mass1_kg: float
    mass2_kg: float
    inertia1_kg_m2: float
    inertia2_kg_m2: float
    normal1_n: float
    normal2_n: float
    crank_radius_m: float
    coupler_length_m: float
    servo_rate_rad_s: float
    max_theta_rad: float
    max_crank_hz: float
    theta_offset_rad: float = 0.0
    theta_gain_left: float = 1.0
    theta_gain_right: float = 1.0
    motor_stall_torque_n_m: float = 0.0  # 0: ideal drive, the crank follows its command
    motor_no_load_speed_rad_s: float = 0.0
    crank_inertia_kg_m2: float = 0.0
    backlash_gap_m: float = 0.0
    motor_rating: tuple[float, float] | None = None  # rated stall torque (N m), no-load (rad/s)
    friction: np.ndarray = field(default_factory=lambda: np.zeros((L.N_CONTACTS, L.N_FRICTION)))

    @classmethod
    def from_specs(cls, robot: RobotSpec, surface: SurfaceSpec) -> 'ModelParameters':
        """Parameters of the paper's base model.

        Nominal masses, and Coulomb friction with Table I's static
        coefficients in every direction (no slopes).
        """
        m1 = robot.electronics.mass_kg
        m2 = robot.motor.mass_kg
        servo_rate = robot.servo.max_speed_rad_s if robot.servo else 0.0
        return cls(
            robot=robot.name,
            surface=surface.name,
            mass1_kg=m1,
            mass2_kg=m2,
            inertia1_kg_m2=robot.electronics.yaw_inertia_kg_m2,
            inertia2_kg_m2=robot.motor.yaw_inertia_kg_m2,
            normal1_n=m1 * STANDARD_GRAVITY,
            normal2_n=m2 * STANDARD_GRAVITY,
            crank_radius_m=robot.slider_crank.crank_radius_m,
            coupler_length_m=robot.slider_crank.coupler_length_m,
            servo_rate_rad_s=servo_rate,
            max_theta_rad=robot.max_theta_rad,
            max_crank_hz=robot.slider_crank.max_crank_hz,
            friction=coulomb_table(surface.static.F, surface.static.B, surface.static.T),
            motor_rating=None
            if robot.dc_motor is None
            else (robot.dc_motor.stall_torque_N_m, robot.dc_motor.no_load_speed_rad_s),
        )

    @classmethod
    def load(cls, robot: str, surface: str) -> 'ModelParameters':
        """Base-model parameters for a robot and surface named in mmir_description."""
        return cls.from_specs(load_robot(robot), load_surface(surface))

    def copy(self) -> 'ModelParameters':
        """An independent copy (the friction table included)."""
        return copy.deepcopy(self)

    def set_module_masses(self, mass1_kg: float, mass2_kg: float) -> None:
        """Change both modules' masses, scaling inertias and normal loads with them."""
        self.inertia1_kg_m2 *= mass1_kg / self.mass1_kg
        self.inertia2_kg_m2 *= mass2_kg / self.mass2_kg
        self.mass1_kg, self.mass2_kg = mass1_kg, mass2_kg
        self.normal1_n = mass1_kg * STANDARD_GRAVITY
        self.normal2_n = mass2_kg * STANDARD_GRAVITY

    def validate(self) -> None:
        """Raise ParameterError naming the first non-finite or impossible value."""
        for name in (
            'mass1_kg',
            'mass2_kg',
            'inertia1_kg_m2',
            'inertia2_kg_m2',
            'normal1_n',
            'normal2_n',
            'crank_radius_m',
            'coupler_length_m',
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(
                    f'model parameters: {name} must be finite and > 0, got {value}'
                )
        for name in (
            'servo_rate_rad_s',
            'theta_offset_rad',
            'theta_gain_left',
            'theta_gain_right',
        ):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(f'model parameters: {name} must be finite')
        for name in (
            'motor_stall_torque_n_m',
            'motor_no_load_speed_rad_s',
            'crank_inertia_kg_m2',
            'backlash_gap_m',
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(
                    f'model parameters: {name} must be finite and >= 0, got {value}'
                )
        if self.motor_stall_torque_n_m > 0.0 and not (
            self.motor_no_load_speed_rad_s > 0.0 and self.crank_inertia_kg_m2 > 0.0
        ):
            raise ParameterError(
                'model parameters: a crank motor needs a no-load speed and a crank inertia > 0'
            )
        if self.coupler_length_m <= self.crank_radius_m:
            raise ParameterError('model parameters: coupler_length_m must exceed crank_radius_m')
        if not np.all(np.isfinite(self.friction)):
            raise ParameterError('model parameters: friction table holds a NaN or inf')
        if np.any(self.friction[:, : L.MU_KINETIC_NEG + 1] < 0.0):
            raise ParameterError('model parameters: friction coefficients must be >= 0')

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The flat arrays (scalars, friction table) the kernel takes."""
        self.validate()
        p = np.zeros(L.N_PARAMS)
        p[L.MASS_1] = self.mass1_kg
        p[L.MASS_2] = self.mass2_kg
        p[L.INERTIA_1] = self.inertia1_kg_m2
        p[L.INERTIA_2] = self.inertia2_kg_m2
        p[L.NORMAL_1] = self.normal1_n
        p[L.NORMAL_2] = self.normal2_n
        p[L.CRANK_RADIUS] = self.crank_radius_m
        p[L.COUPLER_LENGTH] = self.coupler_length_m
        p[L.SERVO_RATE] = self.servo_rate_rad_s
        p[L.THETA_OFFSET] = self.theta_offset_rad
        p[L.THETA_GAIN_LEFT] = self.theta_gain_left
        p[L.THETA_GAIN_RIGHT] = self.theta_gain_right
        p[L.MOTOR_STALL_TORQUE] = self.motor_stall_torque_n_m
        p[L.MOTOR_NO_LOAD_SPEED] = self.motor_no_load_speed_rad_s
        p[L.CRANK_INERTIA] = self.crank_inertia_kg_m2
        p[L.BACKLASH_GAP] = self.backlash_gap_m
        return p, np.ascontiguousarray(self.friction, dtype=float)


def coulomb_table(mu_forward: float, mu_backward: float, mu_transverse: float) -> np.ndarray:
    """Friction table of pure Coulomb friction, the same on both modules."""
    table = np.zeros((L.N_CONTACTS, L.N_FRICTION))
    for longitudinal, transverse in ((L.CONTACT_1L, L.CONTACT_1T), (L.CONTACT_2L, L.CONTACT_2T)):
        table[longitudinal, [L.MU_STATIC_POS, L.MU_KINETIC_POS]] = mu_forward
        table[longitudinal, [L.MU_STATIC_NEG, L.MU_KINETIC_NEG]] = mu_backward
        table[
            transverse, [L.MU_STATIC_POS, L.MU_KINETIC_POS, L.MU_STATIC_NEG, L.MU_KINETIC_NEG]
        ] = mu_transverse
    table[:, L.STRIBECK_EXPONENT] = 2.0
    return table
