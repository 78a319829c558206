"""One ROS parameter of a node, as data: name, default, unit, meaning (no ROS import)."""

from __future__ import annotations

from dataclasses import dataclass

STRING_ARRAY = 'string[]'
"""Default marking a string-array parameter declared without elements."""


@dataclass(frozen=True)
class ParameterSpec:
    """One node parameter: name, default (its type is the parameter's), unit, meaning."""

    name: str
    default: object
    unit: str
    description: str

    @property
    def described(self) -> str:
        """The description with the unit appended in brackets (what the node declares)."""
        return self.description + (f' [{self.unit}]' if self.unit else '')

    @property
    def value_when_unset(self) -> object:
        """The value the node reads when no one sets the parameter."""
        return [] if self.default == STRING_ARRAY else self.default
