"""The robot's command curves: speed against crank frequency, yaw rate against frequency and angle.

They turn a velocity (cmd_vel) into a gait and back, and give odometry its distance per
crank cycle. They are data: ``mmir-model curves`` computes them from the dynamic model for
each robot and surface and writes them to mmir_description's
``config/command_curves/<robot>.yaml`` (a test fails when a checked-in table differs from
what the model gives); the hardware driver and key_teleop read them from there; the
simulator computes its own live, for its effects. The file::

    format: mmir-command-curves-v1
    robot: mmir_v2
    surfaces:
      carpet:
        speed:                    # straight runs from rest
          crank_hz: [0.0, 0.5, ...]
          speed_m_s: [0.0, ...]   # average forward speed, made non-decreasing
        turn:                     # straight-start runs at each frequency and angle
          crank_hz: [0.0, 1.0, ...]
          theta_rad: [0.0, ...]   # |relative angle|, 0 to the servo's limit
          yaw_rate_left_rad_s: [[...], ...]   # one row per frequency, theta >= 0
          yaw_rate_right_rad_s: [[...], ...]  # minus the yaw rate for theta <= 0

Plain Python, numpy and YAML.
"""

from __future__ import annotations

import math
import os
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

FORMAT = 'mmir-command-curves-v1'
CURVES_FOLDER = 'command_curves'


class CurvesError(ValueError):
    """A command curve table is missing or malformed (one line naming the file)."""


@dataclass(frozen=True)
class SpeedCurve:
    """Average forward speed (m/s) against crank frequency (Hz), and its inverse.

    frequencies_hz rise from 0; speeds_m_s do not fall (the model's curve can flatten or
    fall at high frequency, where slip grows; the inverse takes the lowest frequency
    reaching a speed).
    """

    frequencies_hz: np.ndarray
    speeds_m_s: np.ndarray

    def __post_init__(self):
        f, v = np.asarray(self.frequencies_hz, float), np.asarray(self.speeds_m_s, float)
        object.__setattr__(self, 'frequencies_hz', f)
        object.__setattr__(self, 'speeds_m_s', v)
        if f.ndim != 1 or f.shape != v.shape or f.size < 2 or f[0] != 0.0:
            raise CurvesError('speed curve: need matching lists from 0 Hz, at least two')
        if np.any(np.diff(f) <= 0.0) or np.any(np.diff(v) < 0.0) or v[0] != 0.0:
            raise CurvesError('speed curve: frequencies must rise and speeds must not fall')

    @property
    def max_speed_m_s(self) -> float:
        """Fastest average speed the robot reaches on this surface (m/s)."""
        return float(self.speeds_m_s[-1])

    def frequency_for(self, speed_m_s: float) -> float:
        """Crank frequency (Hz) giving this average forward speed; clamped to the range."""
        speed = min(max(speed_m_s, 0.0), self.max_speed_m_s)
        rising = np.concatenate([[True], np.diff(self.speeds_m_s) > 0.0])
        return float(np.interp(speed, self.speeds_m_s[rising], self.frequencies_hz[rising]))

    def speed_for(self, crank_hz: float) -> float:
        """Average forward speed (m/s) at a crank frequency."""
        return float(np.interp(crank_hz, self.frequencies_hz, self.speeds_m_s))


@dataclass(frozen=True)
class TurnCurves:
    """Average yaw rate (rad/s) over crank frequency and |relative angle|, to each side.

    left[i, j]: yaw rate at frequencies_hz[i] and theta = +thetas_rad[j]; right[i, j]:
    minus the yaw rate at theta = -thetas_rad[j] (both positive for a robot turning the
    way it is steered).
    """

    frequencies_hz: np.ndarray
    thetas_rad: np.ndarray
    left: np.ndarray
    right: np.ndarray

    def __post_init__(self):
        for name in ('frequencies_hz', 'thetas_rad', 'left', 'right'):
            object.__setattr__(self, name, np.asarray(getattr(self, name), float))
        f, th = self.frequencies_hz, self.thetas_rad
        shape = (f.size, th.size)
        if f.ndim != 1 or th.ndim != 1 or f.size < 2 or th.size < 1 or f[0] != 0.0:
            raise CurvesError('turn curves: need frequencies from 0 Hz and angles from 0')
        if self.left.shape != shape or self.right.shape != shape:
            raise CurvesError(f'turn curves: yaw rate tables must be {shape[0]} x {shape[1]}')
        if np.any(np.diff(f) <= 0.0) or np.any(np.diff(th) <= 0.0) or th[0] != 0.0:
            raise CurvesError('turn curves: frequencies and angles must rise from 0')

    @property
    def max_theta_rad(self) -> float:
        """Largest |relative angle| in the table (rad)."""
        return float(self.thetas_rad[-1])

    def _at(self, crank_hz: float, left: bool) -> np.ndarray:
        """Yaw rate at each table angle, at this frequency (clamped to the table)."""
        side = self.left if left else self.right
        f = min(max(crank_hz, 0.0), float(self.frequencies_hz[-1]))
        return np.array(
            [np.interp(f, self.frequencies_hz, side[:, j]) for j in range(self.thetas_rad.size)]
        )

    def max_yaw_rate(self, crank_hz: float, left: bool = True) -> float:
        """Largest yaw rate magnitude reachable at this frequency to one side (rad/s)."""
        return float(np.max(self._at(crank_hz, left)))

    def angle_of_max_yaw_rate(self, crank_hz: float, left: bool = True) -> float:
        """|theta| (rad) at which the yaw rate to one side peaks, at this frequency."""
        return float(self.thetas_rad[int(np.argmax(self._at(crank_hz, left)))])

    def theta_for(self, crank_hz: float, yaw_rate_rad_s: float) -> float:
        """Smallest |theta| (rad, signed) giving this yaw rate at this frequency.

        A yaw rate beyond the largest reachable one gives the angle at which the yaw
        rate peaks (turning further would turn slower); where no angle turns the robot
        (0 Hz) any non-zero yaw rate gives the full angle to its side.
        """
        left = yaw_rate_rad_s >= 0.0
        rising = np.maximum.accumulate(self._at(crank_hz, left))
        if rising[-1] <= 0.0:
            if yaw_rate_rad_s == 0.0:
                return 0.0
            return math.copysign(self.max_theta_rad, yaw_rate_rad_s)
        target = min(abs(yaw_rate_rad_s), rising[-1])
        keep = np.concatenate([[True], np.diff(rising) > 0.0])
        theta = float(np.interp(target, rising[keep], self.thetas_rad[keep]))
        return theta if left else -theta

    def yaw_rate_for(self, crank_hz: float, theta_rad: float) -> float:
        """Average yaw rate (rad/s, + = left) at this frequency and relative angle."""
        per_theta = self._at(crank_hz, theta_rad >= 0.0)
        rate = float(np.interp(abs(theta_rad), self.thetas_rad, per_theta))
        return rate if theta_rad >= 0.0 else -rate


@dataclass(frozen=True)
class CommandCurves:
    """The command curves of one robot on one surface."""

    robot: str
    surface: str
    speed: SpeedCurve
    turn: TurnCurves


# --------------------------------------------------------------------------- files


def curves_path(robot: str) -> Path:
    """The table mmir_description ships for a robot name."""
    from mmir_description.params import data_dir

    return data_dir() / CURVES_FOLDER / f'{robot}.yaml'


def load_command_curves(robot: str, surface: str, path: str | os.PathLike = '') -> CommandCurves:
    """The curves of robot on surface, from path or from mmir_description's table.

    Raises CurvesError naming the file: missing table (a robot given as a YAML path has
    none: make one with ``mmir-model curves``), unknown surface, malformed values.
    """
    if not path and (robot.endswith(('.yaml', '.yml')) or os.sep in robot):
        raise CurvesError(
            f"robot '{robot}' is a file: it has no command curve table in "
            'mmir_description; write one with `mmir-model curves --robot '
            f'{robot} --out FILE` and give it as command_curves'
        )
    file = Path(path) if path else curves_path(robot)
    tables = read_curves_file(file)
    if tables.robot_name != Path(robot).stem and not path:
        raise CurvesError(f"{file}: robot is '{tables.robot_name}', expected '{robot}'")
    if surface not in tables.surfaces:
        known = ', '.join(sorted(tables.surfaces))
        raise CurvesError(f"{file}: no curves for surface '{surface}' (has: {known})")
    return tables.surfaces[surface]


@dataclass(frozen=True)
class CurvesFile:
    """A robot's command curve table: its name and the curves of each surface."""

    robot_name: str
    surfaces: dict[str, CommandCurves]


def read_curves_file(path: str | os.PathLike) -> CurvesFile:
    """Read and check a command curve table (CurvesError naming the file on any fault)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except FileNotFoundError:
        raise CurvesError(
            f'{path}: no command curve table (mmir-model curves writes one)'
        ) from None
    except (OSError, UnicodeDecodeError) as error:
        raise CurvesError(f'{path}: cannot read: {error}') from None
    except yaml.YAMLError:
        raise CurvesError(f'{path}: not valid YAML') from None
    if not isinstance(data, dict) or data.get('format') != FORMAT:
        raise CurvesError(f'{path}: not an {FORMAT} file')
    robot = str(data.get('robot', ''))
    surfaces = data.get('surfaces')
    if not robot or not isinstance(surfaces, dict) or not surfaces:
        raise CurvesError(f'{path}: needs robot and at least one surface')
    curves = {}
    for surface, table in surfaces.items():
        try:
            speed, turn = table['speed'], table['turn']
            curves[surface] = CommandCurves(
                robot,
                surface,
                SpeedCurve(speed['crank_hz'], speed['speed_m_s']),
                TurnCurves(
                    turn['crank_hz'],
                    turn['theta_rad'],
                    turn['yaw_rate_left_rad_s'],
                    turn['yaw_rate_right_rad_s'],
                ),
            )
        except (KeyError, TypeError, ValueError) as error:
            detail = f'missing {error}' if isinstance(error, KeyError) else str(error)
            raise CurvesError(f'{path}: surfaces.{surface}: {detail}') from None
        for name, values in (
            ('speed', curves[surface].speed.speeds_m_s),
            ('turn', curves[surface].turn.left),
            ('turn', curves[surface].turn.right),
        ):
            if not np.all(np.isfinite(values)):
                raise CurvesError(f'{path}: surfaces.{surface}.{name}: values must be finite')
    return CurvesFile(robot, curves)


def _numbers(values, digits: int | None = 6) -> str:
    """A flow list of values with this many significant digits (-0 written as 0).

    None: as many as give the same float back (the frequencies and angles the curves are
    sampled at, so the table's ends are the robot's limits exactly).
    """
    numbers = [float(v) + 0.0 for v in np.asarray(values).ravel()]
    texts = [repr(v) if digits is None else f'{v:.{digits}g}' for v in numbers]
    return '[' + ', '.join(texts) + ']'


def _rows(table: np.ndarray) -> list[str]:
    """A block list of flow lists, one per row of table."""
    return [f'        - {_numbers(row)}' for row in table]


def curves_text(curves: list[CommandCurves], how: str) -> str:
    """A command curve table holding curves (one robot, any surfaces) as YAML text.

    how: how the numbers were made, written as the file's first comment.
    """
    robots = {c.robot for c in curves}
    if len(robots) != 1:
        raise CurvesError(f'one robot per table, got {sorted(robots)}')
    lines = [
        *(f'# {line}' for line in textwrap.wrap(how, 95)),
        '# Do not edit by hand: regenerate (README: command curves).',
        f'format: {FORMAT}',
        f'robot: {robots.pop()}',
        'surfaces:',
    ]
    for c in curves:
        lines += [
            f'  {c.surface}:',
            '    speed:',
            f'      crank_hz: {_numbers(c.speed.frequencies_hz, None)}',
            f'      speed_m_s: {_numbers(c.speed.speeds_m_s)}',
            '    turn:',
            f'      crank_hz: {_numbers(c.turn.frequencies_hz, None)}',
            f'      theta_rad: {_numbers(c.turn.thetas_rad, None)}',
            '      yaw_rate_left_rad_s:',
            *_rows(c.turn.left),
            '      yaw_rate_right_rad_s:',
            *_rows(c.turn.right),
        ]
    return '\n'.join(lines) + '\n'
