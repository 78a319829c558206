"""The command-line helpers: one-line errors, ROS arguments left out unparsed."""

import pytest

from mmir_common.cli import OneLineArgumentParser, without_ros_args


def test_ros_arguments_are_left_out_even_when_malformed():
    argv = ['prog', '-o', 'bag', '--ros-args', '-p', 'foo', '--', '--topics', 'a']
    assert without_ros_args(argv) == ['prog', '-o', 'bag', '--topics', 'a']
    assert without_ros_args(['prog', '--ros-args', '-r', '__ns:=/x']) == ['prog']
    assert without_ros_args(['prog', 'x']) == ['prog', 'x']


def test_parser_errors_are_one_line(capsys):
    parser = OneLineArgumentParser(prog='probe')
    parser.add_argument('--rate', type=float)
    with pytest.raises(SystemExit) as done:
        parser.parse_args(['--rate', 'fast'])
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert err == "probe: error: argument --rate: invalid float value: 'fast'\n"
