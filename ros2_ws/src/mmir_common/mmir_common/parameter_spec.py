"""One ROS parameter of a node, as data: name, default, unit, meaning, bounds (no ROS import)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

STRING_ARRAY = 'string[]'
"""Default marking a string-array parameter declared without elements."""


@dataclass(frozen=True)
class ParameterSpec:
    """One node parameter: name, default (its type is the parameter's), unit, meaning.

    A number (or each number of a list) must be finite and within ``minimum`` ..
    ``maximum`` where they are given; ``above_minimum`` makes the lower bound exclusive
    (a rate must be > 0). ``read_only``: the node reads the value once, at start-up, so it
    is declared read-only and a change at run time (``ros2 param set``) is refused; False
    for a parameter the node applies while it runs.
    """

    name: str
    default: object
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    above_minimum: bool = False
    read_only: bool = True

    @property
    def described(self) -> str:
        """The description with the unit appended in brackets (what the node declares)."""
        return self.description + (f' [{self.unit}]' if self.unit else '')

    @property
    def value_when_unset(self) -> object:
        """The value the node reads when no one sets the parameter."""
        return [] if self.default == STRING_ARRAY else self.default

    @property
    def range_text(self) -> str:
        """The allowed range as text ('> 0, <= 100'), '' when unbounded."""
        parts = []
        if self.minimum is not None:
            parts.append(f'{">" if self.above_minimum else ">="} {_number(self.minimum)}')
        if self.maximum is not None:
            parts.append(f'<= {_number(self.maximum)}')
        return ', '.join(parts)

    def problem(self, value: object) -> str | None:
        """What is wrong with a value of this parameter (one line), or None."""
        items = value if isinstance(value, list | tuple) else [value]
        numbers = [v for v in items if isinstance(v, int | float) and not isinstance(v, bool)]
        for number in numbers:
            if not math.isfinite(number):
                return f'parameter {self.name}: must be finite, got {value}'
            low, high = self.minimum, self.maximum
            below = low is not None and (number < low or (self.above_minimum and number == low))
            if below or (high is not None and number > high):
                return f'parameter {self.name}: {number:g} outside {self.range_text}'
        return None


def _number(value: float) -> str:
    """A bound as text: whole numbers in full (12,000,000), others as %g."""
    if float(value).is_integer() and abs(value) < 1e15:
        return f'{int(value):,}'
    return f'{value:g}'


def first_problem(specs: Iterable[ParameterSpec], values: Mapping[str, object]) -> str | None:
    """The first parameter of specs whose value in values breaks its spec, as a line, or None."""
    for spec in specs:
        problem = spec.problem(values[spec.name])
        if problem:
            return problem
    return None
