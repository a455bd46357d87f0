"""The chunks of an MCAP file: CRC checks, and CRCs for files written without them.

MCAP stores each chunk's CRC-32 of its uncompressed records. :func:`damaged_chunks` checks
every chunk of a file against it with the ``mcap`` reader (what ``mcap doctor`` checks): a
chunk whose bytes changed after writing (4 KiB of garbage from a bad disk or copy) is named,
so a reader can skip its messages instead of playing garbage or stopping half-way. rosbags
writes a CRC of 0 ("not computed"), which no reader can check: :func:`write_chunk_crcs` fills
them in once the file is closed (tref6_ros.bags.BagWriter does). A chunk with CRC 0 passes
unchecked.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

__all__ = ["DamagedChunk", "damaged_chunks", "write_chunk_crcs"]

_CRC_AT = 1 + 8 + 8 + 8 + 8
"""Byte offset of a Chunk record's uncompressed CRC: opcode, record length, message start
and end time, uncompressed size."""


@dataclass(frozen=True)
class DamagedChunk:
    """A chunk of ``file`` (index ``index``, at byte ``offset``) that fails its check."""

    file: str
    index: int
    offset: int
    start_ns: int
    end_ns: int
    reason: str

    def describe(self) -> str:
        """One line naming the chunk, its place and why it is refused."""
        return (f"chunk {self.index} of {Path(self.file).name} (byte {self.offset}, log time "
                f"{self.start_ns * 1e-9:.3f} to {self.end_ns * 1e-9:.3f} s): {self.reason}")


def _chunks(stream: object) -> list:
    from mcap.reader import make_reader

    summary = make_reader(stream).get_summary()
    return [] if summary is None else sorted(summary.chunk_indexes,
                                             key=lambda c: c.chunk_start_offset)


def _records(stream: object, chunk_index: object, validate: bool) -> tuple[object, bytes]:
    """(Chunk record, its uncompressed records) of ``chunk_index``; raises on a bad chunk."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk
    from mcap.stream_reader import get_chunk_data_stream

    stream.seek(chunk_index.chunk_start_offset + 1 + 8)
    chunk = Chunk.read(ReadDataStream(stream))
    data, length = get_chunk_data_stream(chunk, validate_crc=validate)
    return chunk, data.read(length)


def damaged_chunks(path: str | Path) -> list[DamagedChunk]:
    """The chunks of the MCAP file ``path`` whose records fail their CRC or cannot be read.

    An unindexed file (no summary) gives an empty list: its chunks cannot be told apart.
    """
    from mcap.stream_reader import CRCValidationError

    out = []
    with open(path, "rb") as stream:
        for i, index in enumerate(_chunks(stream)):
            try:
                _records(stream, index, validate=True)
                continue
            except CRCValidationError as exc:
                reason = (f"CRC mismatch (stored {exc.expected:#010x}, computed "
                          f"{exc.actual:#010x}): its records changed after writing")
            except Exception as exc:  # noqa: BLE001 - any damage that stops decoding the chunk
                reason = f"unreadable ({type(exc).__name__}: {exc})"
            out.append(DamagedChunk(str(path), i, int(index.chunk_start_offset),
                                    int(index.message_start_time), int(index.message_end_time),
                                    reason))
    return out


def write_chunk_crcs(path: str | Path) -> int:
    """Fill in the CRC of every chunk of the closed MCAP file ``path`` that has none (0).

    Returns the number of chunks given a CRC.
    """
    patched = 0
    with open(path, "r+b") as stream:
        for index in _chunks(stream):
            chunk, records = _records(stream, index, validate=False)
            if chunk.uncompressed_crc:
                continue
            stream.seek(index.chunk_start_offset + _CRC_AT)
            stream.write(struct.pack("<I", zlib.crc32(records)))
            patched += 1
    return patched
