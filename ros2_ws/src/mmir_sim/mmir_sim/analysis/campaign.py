"""Several measured runs of one robot, analysed together.

A campaign holds runs of one robot design (same robot, crank radius,
coupler length and module masses) at any mix of crank frequencies,
steering and surfaces. Effect parameters of scope 'robot' take one value
for the whole campaign, those of scope 'surface' one value per surface (see
model.effects.base). Each run is divided into fitted cycles and held-out
cycles (fitting.split_run).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..model import Effect
from ..model.effects import effect_class
from .runs import Run, RunError, load_run

DESIGN_FIELDS = ('robot', 'crank_radius_m', 'coupler_length_m', 'mass1_kg', 'mass2_kg')


@dataclass
class EffectFit:
    """One effect with its parameter values in a campaign.

    values: the robot-scoped parameters (name -> value); surface_values:
    surface -> {name: value} for the surface-scoped ones.
    """

    name: str
    values: dict[str, float]
    surface_values: dict[str, dict[str, float]]

    @classmethod
    def neutral(cls, name: str, surfaces: list[str]) -> EffectFit:
        """The effect at its neutral values on every surface."""
        specs = effect_class(name).parameters
        return cls(
            name,
            {p.name: p.neutral for p in specs if p.scope == 'robot'},
            {s: {p.name: p.neutral for p in specs if p.scope == 'surface'} for s in surfaces},
        )

    @classmethod
    def from_effect(cls, effect: Effect, surfaces: list[str]) -> EffectFit:
        """The same values on every surface."""
        specs = effect_class(effect.name).parameters
        return cls(
            effect.name,
            {p.name: effect.values[p.name] for p in specs if p.scope == 'robot'},
            {
                s: {p.name: effect.values[p.name] for p in specs if p.scope == 'surface'}
                for s in surfaces
            },
        )

    def effect(self, surface: str) -> Effect:
        """The effect as it acts on one surface."""
        return effect_class(self.name)(**self.values, **self.surface_values.get(surface, {}))

    def value(self, parameter: str, surface: str | None = None) -> float:
        """One parameter's value (on that surface, for a surface-scoped one)."""
        if parameter in self.values:
            return self.values[parameter]
        return self.surface_values[surface][parameter]

    def slots(self) -> list[tuple[str, str | None]]:
        """(parameter, surface or None) of every value, in declaration order."""
        out = []
        for p in effect_class(self.name).parameters:
            if p.scope == 'robot':
                out.append((p.name, None))
            else:
                out += [(p.name, s) for s in self.surface_values]
        return out

    def as_params(self) -> dict:
        """JSON form: {parameter: value}, a surface-scoped one {surface: value} if several."""
        out = {}
        for p in effect_class(self.name).parameters:
            if p.scope == 'robot':
                out[p.name] = float(self.values[p.name])
            elif len(self.surface_values) == 1:
                out[p.name] = float(next(iter(self.surface_values.values()))[p.name])
            else:
                out[p.name] = {s: float(v[p.name]) for s, v in self.surface_values.items()}
        return out

    def describe(self) -> str:
        """'name (a=1, b=2)', surface values as b[carpet]=..."""
        parts = []
        for parameter, surface in self.slots():
            label = (
                parameter
                if surface is None or len(self.surface_values) == 1
                else f'{parameter}[{surface}]'
            )
            parts.append(f'{label}={self.value(parameter, surface):.4g}')
        return f'{self.name} ({", ".join(parts)})'


def effects_on(model: list[EffectFit], surface: str) -> list[Effect]:
    """The effects of a model as they act on one surface."""
    return [fit.effect(surface) for fit in model]


def model_name(model: list[EffectFit]) -> str:
    """'a + b', or 'base' for no effect."""
    return ' + '.join(fit.name for fit in model) or 'base'


@dataclass
class Campaign:
    """Runs of one robot design, in the order given."""

    runs: list[Run]

    @property
    def surfaces(self) -> list[str]:
        """The distinct surfaces, in order of first appearance."""
        return list(dict.fromkeys(run.params.surface for run in self.runs))

    @property
    def noise_m(self) -> float:
        """Tracking noise of x, y pooled over the runs (m, RMS of their estimates)."""
        return math.sqrt(sum(r.noise_m**2 for r in self.runs) / len(self.runs))

    @property
    def noise_floor_m(self) -> float:
        """Position RMSE that tracking noise alone gives (m, planar per module)."""
        return math.sqrt(2.0) * self.noise_m

    def label(self, index: int) -> str:
        """A short name for run index: its file name."""
        return Path(self.runs[index].source).name


def _design(run: Run) -> dict:
    p = run.params
    return {
        'robot': p.robot,
        'crank_radius_m': round(p.crank_radius_m, 9),
        'coupler_length_m': round(p.coupler_length_m, 9),
        'mass1_kg': round(p.mass1_kg, 9),
        'mass2_kg': round(p.mass2_kg, 9),
    }


def check_one_design(runs: list[Run]) -> None:
    """RunError naming the first run whose robot design differs from the first run's."""
    first = _design(runs[0])
    for run in runs[1:]:
        design = _design(run)
        for name in DESIGN_FIELDS:
            if design[name] != first[name]:
                raise RunError(
                    f'{run.source}: {name} is {design[name]}, but '
                    f'{runs[0].source} has {first[name]}: a joint analysis needs '
                    'runs of one robot design'
                )


def load_campaign(
    paths: list[str], robot: str | None = None, surface: str | None = None
) -> Campaign:
    """Read runs (CSV or bags) of one robot design; RunError on the first bad one."""
    if not paths:
        raise RunError('no run given')
    runs = [load_run(path, robot, surface) for path in paths]
    sources = [run.source for run in runs]
    repeated = sorted({s for s in sources if sources.count(s) > 1})
    if repeated:
        raise RunError(f'{repeated[0]}: given more than once')
    check_one_design(runs)
    return Campaign(runs)
