"""The README's parameter tables of both backends are their nodes' specs, row for row."""

from pathlib import Path

import pytest

from mmir_common.parameter_spec import STRING_ARRAY

README = Path(__file__).resolve().parents[1] / 'README.md'


def type_name(default) -> str:
    if default == STRING_ARRAY:
        return 'string[]'
    if isinstance(default, bool):
        return 'bool'
    if isinstance(default, int):
        return 'int'
    if isinstance(default, float):
        return 'double'
    return 'double[]' if isinstance(default, list) else 'string'


def default_text(default) -> str:
    if default == STRING_ARRAY:
        return '[]'
    if isinstance(default, bool):
        return 'true' if default else 'false'
    if isinstance(default, list):
        return '[' + ', '.join(f'{v:g}' for v in default) + ']'
    if isinstance(default, int | float):
        return repr(default)
    return f'`{default}`' if default else "''"


def row(spec) -> str:
    """The README row of a parameter: name, type, default, unit, meaning; range."""
    meaning = spec.description + (f'; {spec.range_text}' if spec.range_text else '')
    return (
        f'| `{spec.name}` | {type_name(spec.default)} | {default_text(spec.default)} | '
        f'{spec.unit or "-"} | {meaning} |'
    )


@pytest.mark.parametrize(
    'module, section, end',
    [
        ('mmir_driver.driver_settings', '### Hardware driver', '### MCU emulator'),
        ('mmir_sim.sim_settings', '### Simulator node', '### Backend contract'),
    ],
)
def test_every_parameter_has_its_row(module, section, end):
    import importlib

    text = README.read_text(encoding='utf-8')
    table = text[text.index(section) : text.index(end)]
    rows = {line for line in table.splitlines() if line.startswith('| `')}
    for spec in importlib.import_module(module).PARAMETERS:
        assert row(spec) in rows, spec.name
