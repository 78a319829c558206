"""Advance the model in small increments as commands arrive (for the nodes).

:func:`simulate` runs a whole schedule at once; a simulator node or the MCU
emulator instead learns its commands as it goes. :class:`ModelStepper` keeps
the model's state between calls and also returns what the IMU measured over
each increment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel
from . import layout as L
from .effects import Effect
from .hooks import kernel_hooks
from .imu import specific_force_at
from .parameters import ModelParameters
from .simulate import apply_effects
from .slider_crank import extension


@dataclass(frozen=True)
class ModelSample:
    """The model at the end of one increment.

    poses/velocities: x1, y1, phi1, x2, y2, phi2 and their rates (m, rad, m/s,
    rad/s); crank_angle (rad, 0 = full extension), crank_rate (rad/s), theta
    (servo angle, rad), slider_extension_m (m); modes/friction_n per contact
    (layout.CONTACT_NAMES); specific_force (m/s^2) and angular_rate (rad/s) in
    the IMU frame, averaged over the increment as a sampled IMU reports them.
    """

    t: float
    poses: np.ndarray
    velocities: np.ndarray
    crank_angle: float
    crank_rate: float
    theta: float
    slider_extension_m: float
    modes: np.ndarray
    friction_n: np.ndarray
    specific_force: np.ndarray
    angular_rate: np.ndarray


class ModelStepper:
    """The model advanced by :meth:`advance`, commands held over each increment."""

    def __init__(
        self,
        params: ModelParameters,
        effects: tuple[Effect, ...] | list = (),
        max_step_s: float = 1.0 / 800.0,
        initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        imu_lever_arm_m: tuple[float, float] = (0.0, 0.0),
    ):
        self.params = apply_effects(params, effects)
        self._p, self._fr = self.params.kernel_arrays()
        self._hooks = kernel_hooks(effects)
        self.max_step_s = max_step_s
        self.lever_arm = imu_lever_arm_m
        x2, y2, phi2 = initial_pose
        ext = extension(0.0, self.params.crank_radius_m, self.params.coupler_length_m)
        pose0 = np.array(
            [x2 + ext * math.cos(phi2), y2 + ext * math.sin(phi2), phi2, x2, y2, phi2]
        )
        self._state = kernel.initial_state(pose0, 0.0, 0.0, 0.0)
        self._modes = np.zeros(L.MAX_CONTACTS, np.int8)
        self.t = 0.0

    def clamp(self, crank_hz: float, theta_rad: float) -> tuple[float, float]:
        """Commands limited to the robot's ranges."""
        return (
            min(max(crank_hz, 0.0), self.params.max_crank_hz),
            min(max(theta_rad, -self.params.max_theta_rad), self.params.max_theta_rad),
        )

    def advance(self, duration_s: float, crank_hz: float, theta_rad: float) -> ModelSample:
        """Run duration_s seconds with these commands (clamped to the robot's limits)."""
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ValueError(f'duration must be finite and > 0, got {duration_s}')
        if not (math.isfinite(crank_hz) and math.isfinite(theta_rad)):
            raise ValueError('commands must be finite')
        crank_hz, theta_rad = self.clamp(crank_hz, theta_rad)
        n_sub = max(1, math.ceil(duration_s / self.max_step_s))
        h = duration_s / n_sub
        cmd_t = np.array([self.t, self.t + duration_s])
        states, modes, _ = kernel.integrate(
            self._p,
            self._fr,
            cmd_t,
            np.full(2, crank_hz),
            np.full(2, theta_rad),
            h,
            2,
            n_sub,
            self._state,
            self._modes,
            self.t,
            self._hooks,
        )
        before, after = states[0], states[1]
        self._state, self._modes = after.copy(), modes[1].copy()
        self.t += duration_s
        vel0 = before[kernel.VEL : kernel.VEL + 3]
        vel1 = after[kernel.VEL : kernel.VEL + 3]
        omega = (after[kernel.POSE + 2] - before[kernel.POSE + 2]) / duration_s
        force = specific_force_at(
            after[kernel.POSE + 2],
            (vel1[:2] - vel0[:2]) / duration_s,
            (vel1[2] - vel0[2]) / duration_s,
            omega,
            self.lever_arm,
        )
        return ModelSample(
            t=self.t,
            poses=after[kernel.POSE : kernel.POSE + 6].copy(),
            velocities=after[kernel.VEL : kernel.VEL + 6].copy(),
            crank_angle=float(after[kernel.PSI]),
            crank_rate=float(after[kernel.RATE]),
            theta=float(after[kernel.THETA]),
            slider_extension_m=float(
                extension(
                    after[kernel.PSI], self.params.crank_radius_m, self.params.coupler_length_m
                )
            ),
            modes=modes[1, : L.N_CONTACTS].copy(),
            friction_n=after[kernel.FORCE : kernel.FORCE + L.N_CONTACTS].copy(),
            specific_force=force,
            angular_rate=np.array([0.0, 0.0, omega]),
        )
