"""The teleop's command as a held state, changed in steps by key actions, with a dead-man stop.

Plain Python, no ROS, no terminal. Times are seconds on a monotonic clock supplied by the caller.

Behaviour (the contract the README documents):

- Each key action changes the held command by one step (``FASTER``/``SLOWER`` the crank
  frequency, ``LEFT``/``RIGHT`` the relative angle, left = positive theta) or keeps it
  (``KEEP``); the command stays what it is between key events, so a held key whose repeats
  arrive irregularly neither stutters nor drops to zero.
- Every key event (any key, bound or not) restarts the dead-man timer. When ``deadman_s`` pass
  without a key event, the command becomes a stop: ``enable`` false, crank 0 Hz; the relative
  angle is kept (a stopped robot's servo holds its angle). The next step key starts from there.
- ``STOP`` is that same stop at once. ``QUIT`` is handled by the caller.
"""

from __future__ import annotations

import dataclasses
import enum


class Action(enum.Enum):
    """What a key asks for."""

    FASTER = 'faster'
    SLOWER = 'slower'
    LEFT = 'left'
    RIGHT = 'right'
    KEEP = 'keep'
    STOP = 'stop'
    QUIT = 'quit'


@dataclasses.dataclass(frozen=True)
class Command:
    """One gait command: crank frequency (Hz, >= 0), relative angle (rad, + = left), enable."""

    crank_hz: float
    theta_rad: float
    enable: bool

    @property
    def is_stop(self) -> bool:
        """True for a stop (crank disabled, 0 Hz)."""
        return not self.enable and self.crank_hz == 0.0


@dataclasses.dataclass(frozen=True)
class CommandLimits:
    """Largest commands and step sizes: max_crank_hz (Hz), max_theta_rad (rad), steps."""

    max_crank_hz: float
    max_theta_rad: float
    crank_step_hz: float
    theta_step_rad: float

    def clamped_to(
        self, robot_max_crank_hz: float, robot_max_theta_rad: float
    ) -> tuple[CommandLimits, list[str]]:
        """These limits within the robot's, steps within the limits; and a line per change.

        Raises ValueError (one line naming the parameter) for a negative, zero or non-finite
        value where a positive one is needed.
        """
        for name in ('max_crank_hz', 'max_theta_rad', 'crank_step_hz', 'theta_step_rad'):
            value = getattr(self, name)
            if not value >= 0.0 or value == float('inf'):
                raise ValueError(f'{name} must be a finite number >= 0, got {value}')
        notes = []

        def clamp(name: str, value: float, bound: float, what: str) -> float:
            if value > bound:
                notes.append(f'{name} {value:g} clamped to {bound:g} ({what})')
                return bound
            return value

        max_crank = clamp(
            'max_crank_hz', self.max_crank_hz, robot_max_crank_hz, "the robot's max_crank_hz"
        )
        max_theta = clamp(
            'max_theta_rad', self.max_theta_rad, robot_max_theta_rad, "the robot's max_theta_rad"
        )
        crank_step = clamp('crank_step_hz', self.crank_step_hz, max_crank, 'max_crank_hz')
        theta_step = clamp('theta_step_rad', self.theta_step_rad, max_theta, 'max_theta_rad')
        if max_crank > 0.0 and crank_step == 0.0:
            raise ValueError('crank_step_hz must be > 0')
        if max_theta > 0.0 and theta_step == 0.0:
            raise ValueError('theta_step_rad must be > 0')
        return CommandLimits(max_crank, max_theta, crank_step, theta_step), notes


STOP = Command(crank_hz=0.0, theta_rad=0.0, enable=False)


class HeldCommand:
    """The command held between key events, with the dead-man stop (see the module docstring)."""

    def __init__(self, limits: CommandLimits, deadman_s: float, now_s: float):
        if not deadman_s > 0.0 or deadman_s == float('inf'):
            raise ValueError(f'deadman_s must be a finite number > 0, got {deadman_s}')
        self.limits = limits
        self.deadman_s = deadman_s
        self._command = STOP
        self._last_key_s = now_s
        self.deadman_tripped = False

    def press(self, action: Action | None, now_s: float) -> None:
        """Apply one key event at time now_s (None: a key without a binding, still a key event)."""
        self._last_key_s = now_s
        self.deadman_tripped = False
        c, lim = self._command, self.limits
        if action is Action.FASTER:
            c = Command(min(c.crank_hz + lim.crank_step_hz, lim.max_crank_hz), c.theta_rad, True)
        elif action is Action.SLOWER:
            c = Command(max(c.crank_hz - lim.crank_step_hz, 0.0), c.theta_rad, True)
        elif action is Action.LEFT:
            c = Command(c.crank_hz, min(c.theta_rad + lim.theta_step_rad, lim.max_theta_rad), True)
        elif action is Action.RIGHT:
            c = Command(
                c.crank_hz, max(c.theta_rad - lim.theta_step_rad, -lim.max_theta_rad), True
            )
        elif action is Action.STOP:
            c = Command(0.0, c.theta_rad, False)
        self._command = c

    def stop(self) -> None:
        """Stop now (crank off, angle kept), as on quit or a lost terminal."""
        self._command = Command(0.0, self._command.theta_rad, False)

    def current(self, now_s: float) -> Command:
        """The command to send at time now_s: the held one, or a stop once the dead-man trips."""
        if not self._command.is_stop and now_s - self._last_key_s >= self.deadman_s:
            self.stop()
            self.deadman_tripped = True
        return self._command

    def seconds_to_deadman(self, now_s: float) -> float | None:
        """Seconds left before the dead-man stop (None while already stopped)."""
        if self._command.is_stop:
            return None
        return max(self.deadman_s - (now_s - self._last_key_s), 0.0)
