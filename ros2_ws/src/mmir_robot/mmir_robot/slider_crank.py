"""Slider-crank kinematics, Eq. (1) of the paper, in plain Python (the model compiles these).

K(psi) = r cos(psi) + sqrt(l^2 - r^2 sin^2(psi)) is the distance between the module
centres (m) for crank angle psi (rad), crank radius r (m) and coupler length l (m).
psi = 0 is full extension, K = l + r.
"""

import math

import numpy as np


def extension(psi, r, l):
    """Slider extension K(psi) (m)."""
    s = math.sin(psi)
    return r * math.cos(psi) + math.sqrt(l * l - r * r * s * s)


def extension_rate(psi, r, l):
    """dK/dpsi (m/rad)."""
    s = math.sin(psi)
    c = math.cos(psi)
    return -r * s - r * r * s * c / math.sqrt(l * l - r * r * s * s)


def extension_array(psi, r, l):
    """K(psi) for an array of crank angles (m); the same law as extension."""
    psi = np.asarray(psi, dtype=float)
    return r * np.cos(psi) + np.sqrt(l * l - (r * np.sin(psi)) ** 2)
