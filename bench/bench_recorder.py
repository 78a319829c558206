"""The recorder at the default topic set: CPU use, messages per second, drops.

    source env.sh && python bench/bench_recorder.py [--source sim|stream] [--seconds 20]

``--source sim`` (default): ``sim_node`` (camera off) publishes the stack's topics, this
process commands a 6 Hz gait at 10 Hz. ``--source stream``: the recorder tests' publisher
(``imu/data_raw``, ``imu/mag``, ``ground_truth/module_poses`` at 200 Hz, ``gait_command`` at
10 Hz) publishes for --seconds and reports how many it sent, so drops are end to end.
``ros2 run mmir_bag record`` (default topics) records into a temporary folder in a ROS domain
of its own. Prints the recorder's CPU time (user + system, /proc) over the window in % of one
core, the messages written per second, per-topic counts and drops (received - written in the
recorder; published - written with the stream source).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / 'tools' / 'testing'))
sys.path.insert(0, str(ROOT / 'tools' / 'ros2_fallback'))

from mmir_testing import RosProcess, acquire_domain_id, child_env  # noqa: E402
from ros2_fallback import resolve_executable  # noqa: E402

PUBLISHER = ROOT / 'ros2_ws/src/mmir_bag/test/stream_publisher.py'


def process_cpu_s(pid: int) -> float:
    """User + system CPU time of a process so far (s), from /proc/<pid>/stat."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def command_gait(stop: threading.Event, domain_id: int) -> None:
    """Publish a 6 Hz gait command at 10 Hz until ``stop`` is set."""
    import rclpy
    from rclpy.node import Node

    from mmir_msgs.msg import GaitCommand

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node('bench_commander', context=context)
    publisher = node.create_publisher(GaitCommand, 'gait_command', 10)
    while not stop.wait(0.1):
        message = GaitCommand(crank_hz=6.0, theta_rad=0.0, enable=True)
        message.header.stamp = node.get_clock().now().to_msg()
        publisher.publish(message)
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def main() -> int:
    """Run one benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--source', choices=('sim', 'stream'), default='sim')
    parser.add_argument('--seconds', type=float, default=20.0)
    options = parser.parse_args()
    lease = acquire_domain_id()
    env = child_env(ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    os.environ.update(
        ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'
    )
    work = Path(tempfile.mkdtemp(prefix='bench_recorder-'))
    processes = []

    def start(cmd, name):
        process = RosProcess([str(c) for c in cmd], env, work / f'{name}.log', name)
        processes.append(process)
        return process

    stop_commands = threading.Event()
    try:
        recorder = start([resolve_executable('mmir_bag', 'record'), '-o', work / 'bag'], 'record')
        recorder.wait_for_output('recording to', 60.0)
        if options.source == 'sim':
            sim = start(
                [
                    resolve_executable('mmir_sim', 'sim_node'),
                    '--ros-args',
                    '-p',
                    'camera_rate_hz:=0.0',
                ],
                'sim_node',
            )
            sim.wait_for_output('ready', 60.0)
            threading.Thread(
                target=command_gait, args=(stop_commands, lease.domain_id), daemon=True
            ).start()
            recorder.wait_for_output('recording /imu/data_raw', 60.0)
            recorder.wait_for_output('recording /ground_truth/module_poses', 60.0)
            time.sleep(1.0)  # every topic subscribed
        else:
            publisher = start(
                [sys.executable, PUBLISHER, '--duration', options.seconds, '--wait-subscriber'],
                'stream_publisher',
            )
            publisher.wait_for_output('^publishing', 60.0)
        cpu0, wall0 = process_cpu_s(recorder.pid), time.monotonic()
        if options.source == 'sim':
            time.sleep(options.seconds)
        else:
            publisher.wait(options.seconds + 60.0)
        cpu1, wall1 = process_cpu_s(recorder.pid), time.monotonic()
        time.sleep(0.5)  # messages in flight
        recorder.send_signal(signal.SIGINT)
        recorder.wait(60.0)
        output = recorder.output
    finally:
        stop_commands.set()
        for process in reversed(processes):
            process.stop()
        lease.release()

    table = output[output.rindex('topic ') :]
    rows = re.findall(r'^(/\S+)\s+\S+\s+(\d+)\s+(\d+)$', table, re.MULTILINE)
    counts = {topic: (int(received), int(written)) for topic, received, written in rows}
    window_s = wall1 - wall0
    written = sum(w for _, w in counts.values())
    print(
        f'source {options.source}, window {window_s:.1f} s, recorder CPU '
        f'{100.0 * (cpu1 - cpu0) / window_s:.1f} % of one core'
    )
    info = yaml.safe_load((work / 'bag' / 'metadata.yaml').read_text())
    span_s = info['rosbag2_bagfile_information']['duration']['nanoseconds'] / 1e9
    print(
        f'written: {written} messages in {span_s:.1f} s (first to last), '
        f'{written / span_s:.0f} messages/s'
    )
    published = {}
    if options.source == 'stream':
        match = re.search(r'published (.*)$', publisher.output, re.MULTILINE)
        keys = {
            'imu': '/imu/data_raw',
            'mag': '/imu/mag',
            'poses': '/ground_truth/module_poses',
            'commands': '/gait_command',
        }
        published = {keys[k]: int(v) for k, v in (i.split('=') for i in match[1].split())}
    print(f'{"topic":<30} {"published":>9} {"received":>9} {"written":>9} {"dropped":>8}')
    for topic, (received, written) in sorted(counts.items()):
        sent = published.get(topic)
        dropped = (sent if sent is not None else received) - written
        print(
            f'{topic:<30} {sent if sent is not None else "-":>9} {received:>9} '
            f'{written:>9} {dropped:>8}'
        )
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
