"""What a sweep varies: names, values, every combination, and one design point's model.

A name is a command (crank_hz, theta_deg), a model parameter of
ModelParameters (MODEL_NAMES: geometry, masses, the servo, stroke_m as twice
the crank radius, and the skin's Coulomb coefficients mu_F, mu_B, mu_T on
both modules), or EFFECT.PARAM of any known effect, which switches that
effect on. Commands are not clamped to the robot file's limits: a sweep
explores designs beyond today's motor and servo.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..model import ModelParameters
from ..model import layout as L
from ..model.effects import effect_class

COMMAND_NAMES = {'crank_hz': 'Hz', 'theta_deg': 'deg'}
MODEL_NAMES = {
    'crank_radius_m': 'm',
    'stroke_m': 'm',
    'coupler_length_m': 'm',
    'mass1_kg': 'kg',
    'mass2_kg': 'kg',
    'inertia1_kg_m2': 'kg m^2',
    'inertia2_kg_m2': 'kg m^2',
    'servo_rate_rad_s': 'rad/s',
    'theta_offset_rad': 'rad',
    'theta_gain_left': '1',
    'theta_gain_right': '1',
    'mu_F': '1',
    'mu_B': '1',
    'mu_T': '1',
}
MAX_POINTS = 100_000  # combinations a sweep may have
SIGNIFICANT = 12  # grid values are rounded to this many digits (0.1 + 0.2 = 0.3)


@dataclass(frozen=True)
class Axis:
    """One varied name with its values, in the order given."""

    name: str
    values: tuple[float, ...]

    @property
    def unit(self) -> str:
        """The values' unit ('1' for a plain number)."""
        if self.name in COMMAND_NAMES:
            return COMMAND_NAMES[self.name]
        if self.name in MODEL_NAMES:
            return MODEL_NAMES[self.name]
        effect, parameter = self.name.split('.')
        return next(p.unit for p in effect_class(effect).parameters if p.name == parameter)


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"--vary {where}: '{text}' is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f'--vary {where}: {text} is not finite')
    return value


def _round(value: float) -> float:
    return float(f'{value:.{SIGNIFICANT}g}')


def check_name(name: str) -> None:
    """ValueError unless a sweep can vary this name."""
    if name in COMMAND_NAMES or name in MODEL_NAMES:
        return
    effect, dot, parameter = name.partition('.')
    if dot:
        names = [p.name for p in effect_class(effect).parameters]
        if parameter in names:
            return
        raise ValueError(
            f"--vary {name}: {effect} has no parameter '{parameter}' (it has {', '.join(names)})"
        )
    raise ValueError(
        f'--vary {name}: unknown name (known: {", ".join(COMMAND_NAMES)}, '
        f'{", ".join(MODEL_NAMES)}, or EFFECT.PARAM)'
    )


def parse_axis(text: str) -> Axis:
    """'NAME=START:STOP:STEP' (stop included), 'NAME=A,B,C' or 'NAME=A' as an Axis."""
    name, sep, spec = text.partition('=')
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise ValueError(f"--vary '{text}': expected NAME=START:STOP:STEP or NAME=A,B,C")
    check_name(name)
    if ':' in spec:
        parts = spec.split(':')
        if len(parts) != 3:
            raise ValueError(f"--vary '{text}': a range is START:STOP:STEP")
        start, stop, step = (_number(p, name) for p in parts)
        if step <= 0.0 or stop < start:
            raise ValueError(f"--vary '{text}': needs STEP > 0 and STOP >= START")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > MAX_POINTS:
            raise ValueError(f"--vary '{text}': {count:,} values, more than {MAX_POINTS:,}")
        values = [_round(start + i * step) for i in range(count)]
    else:
        values = [_number(p.strip(), name) for p in spec.split(',')]
    if len(set(values)) != len(values):
        raise ValueError(f"--vary '{text}': a value is given twice")
    return Axis(name, tuple(values))


def combinations(axes: list[Axis], surfaces: list[str]) -> list[dict]:
    """Every combination, as {'surface': s, name: value, ...}; the last axis varies fastest."""
    count = len(surfaces) * math.prod(len(a.values) for a in axes)
    if count > MAX_POINTS:
        raise ValueError(f'the sweep has {count:,} combinations, more than {MAX_POINTS:,}')
    names = [a.name for a in axes]
    return [
        {'surface': surface, **dict(zip(names, values, strict=True))}
        for surface in surfaces
        for values in itertools.product(*(a.values for a in axes))
    ]


def _set_skin(params: ModelParameters, name: str, value: float) -> None:
    """A Coulomb coefficient of both modules (static and sliding alike)."""
    longitudinal = (L.CONTACT_1L, L.CONTACT_2L)
    if name == 'mu_T':
        for row in (L.CONTACT_1T, L.CONTACT_2T):
            params.friction[
                row, [L.MU_STATIC_POS, L.MU_STATIC_NEG, L.MU_KINETIC_POS, L.MU_KINETIC_NEG]
            ] = value
        return
    columns = (
        [L.MU_STATIC_POS, L.MU_KINETIC_POS]
        if name == 'mu_F'
        else [L.MU_STATIC_NEG, L.MU_KINETIC_NEG]
    )
    for row in longitudinal:
        params.friction[row, columns] = value


def design_params(base: ModelParameters, point: dict) -> ModelParameters:
    """A copy of base with the point's model parameters set (validated)."""
    params = base.copy()
    masses = [params.mass1_kg, params.mass2_kg]
    for name, value in point.items():
        if name in ('mass1_kg', 'mass2_kg'):
            masses[name == 'mass2_kg'] = value
        elif name == 'stroke_m':
            params.crank_radius_m = 0.5 * value
        elif name in ('mu_F', 'mu_B', 'mu_T'):
            _set_skin(params, name, value)
        elif name in MODEL_NAMES:
            setattr(params, name, value)
    if masses != [params.mass1_kg, params.mass2_kg]:
        params.set_module_masses(*masses)
    params.max_crank_hz = max(params.max_crank_hz, point['crank_hz'])
    params.max_theta_rad = max(params.max_theta_rad, abs(math.radians(point['theta_deg'])))
    params.validate()
    return params


def design_effects(fixed: list[tuple[str, dict]], point: dict) -> list:
    """The effects of a point: the fixed ones, then any only the point's EFFECT.PARAM names."""
    values = {name: dict(v) for name, v in fixed}
    for key, value in point.items():
        effect, dot, parameter = key.partition('.')
        if dot:
            values.setdefault(effect, {})[parameter] = value
    return [effect_class(name)(**v) for name, v in values.items()]


def numeric(values) -> np.ndarray:
    """The values as floats (for plots)."""
    return np.asarray(values, dtype=float)
