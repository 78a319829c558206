"""Keys and tags: HMAC-SHA256 over a pre-shared key, truncated to 8 bytes.

HELLO is signed with the pre-shared key itself. Every other frame is signed
with a per-session, per-direction key derived from the pre-shared key and the
two nonces of the handshake, so a frame recorded in one session (or one
direction) never verifies in another.
"""

from __future__ import annotations

import hashlib
import hmac

from .frame import TAG_SIZE

MIN_KEY_SIZE = 16
SESSION_LABEL = b'MMIR-SESSION'
PC_TO_MCU = 0x01
MCU_TO_PC = 0x02


def derive_key(psk: bytes, direction: int, pc_nonce: bytes, mcu_nonce: bytes) -> bytes:
    """Session key of one direction: HMAC-SHA256(psk, label | direction | pc_nonce | mcu_nonce)."""
    info = SESSION_LABEL + bytes([direction]) + pc_nonce + mcu_nonce
    return hmac.new(psk, info, hashlib.sha256).digest()


class Signer:
    """Computes and verifies truncated HMAC-SHA256 tags with one key."""

    def __init__(self, key: bytes):
        self._template = hmac.new(key, digestmod=hashlib.sha256)

    def tag(self, data: bytes) -> bytes:
        """First 8 bytes of HMAC-SHA256(key, data)."""
        mac = self._template.copy()
        mac.update(data)
        return mac.digest()[:TAG_SIZE]

    def verify(self, data: bytes, tag: bytes) -> bool:
        """Constant-time check of a tag."""
        return hmac.compare_digest(self.tag(data), tag)
