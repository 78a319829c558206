"""The cmd_vel mapping agrees with the sim's: a command sent as a twist comes back the same."""

import math

import pytest

from mmir_sim.commanding import CommandMapper
from mmir_sim.model import ModelParameters
from mmir_teleop.command import Command
from mmir_teleop.twist_map import TwistMap


@pytest.fixture(scope='module')
def maps():
    return TwistMap('mmir_v2', 'carpet'), CommandMapper(ModelParameters.load('mmir_v2', 'carpet'))


@pytest.mark.parametrize(('crank_hz', 'theta_deg'), [(1.0, 0.0), (3.0, 10.0), (2.0, -15.0)])
def test_round_trip_through_the_sims_mapping(maps, crank_hz, theta_deg):
    twist_map, sim_mapper = maps
    linear_x, angular_z = twist_map.twist_for(Command(crank_hz, math.radians(theta_deg), True))
    assert linear_x > 0.0
    assert math.copysign(1.0, angular_z) == math.copysign(1.0, theta_deg) or theta_deg == 0.0
    back_hz, back_theta = sim_mapper.velocity(linear_x, angular_z)
    assert back_hz == pytest.approx(crank_hz, abs=0.05)
    assert math.degrees(back_theta) == pytest.approx(theta_deg, abs=0.5)


def test_stop_is_zero_twist(maps):
    twist_map, _ = maps
    assert twist_map.twist_for(Command(0.0, 0.3, False)) == (0.0, 0.0)
