"""When each recorded message is due during playback, and a player that keeps to it (no ROS).

``schedule(passes, options)`` turns the messages of a bag, in recorded (receive-time) order,
into ``Event`` s: each message is due ``(t - start) / rate`` seconds after playback starts,
where ``start`` is the bag's first time plus ``start_offset_s``; messages before it are
skipped. With ``clock_hz`` there are clock ticks every ``1 / clock_hz`` seconds of bag time as
well. With ``loop`` the bag is played again and again (each pass due where the previous one
ended; the bag time starts over, as ``ros2 bag play --loop`` does).

``Player(publish, publish_clock).play(events, stop)`` sleeps until each event is due (on a
monotonic clock, interruptible by ``stop``), publishes it, and records how late it was.
With a clock, ``publish_clock`` also gets each message's bag time just before the message,
so a node on /clock time never sees a message stamped after its clock.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PlaybackOptions:
    """How to play: speed factor, repeat, where to start (s of bag time), clock rate (Hz)."""

    rate: float = 1.0
    loop: bool = False
    start_offset_s: float = 0.0
    clock_hz: float = 0.0

    def __post_init__(self):
        for name in ('rate', 'start_offset_s', 'clock_hz'):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f'{name} must be a finite number >= 0, got {value}')
        if self.rate == 0.0:
            raise ValueError('rate must be > 0')


@dataclass(frozen=True)
class Event:
    """Something to publish ``due_s`` after playback starts: a message, or a clock tick."""

    due_s: float
    bag_time_ns: int
    topic: str | None = None  # None: a clock tick
    data: bytes = b''


def schedule(
    passes: Callable[[], Iterable[tuple[str, int, bytes]]], start_ns: int, options: PlaybackOptions
) -> Iterator[Event]:
    """Events in due order; ``passes()`` yields (topic, bag time ns, data) anew for each pass.

    ``start_ns`` is the bag's first time (ns); see the module docstring.
    """
    begin_ns = start_ns + round(options.start_offset_s * 1e9)
    tick_ns = round(1e9 / options.clock_hz) if options.clock_hz > 0.0 else 0
    offset_s = 0.0
    while True:
        last_ns = begin_ns
        next_tick_ns = begin_ns
        played = False
        for topic, time_ns, data in passes():
            if time_ns < begin_ns:
                continue
            while tick_ns and next_tick_ns < time_ns:
                yield Event(
                    offset_s + (next_tick_ns - begin_ns) / 1e9 / options.rate, next_tick_ns
                )
                next_tick_ns += tick_ns
            played = True
            last_ns = time_ns
            yield Event(offset_s + (time_ns - begin_ns) / 1e9 / options.rate, time_ns, topic, data)
        if not (options.loop and played):
            return
        offset_s += (last_ns - begin_ns) / 1e9 / options.rate


@dataclass
class PlayStats:
    """What a playback did: messages per topic, clock ticks, lateness of each message (s)."""

    messages: dict[str, int] = field(default_factory=dict)
    clock_ticks: int = 0
    lateness_s: list[float] = field(default_factory=list)
    stopped: bool = False

    def summary(self) -> str:
        """One line: counts and lateness (median, 99th percentile, max), ms."""
        total = sum(self.messages.values())
        line = f'played {total} messages on {len(self.messages)} topics'
        if self.lateness_s:
            late = np.array(self.lateness_s) * 1000.0
            line += (
                f'; published after their due time by median {np.median(late):.2f} ms, '
                f'p99 {np.percentile(late, 99):.2f} ms, max {late.max():.2f} ms'
            )
        if self.clock_ticks:
            line += f'; {self.clock_ticks} clock ticks'
        return line + (' (stopped early)' if self.stopped else '')


def _wait(seconds: float, stop: threading.Event) -> bool:
    return stop.wait(seconds)


class Player:
    """Publishes events when due; publishing, the clock and the waiting are injected.

    ``now()`` is monotonic time (s); ``wait(seconds, stop)`` returns True if ``stop`` was set.
    """

    def __init__(
        self,
        publish: Callable[[str, bytes], None],
        publish_clock: Callable[[int], None] | None = None,
        now: Callable[[], float] = time.monotonic,
        wait: Callable[[float, threading.Event], bool] = _wait,
    ):
        self.publish = publish
        self.publish_clock = publish_clock
        self.now = now
        self.wait = wait

    def play(self, events: Iterable[Event], stop: threading.Event | None = None) -> PlayStats:
        """Play until the events end or ``stop`` is set; return the stats."""
        stop = stop or threading.Event()
        stats = PlayStats()
        start = self.now()
        for event in events:
            pause = start + event.due_s - self.now()
            if (pause > 0.0 and self.wait(pause, stop)) or stop.is_set():
                stats.stopped = True
                break
            if event.topic is None:
                if self.publish_clock is not None:
                    self.publish_clock(event.bag_time_ns)
                    stats.clock_ticks += 1
                continue
            stats.lateness_s.append(max(0.0, self.now() - start - event.due_s))
            if self.publish_clock is not None:
                self.publish_clock(event.bag_time_ns)
            self.publish(event.topic, event.data)
            stats.messages[event.topic] = stats.messages.get(event.topic, 0) + 1
        return stats
