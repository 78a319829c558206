"""The screen text: command, observations (absent, waiting, fresh, stale), key map."""

import math

from mmir_teleop.command import Command, CommandLimits
from mmir_teleop.screen import (
    HeadingReading,
    LinkSummary,
    RobotObservations,
    TeleopView,
    screen_lines,
)

LIMITS = CommandLimits(6.0, math.radians(45.0), 0.5, math.radians(5.0))


DRIVING = Command(1.5, math.radians(10.0), True)


def text(obs, now=10.0, command=DRIVING, deadman=0.4):
    view = TeleopView(
        robot='mmir_v2',
        command=command,
        limits=LIMITS,
        publish_rate_hz=10.0,
        cmd_vel='',
        seconds_to_deadman=deadman,
        deadman_s=1.0,
        observed=obs,
        now_s=now,
        notice='hello',
    )
    return '\n'.join(screen_lines(view))


def test_command_and_keys_shown():
    screen = text(RobotObservations())
    assert 'crank  1.50 Hz' in screen and 'theta  +10.0 deg' in screen
    assert 'enable ON' in screen and 'dead-man stop in 0.4 s' in screen
    assert 'Up / w' in screen and 'q / Ctrl-C' in screen and 'Space' in screen
    assert screen.rstrip().endswith('hello')
    stopped = text(RobotObservations(), command=Command(0.0, 0.0, False), deadman=None)
    assert 'enable OFF   stopped' in stopped


def test_nothing_published():
    screen = text(RobotObservations())
    assert 'n/a (nothing published on gait_state)' in screen
    assert 'n/a (nothing published on odom)' in screen
    assert 'heading  n/a (nothing published on heading or imu/data)' in screen
    assert 'no link_status published' in screen


def test_fresh_waiting_and_stale_readings():
    obs = RobotObservations()
    obs.gait_state.update((2.25, math.radians(-20.0)), now_s=9.9)
    obs.odom.publishers = 1  # published, nothing received yet
    obs.imu.update(HeadingReading(math.radians(30.0), 'imu/data orientation'), now_s=5.0)
    screen = text(obs)
    assert 'crank  2.25 Hz   relative angle  -20.0 deg' in screen
    assert 'waiting for odom' in screen
    assert '+30.0 deg (imu/data orientation) (stale: 5.0 s old)' in screen


def test_heading_topic_preferred_over_imu():
    obs = RobotObservations()
    obs.imu.update(HeadingReading(0.1, 'imu/data orientation'), now_s=9.9)
    obs.heading.update(HeadingReading(math.radians(-90.0), 'heading, ENU'), now_s=9.9)
    assert 'heading   -90.0 deg (heading, ENU)' in text(obs)


def test_link_status_shown():
    obs = RobotObservations()
    obs.link.update(LinkSummary(True, 'udp://127.0.0.1:5600', 3.25, 7, 0.02), now_s=9.95)
    screen = text(obs)
    assert 'CONNECTED udp://127.0.0.1:5600  rtt 3.2 ms  lost 7  last packet 0.02 s ago' in screen
    obs.link.update(LinkSummary(False, 'serial:///dev/ttyACM0', math.nan, 0, math.inf), 9.95)
    assert 'LINK DOWN serial:///dev/ttyACM0  rtt n/a' in text(obs)
