"""MCU time to local time: unwrapping the 32-bit µs clock and stamping."""

from __future__ import annotations

WRAP_US = 1 << 32
SYNC_WINDOW_S = 2.0


class McuClock:
    """Maps MCU timestamps (µs modulo 2^32) to local nanoseconds.

    The offset is the smallest (arrival - MCU time) seen over a window of
    ``SYNC_WINDOW_S``: the frames that waited least in the network define it,
    so stamps keep the MCU's sample spacing without the network's jitter, and
    follow the drift of the MCU's crystal from one window to the next.
    ``reset()`` on a new session (the MCU may have rebooted).
    """

    def __init__(self):
        self.reset()

    def reset(self):
        """Forget the MCU's clock (new session)."""
        self._last_raw: int | None = None
        self._epoch_us = 0
        self._offset_ns: int | None = None
        self._window_min_ns: int | None = None
        self._window_end_ns = 0

    def unwrap_us(self, timestamp_us: int) -> int:
        """The MCU time in µs as a growing integer (handles the 71.6 min wrap)."""
        if self._last_raw is not None and timestamp_us < self._last_raw - WRAP_US // 2:
            self._epoch_us += WRAP_US
        self._last_raw = timestamp_us
        return self._epoch_us + timestamp_us

    def stamp_ns(self, timestamp_us: int, arrival_ns: int) -> int:
        """Local time (ns) of the MCU event at ``timestamp_us`` that arrived at ``arrival_ns``."""
        mcu_ns = self.unwrap_us(timestamp_us) * 1000
        offset = arrival_ns - mcu_ns
        if self._window_min_ns is None or offset < self._window_min_ns:
            self._window_min_ns = offset
        if self._offset_ns is None or offset < self._offset_ns:
            self._offset_ns = offset
        if arrival_ns >= self._window_end_ns:
            self._offset_ns = self._window_min_ns
            self._window_min_ns = None
            self._window_end_ns = arrival_ns + int(SYNC_WINDOW_S * 1e9)
        return mcu_ns + self._offset_ns
