"""Outer frame of the MMIR link: header, payload, truncated HMAC tag, CRC.

The outer frame is frozen across protocol versions, so any receiver can
delimit, check and reject a frame of a version it does not speak::

    header (14 B) | payload (0..1024 B) | tag (8 B) | CRC-16 (2 B)

All integers are little-endian. See docs/protocol.md for the contract.
"""

from __future__ import annotations

import binascii
import enum
import struct
from dataclasses import dataclass

MAGIC = 0xA5
HEADER = struct.Struct('<BBBBIIH')  # magic, version, type, flags, seq, timestamp_us, length
CRC = struct.Struct('<H')
TAG_SIZE = 8
HEADER_SIZE = HEADER.size
TRAILER_SIZE = TAG_SIZE + CRC.size
OVERHEAD_SIZE = HEADER_SIZE + TRAILER_SIZE
MAX_PAYLOAD_SIZE = 1024
MAX_FRAME_SIZE = OVERHEAD_SIZE + MAX_PAYLOAD_SIZE
LENGTH_OFFSET = HEADER_SIZE - 2
SEQ_MAX = 0xFFFF_FFFF
CRC_INIT = 0xFFFF


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor)."""
    return binascii.crc_hqx(data, CRC_INIT)


class Reason(enum.Enum):
    """Why a frame was rejected; one counter each in the driver's link status."""

    CRC = 'crc'  # wrong magic byte or CRC mismatch
    AUTH = 'auth'  # tag does not verify, or no session to verify it with
    VERSION = 'version'  # version, flags or message type not of the negotiated version
    LENGTH = 'length'  # frame or payload size wrong
    RANGE = 'range'  # a field outside its documented range
    REPLAY = 'replay'  # sequence number not newer than the last accepted one


@dataclass(frozen=True)
class Rejected:
    """A frame that was dropped, with the reason and a human-readable detail.

    ``authenticated``: its tag verified (it failed a later check), so it comes from the
    key's holder; only such a frame may change the receiver's state (a refused handshake).
    """

    reason: Reason
    detail: str
    authenticated: bool = False


@dataclass(frozen=True)
class Header:
    """The 14-byte frame header (magic byte implied)."""

    version: int
    msg_type: int
    flags: int
    seq: int  # per sender and session, +1 per frame
    timestamp_us: int  # sender's clock, µs, modulo 2**32
    payload_size: int


def seal(version: int, msg_type: int, seq: int, timestamp_us: int, payload: bytes, sign) -> bytes:
    """Build a complete frame (flags 0); ``sign(data) -> tag`` computes the truncated HMAC."""
    head = HEADER.pack(MAGIC, version, msg_type, 0, seq, timestamp_us, len(payload))
    signed = head + payload
    body = signed + sign(signed)
    return body + CRC.pack(crc16(body))


def open_frame(frame: bytes) -> tuple[Header, bytes, bytes] | Rejected:
    """Check size, magic, length field and CRC; return (header, signed bytes, tag).

    The signed bytes are the header and payload, the input of the tag.
    ``frame`` must hold exactly one frame (one UDP datagram, or one frame cut
    out of the serial stream by the stream parser).
    """
    size = len(frame)
    if size < OVERHEAD_SIZE or size > MAX_FRAME_SIZE:
        return Rejected(
            Reason.LENGTH, f'frame of {size} B outside {OVERHEAD_SIZE}..{MAX_FRAME_SIZE}'
        )
    magic, version, msg_type, flags, seq, timestamp_us, payload_size = HEADER.unpack_from(frame)
    if magic != MAGIC:
        return Rejected(Reason.CRC, f'magic byte 0x{magic:02x}, expected 0x{MAGIC:02x}')
    if payload_size != size - OVERHEAD_SIZE:
        return Rejected(
            Reason.LENGTH, f'length field {payload_size} B, frame carries {size - OVERHEAD_SIZE} B'
        )
    (crc,) = CRC.unpack_from(frame, size - CRC.size)
    if crc != crc16(frame[: size - CRC.size]):
        return Rejected(Reason.CRC, 'CRC mismatch')
    header = Header(version, msg_type, flags, seq, timestamp_us, payload_size)
    tag_start = HEADER_SIZE + payload_size
    return header, bytes(frame[:tag_start]), bytes(frame[tag_start : tag_start + TAG_SIZE])
