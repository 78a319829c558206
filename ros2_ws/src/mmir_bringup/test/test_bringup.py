"""The backend switch: the bringup command and the launch file."""

import ast
import re
import signal
from pathlib import Path

import pytest
from sensor_msgs.msg import Imu

from mmir_bringup.bringup import BringupError, parse_arguments, plan
from mmir_testing import spin_until

SRC = Path(__file__).resolve().parents[2]
LAUNCH = SRC / 'mmir_bringup' / 'launch' / 'mmir.launch.py'


def fake_find(installed):
    return lambda package, executable: (f'/opt/{package}/{executable}'
                                        if (package, executable) in installed else None)


def test_arguments_and_plan():
    values = parse_arguments(['backend:=sim', 'surface:=floor_tiles'])
    children, notes = plan(values, fake_find({('mmir_sim', 'sim_node'),
                                              ('mmir_ahrs', 'ahrs_node')}))
    assert [c.name for c in children] == ['mmir_sim/sim_node', 'mmir_ahrs/ahrs_node']
    assert 'surface:=floor_tiles' in children[0].cmd and not notes
    children, notes = plan(values, fake_find({('mmir_sim', 'sim_node')}))
    assert len(children) == 1 and 'ahrs_node is not installed' in notes[0]
    children, _ = plan(parse_arguments(['backend:=hardware']),
                       fake_find({('mmir_driver', 'driver_node')}))
    assert children[0].cmd[0] == '/opt/mmir_driver/driver_node'


def test_hardware_without_driver_says_not_available():
    with pytest.raises(BringupError, match='not available yet'):
        plan(parse_arguments(['backend:=hardware']), fake_find(set()))


@pytest.mark.parametrize('argv', [['backend:=gazebo'], ['speed:=3'], ['use_sim_time:=yes']])
def test_bad_arguments(argv):
    with pytest.raises(BringupError):
        parse_arguments(argv)


def declared_executables(package):
    text = (SRC / package / 'setup.py').read_text(encoding='utf-8')
    return set(re.findall(r"'(\w+) = [\w.]+:\w+'", text))


def test_launch_file_compiles_and_names_declared_executables():
    tree = ast.parse(LAUNCH.read_text(encoding='utf-8'), str(LAUNCH))
    compile(tree, str(LAUNCH), 'exec')
    nodes = []
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', '') == 'Node':
            kw = {k.arg: k.value.value for k in call.keywords
                  if isinstance(k.value, ast.Constant)}
            nodes.append((kw['package'], kw['executable']))
    assert ('mmir_sim', 'sim_node') in nodes and ('mmir_driver', 'driver_node') in nodes
    for package, executable in nodes:
        assert executable in declared_executables(package), (package, executable)


@pytest.mark.ros
def test_bringup_sim_runs_the_simulator_and_stops_on_sigterm(ros_run, ros_node):
    stack = ros_run('mmir_bringup', 'bringup', 'backend:=sim')
    stack.wait_for_output(r'\[sim_node\]: ready', timeout=90.0)
    got = []
    ros_node.create_subscription(Imu, 'imu/data_raw', got.append, 10)
    assert spin_until(ros_node, lambda: len(got) >= 20, 10.0), stack.tail()
    stack.send_signal(signal.SIGTERM)
    assert stack.wait(15.0) == 0, stack.tail()
    # The simulator stops cleanly (other children's output is not this test's business).
    assert 'mmir_sim/sim_node.py' not in stack.output, stack.tail()


@pytest.mark.ros
def test_bringup_bad_argument_is_one_line(ros_run):
    stack = ros_run('mmir_bringup', 'bringup', 'backend:=gazebo')
    assert stack.wait(15.0) == 2
    assert stack.output.strip().count('\n') == 0 and 'backend:=gazebo' in stack.output
