"""Camera stills: split into CAMERA_CHUNK messages and reassemble with a timeout."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

from .messages import CHUNK_DATA_MAX, MAX_CHUNK_COUNT, CameraChunk, ImageEncoding

STILL_TIMEOUT_S = 1.0
MAX_PENDING_STILLS = 2


@dataclass(frozen=True)
class Still:
    """A complete camera still."""

    image_id: int
    width_px: int
    height_px: int
    encoding: ImageEncoding
    data: bytes
    timestamp_us: int  # MCU capture time, µs, from the header of the first chunk received


def split_still(
    image_id: int, width_px: int, height_px: int, encoding: ImageEncoding, data: bytes
) -> list[CameraChunk]:
    """Cut an encoded still into chunks of at most CHUNK_DATA_MAX bytes."""
    count = -(-len(data) // CHUNK_DATA_MAX)
    if not 1 <= count <= MAX_CHUNK_COUNT:
        raise ValueError(
            f'still of {len(data)} B needs {count} chunks, allowed 1..{MAX_CHUNK_COUNT}'
        )
    return [
        CameraChunk(
            image_id & 0xFFFF,
            index,
            count,
            width_px,
            height_px,
            encoding,
            data[index * CHUNK_DATA_MAX : (index + 1) * CHUNK_DATA_MAX],
        )
        for index in range(count)
    ]


@dataclass
class _Partial:
    first: CameraChunk
    started_s: float
    timestamp_us: int
    pieces: dict[int, bytes] = field(default_factory=dict)

    def matches(self, chunk: CameraChunk) -> bool:
        first = self.first
        return (chunk.chunk_count, chunk.width_px, chunk.height_px, chunk.encoding) == (
            first.chunk_count,
            first.width_px,
            first.height_px,
            first.encoding,
        )


@dataclass
class AssemblerStats:
    """Counters of a StillAssembler (stills or chunks as named)."""

    completed: int = 0
    duplicate_chunks: int = 0  # chunks already held, or of a still completed within the timeout
    timed_out: int = 0  # partial stills dropped after STILL_TIMEOUT_S
    evicted: int = 0  # partial stills dropped to make room for a newer one
    inconsistent: int = 0  # partial stills dropped: chunks disagree, or wrong GRAY8 size


class StillAssembler:
    """Reassembles stills from chunks arriving in any order, with loss and duplicates.

    A partial still is dropped ``timeout_s`` after its first chunk arrived; at
    most ``max_pending`` partial stills are kept (the oldest is evicted).
    """

    def __init__(self, timeout_s: float = STILL_TIMEOUT_S, max_pending: int = MAX_PENDING_STILLS):
        self.timeout_s = timeout_s
        self.max_pending = max_pending
        self.stats = AssemblerStats()
        self._partials: OrderedDict[int, _Partial] = OrderedDict()
        self._completed_s: dict[int, float] = {}  # image id -> when completed

    def add(self, chunk: CameraChunk, timestamp_us: int, now_s: float) -> Still | None:
        """Take one chunk (with its header timestamp); return the still it completes, if any."""
        self.expire(now_s)
        image_id = chunk.image_id
        if image_id in self._completed_s:
            self.stats.duplicate_chunks += 1
            return None
        partial = self._partials.get(image_id)
        if partial is not None and not partial.matches(chunk):
            del self._partials[image_id]
            self.stats.inconsistent += 1
            partial = None
        if partial is None:
            if len(self._partials) >= self.max_pending:
                self._partials.popitem(last=False)
                self.stats.evicted += 1
            partial = self._partials[image_id] = _Partial(chunk, now_s, timestamp_us)
        if chunk.chunk_index in partial.pieces:
            self.stats.duplicate_chunks += 1
            return None
        partial.pieces[chunk.chunk_index] = chunk.data
        if len(partial.pieces) < chunk.chunk_count:
            return None
        del self._partials[image_id]
        data = b''.join(partial.pieces[i] for i in range(chunk.chunk_count))
        if chunk.encoding is ImageEncoding.GRAY8 and len(data) != chunk.width_px * chunk.height_px:
            self.stats.inconsistent += 1
            return None
        self._completed_s[image_id] = now_s
        self.stats.completed += 1
        return Still(
            image_id, chunk.width_px, chunk.height_px, chunk.encoding, data, partial.timestamp_us
        )

    def expire(self, now_s: float):
        """Drop partial stills older than the timeout, and forget completed ones as old.

        Called by ``add``; call it periodically too.
        """
        for image_id, partial in list(self._partials.items()):
            if now_s - partial.started_s > self.timeout_s:
                del self._partials[image_id]
                self.stats.timed_out += 1
        for image_id, completed_s in list(self._completed_s.items()):
            if now_s - completed_s > self.timeout_s:
                del self._completed_s[image_id]

    @property
    def pending(self) -> int:
        """Partial stills held."""
        return len(self._partials)
