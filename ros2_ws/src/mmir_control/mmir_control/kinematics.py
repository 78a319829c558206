"""Slider-crank kinematics and angle helpers for the controllers (no ROS, no model import).

K(psi) = r cos(psi) + sqrt(l^2 - r^2 sin^2(psi)) is the distance between the module centres (m)
at crank angle psi (rad; 0 = full extension), crank radius r and coupler length l (m): Eq. (1)
of the paper. The controllers need it, and its rate, to say how fast the motor module moves
relative to the electronics module, which carries the IMU. (The simulator has its own compiled
copy; this package must run on a robot computer that installs no simulator.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(angle_rad):
    """The angle (rad, scalar or array) wrapped to [-pi, pi)."""
    return (angle_rad + math.pi) % TWO_PI - math.pi


@dataclass(frozen=True)
class SliderCrank:
    """The slider-crank between the modules: crank radius r and coupler length l (m)."""

    crank_radius_m: float
    coupler_length_m: float

    def __post_init__(self):
        r, l = self.crank_radius_m, self.coupler_length_m
        if not (math.isfinite(r) and math.isfinite(l) and 0.0 < r < l):
            raise ValueError(
                f'slider-crank: need 0 < crank radius < coupler length, got r={r}, l={l}'
            )

    @property
    def stroke_m(self) -> float:
        """Travel of the slider per crank revolution, K(0) - K(pi) = 2 r (m)."""
        return 2.0 * self.crank_radius_m

    def extension(self, psi_rad):
        """K(psi), the distance between the module centres (m)."""
        r, l = self.crank_radius_m, self.coupler_length_m
        s = np.sin(psi_rad)
        return r * np.cos(psi_rad) + np.sqrt(l * l - (r * s) ** 2)

    def extension_rate(self, psi_rad):
        """dK/dpsi (m/rad)."""
        r, l = self.crank_radius_m, self.coupler_length_m
        s, c = np.sin(psi_rad), np.cos(psi_rad)
        return -r * s - r * r * s * c / np.sqrt(l * l - (r * s) ** 2)
