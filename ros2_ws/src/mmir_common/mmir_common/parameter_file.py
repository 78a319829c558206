"""A node's ROS parameters file (``--params-file``) written from its specs (no ROS import).

``parameters_yaml(node_name, specs, usage)`` gives the YAML a node reads with
``--ros-args --params-file FILE``: every parameter at its default, each after a comment
with its meaning, unit and range, so the installed ``config/<node>.yaml`` files are the
specs and cannot drift from them (``scripts/parameter_files.py`` writes and checks them).
"""

from __future__ import annotations

from collections.abc import Iterable

from .parameter_spec import ParameterSpec


def yaml_value(value: object) -> str:
    """A parameter value as YAML that rcl and PyYAML both read with the same type.

    Floats always carry a decimal point (``4.0e-07``: YAML 1.1 reads ``4e-07`` as a
    string); strings are quoted.
    """
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(value)
        mantissa, e, exponent = text.partition('e')
        return (mantissa if '.' in mantissa else f'{mantissa}.0') + (e + exponent if e else '')
    if isinstance(value, list | tuple):
        return '[' + ', '.join(yaml_value(v) for v in value) + ']'
    return "'" + str(value).replace("'", "''") + "'"


def parameters_yaml(node_name: str, specs: Iterable[ParameterSpec], usage: str) -> str:
    """The parameters file of ``node_name``: a header (``usage``), then every spec's default."""
    lines = [
        f'# Parameters of {node_name}, at their defaults (README.md documents each).',
        f'# Copy and edit, then: {usage} --ros-args --params-file FILE',
        "# Generated from the node's parameter specs by scripts/parameter_files.py --write.",
        f'{node_name}:',
        '  ros__parameters:',
    ]
    for spec in specs:
        bounds = f'; {spec.range_text}' if spec.range_text else ''
        lines.append(f'    # {spec.described}{bounds}')
        lines.append(f'    {spec.name}: {yaml_value(spec.value_when_unset)}')
    return '\n'.join(lines) + '\n'
