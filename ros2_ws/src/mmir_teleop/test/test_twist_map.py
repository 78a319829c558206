"""The cmd_vel mapping agrees with the backends': a command sent as a twist comes back the same."""

import math

import pytest

from mmir_description.params import load_robot
from mmir_robot.commanding import CommandMapper
from mmir_robot.curves import load_command_curves
from mmir_teleop.command import Command
from mmir_teleop.twist_map import TwistMap


@pytest.fixture(scope='module')
def maps():
    curves = load_command_curves('mmir_v2', 'carpet')
    robot = load_robot('mmir_v2')
    return TwistMap(curves), CommandMapper(
        curves, robot.slider_crank.max_crank_hz, robot.max_theta_rad
    )


@pytest.mark.parametrize(('crank_hz', 'theta_deg'), [(1.0, 0.0), (3.0, 10.0), (2.0, -15.0)])
def test_round_trip_through_the_backends_mapping(maps, crank_hz, theta_deg):
    twist_map, mapper = maps
    linear_x, angular_z = twist_map.twist_for(Command(crank_hz, math.radians(theta_deg), True))
    assert linear_x > 0.0
    assert math.copysign(1.0, angular_z) == math.copysign(1.0, theta_deg) or theta_deg == 0.0
    back_hz, back_theta = mapper.velocity(linear_x, angular_z)
    assert back_hz == pytest.approx(crank_hz, abs=0.05)
    assert math.degrees(back_theta) == pytest.approx(theta_deg, abs=0.5)


def test_stop_is_zero_twist(maps):
    twist_map, _ = maps
    assert twist_map.twist_for(Command(0.0, 0.3, False)) == (0.0, 0.0)
