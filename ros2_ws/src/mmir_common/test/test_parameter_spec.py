"""ParameterSpec: the text a node declares, and the value it reads when nothing is set."""

from mmir_common.parameter_spec import STRING_ARRAY, ParameterSpec


def test_description_carries_the_unit_in_brackets():
    assert ParameterSpec('rate_hz', 50.0, 'Hz', 'odom rate').described == 'odom rate [Hz]'
    assert ParameterSpec('robot', 'mmir_v2', '', 'robot name').described == 'robot name'


def test_an_unset_string_array_reads_as_empty():
    assert ParameterSpec('effects', STRING_ARRAY, '', 'effects').value_when_unset == []
    assert ParameterSpec('rate_hz', 50.0, 'Hz', 'rate').value_when_unset == 50.0
