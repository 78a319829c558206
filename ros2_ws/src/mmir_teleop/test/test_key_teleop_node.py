"""KeyTeleopNode's logic with a fake terminal and a fake clock, over real topics (no tty)."""

import math

import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.parameter import Parameter

from mmir_description.params import ParameterError
from mmir_msgs.msg import GaitCommand
from mmir_teleop.command import Action
from mmir_teleop.key_teleop import KeyTeleopNode, yaw_from_quaternion
from mmir_testing import spin_until


class FakeTerminal:
    """Keys to hand out, one list per poll; the last screen drawn."""

    def __init__(self):
        self.keys = []
        self.lines = []
        self.lost = False

    def read_keys(self):
        if self.lost:
            raise EOFError('end of input on the terminal')
        return self.keys.pop(0) if self.keys else []

    def show(self, lines):
        self.lines = lines

    @property
    def screen(self):
        return '\n'.join(self.lines)


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


@pytest.fixture
def make_teleop(ros_node):
    made = []

    def make(**params):
        ui, clock = FakeTerminal(), FakeClock()
        node = KeyTeleopNode(
            ui,
            ui_lost_errors=(EOFError,),
            clock=clock,
            context=ros_node.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
        )
        made.append(node)
        return node, ui, clock

    yield make
    for node in made:
        node.destroy_node()


@pytest.fixture
def commands(ros_node):
    got = []
    ros_node.create_subscription(GaitCommand, 'gait_command', got.append, 10)
    return got


def publish_and_receive(ros_node, teleop, got):
    n = len(got)
    teleop.publish_command()
    assert spin_until(ros_node, lambda: len(got) > n, timeout=5.0), 'no gait_command received'
    return got[-1]


def test_publishes_stop_before_any_key(ros_node, make_teleop, commands):
    teleop, _ui, _ = make_teleop()
    msg = publish_and_receive(ros_node, teleop, commands)
    assert (msg.crank_hz, msg.theta_rad, msg.enable) == (0.0, 0.0, False)


def test_keys_step_the_command(ros_node, make_teleop, commands):
    teleop, ui, clock = make_teleop(crank_step_hz=0.25, theta_step_rad=0.1)
    ui.keys = [[Action.FASTER, Action.FASTER, Action.LEFT], [Action.FASTER]]
    teleop.poll_ui()
    msg = publish_and_receive(ros_node, teleop, commands)
    assert msg.enable and msg.crank_hz == pytest.approx(0.5)
    assert msg.theta_rad == pytest.approx(0.1)
    assert 'crank  0.50 Hz' in ui.screen and 'theta   +5.7 deg' in ui.screen
    clock.t += 0.3
    teleop.poll_ui()
    assert publish_and_receive(ros_node, teleop, commands).crank_hz == pytest.approx(0.75)
    # No key in between polls: the command is held, not dropped.
    clock.t += 0.3
    teleop.poll_ui()
    assert publish_and_receive(ros_node, teleop, commands).crank_hz == pytest.approx(0.75)


def test_deadman_stop(ros_node, make_teleop, commands):
    teleop, ui, clock = make_teleop(deadman_s=0.5)
    ui.keys = [[Action.FASTER, Action.RIGHT]]
    teleop.poll_ui()
    assert publish_and_receive(ros_node, teleop, commands).enable
    clock.t += 0.49
    teleop.poll_ui()
    assert publish_and_receive(ros_node, teleop, commands).enable
    clock.t += 0.02
    msg = publish_and_receive(ros_node, teleop, commands)  # the publish timer trips it first
    teleop.poll_ui()
    assert (msg.crank_hz, msg.enable) == (0.0, False)
    assert msg.theta_rad == pytest.approx(-math.radians(5.0))  # the servo holds
    assert 'dead-man: no key for 0.5 s' in ui.screen
    assert teleop.quit_reason is None  # it idles, still publishing stops


def test_quit_sends_stop(ros_node, make_teleop, commands):
    teleop, ui, _ = make_teleop()
    ui.keys = [[Action.FASTER, Action.QUIT, Action.FASTER]]
    teleop.poll_ui()
    assert teleop.quit_reason == 'q pressed'
    n = len(commands)
    teleop.send_stop()
    assert spin_until(ros_node, lambda: len(commands) > n, timeout=5.0)
    assert not commands[-1].enable and commands[-1].crank_hz == 0.0


def test_lost_terminal_stops(ros_node, make_teleop, commands):
    teleop, ui, _ = make_teleop()
    ui.keys = [[Action.FASTER]]
    teleop.poll_ui()
    ui.lost = True
    teleop.poll_ui()
    assert teleop.terminal_lost
    assert teleop.quit_reason == 'terminal lost (end of input on the terminal)'
    assert not publish_and_receive(ros_node, teleop, commands).enable


def test_limits_clamped_to_the_robot(make_teleop):
    teleop, ui, _ = make_teleop(max_crank_hz=9.0, crank_step_hz=4.0)
    ui.keys = [[Action.FASTER] * 5]
    teleop.poll_ui()
    assert teleop.command.crank_hz == 6.0  # mmir_v2's max_crank_hz
    assert "max_crank_hz 9 clamped to 6 (the robot's max_crank_hz)" in ui.screen


@pytest.mark.parametrize(
    ('params', 'match'),
    [
        ({'publish_rate_hz': -1.0}, 'publish_rate_hz'),
        ({'deadman_s': 0.0}, 'deadman_s'),
        ({'theta_step_rad': float('nan')}, 'theta_step_rad'),
    ],
)
def test_bad_parameters(make_teleop, params, match):
    with pytest.raises(ValueError, match=match):
        make_teleop(**params)


def test_unknown_robot(make_teleop):
    with pytest.raises(ParameterError):
        make_teleop(robot='no_such_robot')


def test_cmd_vel_twist_stamped(ros_node, make_teleop):
    from mmir_robot.curves import load_command_curves

    got = []
    ros_node.create_subscription(TwistStamped, 'cmd_vel', got.append, 10)
    teleop, ui, _ = make_teleop(cmd_vel_enabled=True, cmd_vel_stamped=True)
    ui.keys = [[Action.FASTER] * 4 + [Action.LEFT] * 2]
    teleop.poll_ui()
    teleop.publish_command()
    assert spin_until(ros_node, lambda: got, timeout=5.0)
    expected = load_command_curves('mmir_v2', 'carpet').speed.speed_for(2.0)
    assert got[-1].header.frame_id == 'base_link'
    assert got[-1].twist.linear.x == pytest.approx(expected) and expected > 0.0
    assert got[-1].twist.angular.z > 0.0  # left turn
    assert 'cmd_vel (TwistStamped)' in ui.screen
    ui.keys = [[Action.RIGHT] * 4]
    teleop.poll_ui()
    teleop.publish_command()
    assert spin_until(ros_node, lambda: len(got) > 1, timeout=5.0)
    assert got[-1].twist.angular.z < 0.0
    teleop.send_stop()
    assert spin_until(ros_node, lambda: len(got) > 2, timeout=5.0)
    assert (got[-1].twist.linear.x, got[-1].twist.angular.z) == (0.0, 0.0)


def test_yaw_from_quaternion():
    half = math.radians(30.0) / 2
    assert yaw_from_quaternion(0.0, 0.0, math.sin(half), math.cos(half)) == pytest.approx(
        math.radians(30.0)
    )
