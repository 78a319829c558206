"""Start the MMIR stack in the default environment (no ros2 launch): one backend + heading.

    ros2 run mmir_bringup bringup backend:=sim [robot:=mmir_v2] [surface:=carpet]
                                  [use_sim_time:=false]

The same as ``ros2 launch mmir_bringup mmir.launch.py`` on a full ROS install:
the backend (``mmir_sim sim_node`` or ``mmir_driver driver_node``) and, when it is
installed, the heading estimator ``mmir_ahrs ahrs_node``, each as a child process.
SIGINT and SIGTERM are passed on to every child; a child still running 10 s later
is killed. When the backend exits, the others are stopped and bringup exits with
the backend's code. robot_state_publisher (the URDF's frames) needs a full install
and is started only by the launch file.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

BACKENDS = {'sim': ('mmir_sim', 'sim_node'), 'hardware': ('mmir_driver', 'driver_node')}
HEADING = ('mmir_ahrs', 'ahrs_node')
ARGUMENTS = {'backend': 'sim', 'robot': 'mmir_v2', 'surface': 'carpet', 'use_sim_time': 'false'}
STOP_GRACE_S = 10.0


class BringupError(Exception):
    """A bad argument or a missing backend (one line)."""


@dataclass(frozen=True)
class Child:
    """One process to start: a name for messages and its command line."""

    name: str
    cmd: list[str]


def parse_arguments(argv: list[str]) -> dict[str, str]:
    """``name:=value`` arguments over ARGUMENTS' defaults; BringupError on anything else."""
    values = dict(ARGUMENTS)
    for item in argv:
        name, sep, value = item.partition(':=')
        if not sep or name not in ARGUMENTS:
            raise BringupError(f"unknown argument '{item}' (expected "
                               f"{', '.join(n + ':=...' for n in ARGUMENTS)})")
        values[name] = value
    if values['backend'] not in BACKENDS:
        raise BringupError(f"backend:={values['backend']}: expected one of "
                           f"{', '.join(BACKENDS)}")
    if values['use_sim_time'] not in ('true', 'false'):
        raise BringupError(f"use_sim_time:={values['use_sim_time']}: expected true or false")
    return values


def find_executable(package: str, executable: str) -> str | None:
    """Path of an installed, runnable executable as ``ros2 run`` finds it, else None.

    A Python console script counts only if the module it runs can be found.
    """
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    except ImportError:  # pragma: no cover - ament_index_python is a dependency
        return None
    try:
        path = Path(get_package_prefix(package)) / 'lib' / package / executable
    except PackageNotFoundError:
        return None
    if not (path.is_file() and os.access(path, os.X_OK)):
        return None
    try:
        points = importlib.metadata.distribution(package).entry_points
    except importlib.metadata.PackageNotFoundError:
        return str(path)
    for point in points:
        if point.group == 'console_scripts' and point.name == executable:
            module = point.value.partition(':')[0]
            return str(path) if importlib.util.find_spec(module) is not None else None
    return str(path)


def plan(values: dict[str, str], find=find_executable) -> tuple[list[Child], list[str]]:
    """The children to start and notes to print; BringupError if the backend is missing."""
    package, executable = BACKENDS[values['backend']]
    backend = find(package, executable)
    if backend is None:
        if values['backend'] == 'hardware':
            raise BringupError('backend:=hardware is not available yet: mmir_driver '
                               'driver_node is not installed (issue 6); use backend:=sim')
        raise BringupError(f'backend:={values["backend"]}: {package} {executable} is not '
                           'installed (build the workspace: bash scripts/setup.sh)')
    sim_time = ['-p', f"use_sim_time:={values['use_sim_time']}"]
    if values['backend'] == 'sim':
        args = ['-p', f"robot:={values['robot']}", '-p', f"surface:={values['surface']}",
                *sim_time]
    else:
        args = ['-p', f"robot:={values['robot']}"]
    children = [Child(f'{package}/{executable}', [backend, '--ros-args', *args])]
    notes = []
    heading = find(*HEADING)
    if heading is None:
        notes.append('mmir_ahrs ahrs_node is not installed: heading estimation not started')
    else:
        children.append(Child('/'.join(HEADING), [heading, '--ros-args', *sim_time]))
    return children, notes


def run(children: list[Child]) -> int:
    """Start the children, pass on SIGINT/SIGTERM, stop all when the first (backend) ends."""
    received: list[int] = []

    def forward(signum, _frame):
        received.append(signum)

    previous = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    procs: list[subprocess.Popen] = []
    try:
        for child in children:
            procs.append(subprocess.Popen(child.cmd, start_new_session=True))
        backend = procs[0]
        reported: set[int] = set()
        while not received and backend.poll() is None:
            for child, proc in zip(children[1:], procs[1:], strict=True):
                if proc.poll() is not None and proc.pid not in reported:
                    reported.add(proc.pid)
                    print(f'bringup: {child.name} exited with {proc.returncode}; the backend '
                          'keeps running', file=sys.stderr)
            time.sleep(0.1)
        stop_signal = received[0] if received else signal.SIGINT
        _stop(procs, stop_signal)
        if received:
            return 0 if backend.returncode in (0, -stop_signal) else backend.returncode
        print(f'bringup: {children[0].name} exited with {backend.returncode}; stopping',
              file=sys.stderr)
        return backend.returncode or 1
    finally:
        _stop(procs, signal.SIGINT)
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _stop(procs: list[subprocess.Popen], signum: int) -> None:
    """Send signum to every running child, wait STOP_GRACE_S, then SIGKILL the rest."""
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signum)
    deadline = time.monotonic() + STOP_GRACE_S
    for proc in procs:
        try:
            proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def main(argv=None) -> int:
    """Entry point of ``ros2 run mmir_bringup bringup``."""
    argv = sys.argv[1:] if argv is None else argv
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    try:
        children, notes = plan(parse_arguments(argv))
    except BringupError as error:
        print(f'bringup: {error}', file=sys.stderr)
        return 2
    for note in notes:
        print(f'bringup: {note}', file=sys.stderr)
    print(f"bringup: starting {', '.join(c.name for c in children)}", file=sys.stderr)
    return run(children)


if __name__ == '__main__':
    sys.exit(main())
