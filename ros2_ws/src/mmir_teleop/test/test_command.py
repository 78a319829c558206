"""The held command: steps, limits, stop, dead-man (plain Python, no ROS, no terminal)."""

import math

import pytest

from mmir_teleop.command import Action, CommandLimits, HeldCommand

LIMITS = CommandLimits(max_crank_hz=6.0, max_theta_rad=0.6, crank_step_hz=0.5, theta_step_rad=0.2)


def held(deadman_s=1.0):
    return HeldCommand(LIMITS, deadman_s, now_s=0.0)


def test_starts_stopped():
    c = held().current(0.0)
    assert (c.crank_hz, c.theta_rad, c.enable) == (0.0, 0.0, False)
    assert c.is_stop


def test_steps_and_limits():
    h = held()
    for k in range(20):
        h.press(Action.FASTER, 0.01 * k)
    assert h.current(0.2).crank_hz == 6.0
    assert h.current(0.2).enable
    h.press(Action.SLOWER, 0.2)
    assert h.current(0.2).crank_hz == 5.5
    for _ in range(5):
        h.press(Action.LEFT, 0.2)
    assert h.current(0.2).theta_rad == pytest.approx(0.6)  # clamped at max_theta_rad
    for _ in range(7):
        h.press(Action.RIGHT, 0.2)
    assert h.current(0.2).theta_rad == pytest.approx(-0.6)
    for _ in range(20):
        h.press(Action.SLOWER, 0.2)
    assert h.current(0.2).crank_hz == 0.0
    assert h.current(0.2).enable  # 0 Hz but still steering: not a stop


def test_held_between_key_repeats():
    """A held key's repeats keep the command: it never drops to zero between them."""
    h = held(deadman_s=1.0)
    h.press(Action.FASTER, 0.0)
    t = 0.0
    for gap in (0.5, 0.03, 0.9, 0.04, 0.6):  # irregular repeat gaps, all < deadman_s
        assert h.current(t + gap * 0.99).crank_hz > 0.0
        t += gap
        h.press(Action.KEEP, t)
    assert h.current(t).crank_hz == 0.5


def test_deadman_stops_and_keeps_angle():
    h = held(deadman_s=1.0)
    h.press(Action.FASTER, 0.0)
    h.press(Action.LEFT, 0.0)
    assert h.seconds_to_deadman(0.25) == pytest.approx(0.75)
    assert h.current(0.99).enable
    c = h.current(1.0)
    assert c.is_stop and h.deadman_tripped
    assert c.theta_rad == pytest.approx(0.2)  # the servo holds its angle
    assert h.seconds_to_deadman(1.0) is None
    h.press(Action.FASTER, 2.0)  # driving again starts from the stop, one step
    assert h.current(2.0).crank_hz == 0.5 and not h.deadman_tripped


def test_unbound_key_refreshes_deadman():
    h = held(deadman_s=1.0)
    h.press(Action.FASTER, 0.0)
    h.press(None, 0.8)
    assert h.current(1.5).crank_hz == 0.5


def test_stop_action_and_stop():
    h = held()
    h.press(Action.FASTER, 0.0)
    h.press(Action.STOP, 0.1)
    assert h.current(0.1).is_stop
    h.press(Action.FASTER, 0.2)
    h.stop()
    assert h.current(0.2).is_stop


def test_limits_clamped_to_robot():
    wanted = CommandLimits(
        max_crank_hz=10.0, max_theta_rad=0.5, crank_step_hz=20.0, theta_step_rad=0.1
    )
    limits, notes = wanted.clamped_to(robot_max_crank_hz=6.0, robot_max_theta_rad=math.pi / 4)
    assert limits == CommandLimits(6.0, 0.5, 6.0, 0.1)
    assert len(notes) == 2
    assert 'max_crank_hz 10 clamped to 6' in notes[0]
    assert 'crank_step_hz 20 clamped to 6' in notes[1]


@pytest.mark.parametrize('field', ['max_crank_hz', 'crank_step_hz', 'theta_step_rad'])
@pytest.mark.parametrize('value', [-1.0, float('nan'), float('inf')])
def test_bad_limits(field, value):
    values = {
        'max_crank_hz': 6.0,
        'max_theta_rad': 0.5,
        'crank_step_hz': 0.5,
        'theta_step_rad': 0.1,
        field: value,
    }
    with pytest.raises(ValueError, match=field):
        CommandLimits(**values).clamped_to(6.0, 0.7)


def test_zero_step_rejected():
    with pytest.raises(ValueError, match='crank_step_hz must be > 0'):
        CommandLimits(6.0, 0.5, 0.0, 0.1).clamped_to(6.0, 0.7)


@pytest.mark.parametrize('deadman_s', [0.0, -1.0, float('nan'), float('inf')])
def test_bad_deadman(deadman_s):
    with pytest.raises(ValueError, match='deadman_s'):
        HeldCommand(LIMITS, deadman_s, 0.0)
