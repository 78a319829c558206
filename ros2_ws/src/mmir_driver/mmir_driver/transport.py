"""Byte transports of the link: UDP datagrams or a serial line, the same frames on both.

A transport is non-blocking: ``receive()`` returns the whole frames that have
arrived (one per datagram; cut out of the byte stream on serial), ``send()``
writes one frame, ``fileno()`` is for ``select``.
"""

from __future__ import annotations

import socket

import serial

from .protocol import MAX_FRAME_SIZE, StreamParser

RECEIVE_BUFFER_SIZE = 4096  # larger than any frame, so an oversized datagram is seen as such
SERIAL_BAUD = 921600


class UdpTransport:
    """UDP to the robot: frames to ``remote_host:remote_port``, from a local port.

    ``local_port`` 0 lets the OS choose (see ``local_address``). Datagrams
    from any source are returned: authentication decides what is accepted.
    """

    def __init__(
        self, remote_host: str, remote_port: int, local_host: str = '0.0.0.0', local_port: int = 0
    ):
        self.remote = (remote_host, remote_port)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)
        self._sock.bind((local_host, local_port))
        self.local_address = self._sock.getsockname()
        self.description = f'udp://{remote_host}:{remote_port}'
        self.send_errors = 0

    def fileno(self) -> int:
        return self._sock.fileno()

    def send(self, frame: bytes):
        """Send one frame as one datagram; a failed send is counted, not raised."""
        try:
            self._sock.sendto(frame, self.remote)
        except OSError:
            self.send_errors += 1

    def receive(self) -> list[bytes]:
        """Every datagram waiting, each as it arrived."""
        frames = []
        while True:
            try:
                frames.append(self._sock.recv(RECEIVE_BUFFER_SIZE))
            except (BlockingIOError, InterruptedError):
                return frames
            except OSError:  # e.g. ICMP port unreachable reported on the next call
                self.send_errors += 1
                return frames

    def close(self):
        self._sock.close()


class SerialTransport:
    """A serial line (the MCU's spare UART, or a pseudo-terminal) through pyserial."""

    def __init__(self, port: str, baud: int = SERIAL_BAUD):
        self._serial = serial.Serial(port, baud, timeout=0, write_timeout=0)
        self._parser = StreamParser()
        self.description = f'serial://{port}'
        self.send_errors = 0

    @property
    def parser(self) -> StreamParser:
        """The stream parser (its counters of discarded bytes and CRC failures)."""
        return self._parser

    def fileno(self) -> int:
        return self._serial.fileno()

    def send(self, frame: bytes):
        """Queue one frame on the line; a frame that does not fit the buffer is counted."""
        try:
            self._serial.write(frame)
        except (serial.SerialTimeoutException, serial.SerialException, OSError):
            self.send_errors += 1

    def receive(self) -> list[bytes]:
        """Frames completed by the bytes waiting on the line."""
        try:
            data = self._serial.read(max(self._serial.in_waiting, 1) + MAX_FRAME_SIZE)
        except (serial.SerialException, OSError):
            return []
        return self._parser.feed(data) if data else []

    def close(self):
        self._serial.close()
