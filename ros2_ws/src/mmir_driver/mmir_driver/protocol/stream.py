"""Cut frames out of a serial byte stream, resynchronising after garbage.

Frames are sent back to back with no escaping. The parser looks for the magic
byte, reads the length from the header, and accepts the candidate only if its
CRC matches; otherwise it drops that one byte and searches again, so a frame
that follows garbage or a damaged frame is still found.
"""

from __future__ import annotations

from .frame import (
    CRC,
    HEADER_SIZE,
    LENGTH_OFFSET,
    MAGIC,
    MAX_PAYLOAD_SIZE,
    OVERHEAD_SIZE,
    crc16,
)

_MAGIC_BYTE = bytes([MAGIC])


class StreamParser:
    """Feed bytes as they arrive; get back whole, CRC-valid frames for ``Codec.decode``.

    The buffer never holds more than one maximum-size frame minus one byte.
    """

    def __init__(self):
        self._buffer = bytearray()
        self.discarded_bytes = 0  # bytes skipped while searching for a frame
        self.crc_failures = 0  # candidate frames (magic byte found) that failed the CRC

    def feed(self, data: bytes) -> list[bytes]:
        """Append received bytes; return the frames completed by them, in order."""
        buffer = self._buffer
        buffer += data
        frames = []
        while True:
            start = buffer.find(_MAGIC_BYTE)
            if start < 0:
                self._discard(len(buffer))
                break
            self._discard(start)
            if len(buffer) < HEADER_SIZE:
                break
            payload_size = buffer[LENGTH_OFFSET] | buffer[LENGTH_OFFSET + 1] << 8
            if payload_size > MAX_PAYLOAD_SIZE:
                self._discard(1)
                continue
            frame_size = OVERHEAD_SIZE + payload_size
            if len(buffer) < frame_size:
                break
            crc_start = frame_size - CRC.size
            if crc16(buffer[:crc_start]) == buffer[crc_start] | buffer[crc_start + 1] << 8:
                frames.append(bytes(buffer[:frame_size]))
                del buffer[:frame_size]
            else:
                self.crc_failures += 1
                self._discard(1)
        return frames

    def _discard(self, count: int):
        if count:
            del self._buffer[:count]
            self.discarded_bytes += count
