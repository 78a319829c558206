"""Magnetometer hard-iron offset from samples recorded while the robot turns (no ROS).

A hard-iron offset shifts every reading by the same vector, so readings taken while the
sensor turns lie on a sphere (or, for a robot turning on the floor, a circle) whose centre is
the offset. :func:`fit_hard_iron` fits that centre by linear least squares (the algebraic
sphere/circle fit: |m|^2 = 2 c.m + k). A planar turn leaves the offset along the turn axis
unobservable (it adds to the Earth field's vertical component): that component is kept from a
prior value and reported as such.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class CalibrationError(ValueError):
    """The samples cannot give an offset (too few, not finite, not turning enough)."""


@dataclass(frozen=True)
class HardIronFit:
    """Result of a hard-iron fit.

    offset_t: the offset (T, sensor frame), to subtract from readings (the mag_bias_t
    parameter); radius_t: the fitted field magnitude (circle: its horizontal part);
    residual_rms_t: RMS distance of the samples from the fitted sphere/circle; span_rad: the
    angle swept by the samples around the centre (2 pi for a full turn); planar: the samples lie
    in a plane (one turn axis); axis: that plane's normal (the unobservable direction).
    """

    offset_t: np.ndarray
    radius_t: float
    residual_rms_t: float
    span_rad: float
    planar: bool
    axis: np.ndarray
    samples: int

    def describe(self) -> str:
        text = (
            f'mag_bias_t: [{self.offset_t[0]:.4g}, {self.offset_t[1]:.4g}, '
            f'{self.offset_t[2]:.4g}]  # T, from {self.samples} samples; radius '
            f'{self.radius_t * 1e6:.2f} uT, residual RMS {self.residual_rms_t * 1e6:.2f} uT,'
            f' swept {np.degrees(self.span_rad):.0f} deg'
        )
        if self.planar:
            text += (
                f'; planar turn: the component along axis [{self.axis[0]:.2f}, '
                f'{self.axis[1]:.2f}, {self.axis[2]:.2f}] is the prior value (unobservable)'
            )
        return text


def _centre_fit(points: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Algebraic least-squares sphere (3 columns) or circle (2 columns): centre, radius, RMS."""
    A = np.column_stack([2.0 * points, np.ones(len(points))])
    b = np.sum(points**2, axis=1)
    solution, *_ = np.linalg.lstsq(A, b, rcond=None)
    centre = solution[:-1]
    radius = float(np.sqrt(max(solution[-1] + centre @ centre, 0.0)))
    residual = np.linalg.norm(points - centre, axis=1) - radius
    return centre, radius, float(np.sqrt(np.mean(residual**2)))


def _span(angles: np.ndarray) -> float:
    """Angle swept by a set of directions: 2 pi minus the largest gap between them."""
    ordered = np.sort(np.mod(angles, 2.0 * np.pi))
    gaps = np.diff(np.concatenate([ordered, [ordered[0] + 2.0 * np.pi]]))
    return float(2.0 * np.pi - gaps.max())


def fit_hard_iron(
    samples_t: np.ndarray,
    prior_offset_t=(0.0, 0.0, 0.0),
    planar_ratio: float = 0.2,
    min_span_rad: float = np.pi,
) -> HardIronFit:
    """Fit the hard-iron offset to magnetometer samples (n, 3), T, taken while turning.

    The samples count as planar when their spread along the least-spread principal axis is
    under planar_ratio times that along the most-spread one. CalibrationError when fewer than
    10 finite samples remain or the samples sweep less than min_span_rad around the centre.
    """
    samples = np.asarray(samples_t, dtype=float).reshape(-1, 3)
    samples = samples[np.all(np.isfinite(samples), axis=1)]
    if len(samples) < 10:
        raise CalibrationError(f'need at least 10 finite magnetometer samples, got {len(samples)}')
    prior = np.asarray(prior_offset_t, dtype=float)
    mean = samples.mean(axis=0)
    _, spread, axes = np.linalg.svd(samples - mean, full_matrices=False)
    planar = spread[2] < planar_ratio * spread[0]
    if planar:
        basis, normal = axes[:2], axes[2]
        centre_2d, radius, rms = _centre_fit((samples - mean) @ basis.T)
        in_plane = mean + centre_2d @ basis
        offset = in_plane - normal * (normal @ in_plane) + normal * (normal @ prior)
        relative = (samples - mean) @ basis.T - centre_2d
        span = _span(np.arctan2(relative[:, 1], relative[:, 0]))
    else:
        normal = axes[2]
        offset, radius, rms = _centre_fit(samples)
        relative = (samples - offset) @ axes[:2].T
        span = _span(np.arctan2(relative[:, 1], relative[:, 0]))
    if span < min_span_rad:
        raise CalibrationError(
            f'the samples sweep only {np.degrees(span):.0f} deg around the '
            f'fitted centre (need {np.degrees(min_span_rad):.0f}): turn '
            'further'
        )
    return HardIronFit(
        offset_t=offset,
        radius_t=radius,
        residual_rms_t=rms,
        span_rad=span,
        planar=bool(planar),
        axis=normal,
        samples=len(samples),
    )
