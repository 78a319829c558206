"""Progress of long analyses on the terminal: what is being done, time spent, time left.

The estimate of what is left extrapolates the time spent so far over the
share of the work done (work counted in the caller's units, such as
model fits), once at least MIN_SHARE of it is done.
"""

from __future__ import annotations

import sys
import time

MIN_SHARE = 0.05


class Progress:
    """Prints '[command] message (12.3 s, about 20 s left)' lines to stderr."""

    def __init__(self, command: str, quiet: bool = False, stream=None, clock=time.monotonic):
        self.command = command
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.clock = clock
        self.started = clock()

    def elapsed_s(self) -> float:
        """Seconds since the start."""
        return self.clock() - self.started

    def __call__(self, message: str, done: float = 0.0, total: float = 0.0) -> None:
        """Report message; done of total work units are finished."""
        if self.quiet:
            return
        elapsed = self.elapsed_s()
        timing = f'{elapsed:.1f} s'
        if total > 0 and done / total >= MIN_SHARE:
            left = elapsed * (total - done) / done
            timing += f', about {left:.0f} s left'
        print(f'[{self.command}] {message} ({timing})', file=self.stream, flush=True)
