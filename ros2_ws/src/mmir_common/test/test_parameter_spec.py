"""ParameterSpec: the text a node declares, and the value it reads when nothing is set."""

from mmir_common.parameter_spec import STRING_ARRAY, ParameterSpec, first_problem


def test_description_carries_the_unit_in_brackets():
    assert ParameterSpec('rate_hz', 50.0, 'Hz', 'odom rate').described == 'odom rate [Hz]'
    assert ParameterSpec('robot', 'mmir_v2', '', 'robot name').described == 'robot name'


def test_an_unset_string_array_reads_as_empty():
    assert ParameterSpec('effects', STRING_ARRAY, '', 'effects').value_when_unset == []
    assert ParameterSpec('rate_hz', 50.0, 'Hz', 'rate').value_when_unset == 50.0


def test_bounds_and_finiteness_are_checked_and_named():
    rate = ParameterSpec(
        'rate_hz', 50.0, 'Hz', 'rate', minimum=0.0, maximum=100.0, above_minimum=True
    )
    assert rate.range_text == '> 0, <= 100'
    assert rate.problem(100.0) is None and rate.problem(0.5) is None
    assert rate.problem(0.0) == 'parameter rate_hz: 0 outside > 0, <= 100'
    assert rate.problem(1e9) == 'parameter rate_hz: 1e+09 outside > 0, <= 100'
    assert 'must be finite' in rate.problem(float('nan'))
    bias = ParameterSpec('bias', [0.0, 0.0, 0.0], 'm/s^2', 'bias')
    assert (
        bias.problem([0.0, float('inf'), 0.0]) == 'parameter bias: must be finite, got '
        '[0.0, inf, 0.0]'
    )
    assert ParameterSpec('name', 'x', '', 'a name').problem('anything') is None
    assert ParameterSpec('flag', True, '', 'a flag', minimum=2.0).problem(True) is None


def test_first_problem_names_the_first_bad_parameter():
    specs = (ParameterSpec('a', 1, '', 'a', minimum=0), ParameterSpec('b', 1, '', 'b', maximum=5))
    assert first_problem(specs, {'a': 1, 'b': 5}) is None
    assert first_problem(specs, {'a': -1, 'b': 9}) == 'parameter a: -1 outside >= 0'
