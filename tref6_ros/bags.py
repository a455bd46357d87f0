"""Reading and writing rosbag2 MCAP bags with rosbags and the ROS 2 Jazzy typestore (no rclpy).

Bags are rosbag2 directories (``metadata.yaml`` + ``.mcap``) readable by ``ros2 bag``, Foxglove
and the ``mcap`` tools. Messages come back both as raw CDR bytes (for replay into a live graph)
and decoded into rosbags objects (same field names as rclpy messages, so ``msg_adapters``
serves both). Problems with a bag raise :class:`BagError` (a ValueError) or one of its
subclasses, each naming the bag and the problem. A chunk that fails its CRC check
(:mod:`tref6_ros.bag_chunks`) is left out when the bag is read and named in
:attr:`BagReader.damaged_chunks`; :class:`BagWriter` writes each chunk's CRC.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import (
    Connection,
    MessageDefinitionFormat,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader as _Rosbag2Reader
from rosbags.rosbag2 import ReaderError, StoragePlugin, Writer, WriterError
from rosbags.serde import SerdeError
from rosbags.typesys import (
    Stores,
    TypesysError,
    get_types_from_idl,
    get_types_from_msg,
    get_typestore,
)

from tref6_ros.bag_chunks import DamagedChunk, damaged_chunks, write_chunk_crcs

_IDL_SEPARATOR = "=" * 80 + "\n"


class BagError(ValueError):
    """A bag cannot be used: base class of every error of this module."""


class BagNotFoundError(BagError, FileNotFoundError):
    """The bag path does not exist."""


class BagCorruptError(BagError):
    """The bag exists but cannot be read (truncated, not a rosbag2 bag, bad metadata)."""


class MissingTopicError(BagError):
    """The bag lacks a topic the caller needs."""


class UnknownMessageTypeError(BagError):
    """A message type is neither in the Jazzy typestore nor defined inside the bag."""


@functools.cache
def jazzy_typestore() -> Any:
    """Return the (shared, cached) ROS 2 Jazzy typestore of rosbags."""
    return get_typestore(Stores.ROS2_JAZZY)


def decode_cdr(data: bytes | memoryview, msgtype: str, typestore: Any | None = None) -> Any:
    """Decode CDR bytes (as recorded, or as rclpy serialises them) into a rosbags object.

    rclpy's ``serialize_message`` (rmw_fastrtps) can return a buffer longer than the message:
    alignment padding after a trailing empty sequence (a JointState without efforts) or the
    unused tail of its size estimate (a JointTrajectory). rosbags refuses more than 3 trailing
    bytes; here the message is decoded from the front and the unused tail is ignored.

    Raises
    ------
    UnknownMessageTypeError
        If ``msgtype`` is not in the typestore.
    BagCorruptError
        If the bytes are not a ``msgtype`` message.
    """
    store = jazzy_typestore() if typestore is None else typestore
    if msgtype not in store.types:
        raise UnknownMessageTypeError(f"message type {msgtype!r} is not in the typestore")
    try:
        return store.deserialize_cdr(data, msgtype)
    except SerdeError as exc:
        if "size mismatch" not in str(exc):
            raise BagCorruptError(f"cannot decode a {msgtype}: {exc}") from None
    msgdef = store.get_msgdef(msgtype)
    func = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    try:
        message, _ = func(memoryview(data)[4:], 0, msgdef.cls, store)
    except (struct.error, UnicodeDecodeError, ValueError, IndexError) as exc:
        raise BagCorruptError(f"cannot decode a {msgtype}: {exc}") from None
    return message


# --------------------------------------------------------------------------------- QoS profiles
_DEFAULT_TIME = QosTime(0, 0)  # zero = the RMW default (no deadline, infinite lifespan/lease)


def _qos(reliability: QosReliability, durability: QosDurability, depth: int) -> Qos:
    return Qos(
        QosHistory.KEEP_LAST,
        depth,
        reliability,
        durability,
        _DEFAULT_TIME,
        _DEFAULT_TIME,
        QosLiveliness.AUTOMATIC,
        _DEFAULT_TIME,
        False,
    )


QOS_PROFILES: dict[str, Qos] = {
    "default": _qos(QosReliability.RELIABLE, QosDurability.VOLATILE, 10),
    "latched": _qos(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, 1),
    "sensor": _qos(QosReliability.BEST_EFFORT, QosDurability.VOLATILE, 5),
}
"""Offered-QoS records for :meth:`BagWriter.add_topic`: reliable, latched, sensor."""


def is_latched(qos_profiles: Iterable[Qos]) -> bool:
    """True if any recorded offered QoS is transient-local (late joiners should get the data)."""
    return any(q.durability == QosDurability.TRANSIENT_LOCAL for q in qos_profiles)


# ---------------------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class BagMessage:
    """One recorded message: topic, type, receive timestamp (ns), raw CDR, decoded object."""

    topic: str
    msgtype: str
    timestamp: int
    data: bytes
    msg: Any = None


@dataclass(frozen=True)
class TopicSummary:
    """A topic of a bag: its type, message count and the QoS profiles it was offered with."""

    msgtype: str
    count: int
    qos: tuple[Qos, ...]


class BagReader:
    """Read a rosbag2 bag (directory, or a bare ``.mcap`` file); use as a context manager.

    Parameters
    ----------
    path
        Bag directory (with ``metadata.yaml``) or ``.mcap`` file.

    Raises
    ------
    BagNotFoundError
        The path does not exist.
    BagCorruptError
        The path is not a readable rosbag2 bag (truncated, bad metadata, unknown storage).

    Attributes
    ----------
    damaged_chunks : list of DamagedChunk
        The MCAP chunks that fail their CRC check or cannot be decoded; their messages are
        skipped by :meth:`messages` (the topics' counts still include them).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagNotFoundError(f"bag {str(self.path)!r} does not exist")
        if self.path.is_dir() and not (self.path / "metadata.yaml").is_file():
            raise BagCorruptError(
                f"bag {str(self.path)!r} has no metadata.yaml (not a rosbag2 bag, or its "
                "recording was interrupted before the bag was closed)"
            )
        try:
            self._reader = _Rosbag2Reader(self.path)
            self._reader.open()
        except (ReaderError, KeyError, ValueError, OSError, EOFError) as exc:
            raise BagCorruptError(f"bag {str(self.path)!r} cannot be read: {exc}") from None
        self._decoders: dict[int, Any] = {}
        self.damaged_chunks: list[DamagedChunk] = self._leave_out_damaged_chunks()

    def _leave_out_damaged_chunks(self) -> list[DamagedChunk]:
        """Check every chunk of the bag's MCAP files; drop the damaged ones from the reading."""
        out: list[DamagedChunk] = []
        # rosbags' reader of a directory holds one storage reader per file (a bare file: one).
        holder = getattr(self._reader, "storage", self._reader)
        storages = [holder] if hasattr(holder, "chunks") else getattr(holder, "storages", ())
        for storage in storages:
            chunks, path = getattr(storage, "chunks", None), getattr(storage, "path", None)
            if not chunks or path is None or Path(path).suffix != ".mcap":
                continue
            try:
                damaged = damaged_chunks(path)
            except Exception as exc:  # noqa: BLE001 - an unreadable summary: rosbags read it
                raise BagCorruptError(f"bag {str(self.path)!r}: the chunks of {Path(path).name} "
                                      f"cannot be checked: {exc}") from None
            offsets = {d.offset for d in damaged}
            chunks[:] = [c for c in chunks if c.chunk_start_offset not in offsets]
            out += damaged
        return out

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the bag (idempotent)."""
        if self._reader.is_open:
            self._reader.close()

    @property
    def topics(self) -> dict[str, TopicSummary]:
        """Topics of the bag: name -> :class:`TopicSummary`."""
        out: dict[str, TopicSummary] = {}
        for conn in self._reader.connections:
            qos = tuple(getattr(conn.ext, "offered_qos_profiles", ()) or ())
            prev = out.get(conn.topic)
            count = conn.msgcount + (prev.count if prev else 0)
            out[conn.topic] = TopicSummary(conn.msgtype, count, qos + (prev.qos if prev else ()))
        return out

    @property
    def start_ns(self) -> int:
        """Timestamp (ns) of the earliest message."""
        return int(self._reader.start_time)

    @property
    def end_ns(self) -> int:
        """Timestamp (ns) just after the latest message."""
        return int(self._reader.end_time)

    @property
    def duration(self) -> float:
        """Span of the recording in seconds."""
        return self._reader.duration * 1e-9

    @property
    def message_count(self) -> int:
        """Total number of messages."""
        return int(self._reader.message_count)

    def require(self, topics: Iterable[str], msgtypes: dict[str, str] | None = None) -> None:
        """Check that the bag holds ``topics`` (and, if given, with the types of ``msgtypes``).

        Raises
        ------
        MissingTopicError
            Naming the missing topics and the topics the bag does have.
        """
        have = self.topics
        missing = [t for t in topics if t not in have]
        if missing:
            raise MissingTopicError(
                f"bag {str(self.path)!r} lacks topic(s) {missing}; it has {sorted(have)}"
            )
        for topic, msgtype in (msgtypes or {}).items():
            if topic in have and have[topic].msgtype != msgtype:
                raise MissingTopicError(
                    f"bag {str(self.path)!r}: topic {topic} holds {have[topic].msgtype}, "
                    f"expected {msgtype}"
                )

    def messages(
        self,
        topics: Iterable[str] | None = None,
        *,
        start_ns: int | None = None,
        stop_ns: int | None = None,
        decode: bool = True,
    ) -> Iterator[BagMessage]:
        """Iterate the bag's messages in timestamp order.

        Parameters
        ----------
        topics
            Topics to read (all if None); each must be in the bag.
        start_ns, stop_ns
            Only messages with ``start_ns <= timestamp < stop_ns``.
        decode
            Decode each message into a rosbags object (``BagMessage.msg``); raw bytes always.

        Raises
        ------
        MissingTopicError, UnknownMessageTypeError, BagCorruptError
        """
        conns = self._reader.connections
        if topics is not None:
            wanted = list(topics)
            self.require(wanted)
            conns = [c for c in conns if c.topic in wanted]
        if decode:
            for conn in conns:
                self._decoder(conn)
        try:
            for conn, timestamp, data in self._reader.messages(conns, start=start_ns, stop=stop_ns):
                raw = bytes(data)
                msg = self._decode(conn, raw) if decode else None
                yield BagMessage(conn.topic, conn.msgtype, int(timestamp), raw, msg)
        except (ReaderError, EOFError, KeyError, OSError) as exc:
            raise BagCorruptError(f"bag {str(self.path)!r} is damaged: {exc}") from None

    def read_topic(self, topic: str) -> list[BagMessage]:
        """Return every message of ``topic``, decoded (MissingTopicError if absent)."""
        return list(self.messages([topic]))

    def _decode(self, conn: Connection, raw: bytes) -> Any:
        try:
            return decode_cdr(raw, conn.msgtype, self._decoder(conn))
        except (ValueError, IndexError, KeyError, AssertionError, struct.error) as exc:
            raise BagCorruptError(
                f"bag {str(self.path)!r}: a {conn.msgtype} message on {conn.topic} cannot be "
                f"decoded ({type(exc).__name__}: {exc})"
            ) from None

    def _decoder(self, conn: Connection) -> Any:
        """The typestore that decodes ``conn``: Jazzy's, or one built from the bag's definition."""
        if conn.id in self._decoders:
            return self._decoders[conn.id]
        jazzy = jazzy_typestore()
        store = None
        if conn.msgtype in jazzy.types:
            if not conn.digest or conn.digest == jazzy.hash_rihs01(conn.msgtype):
                store = jazzy
        if store is None:
            store = self._store_from_definition(conn)
        self._decoders[conn.id] = store
        return store

    def _store_from_definition(self, conn: Connection) -> Any:
        definition = conn.msgdef
        unknown = UnknownMessageTypeError(
            f"bag {str(self.path)!r}: topic {conn.topic} has message type {conn.msgtype!r}, which "
            "is not a ROS 2 Jazzy type and has no usable definition in the bag"
        )
        if (
            definition is None
            or definition.format == MessageDefinitionFormat.NONE
            or not definition.data.strip()
        ):
            raise unknown
        try:
            if definition.format == MessageDefinitionFormat.MSG:
                typs = get_types_from_msg(definition.data, conn.msgtype)
            elif definition.data.startswith(_IDL_SEPARATOR + "IDL: "):
                typs = {}
                for block in definition.data.split(_IDL_SEPARATOR)[1:]:
                    typs.update(get_types_from_idl(block.split("\n", 1)[1]))
            else:
                typs = get_types_from_idl(definition.data)
            store = get_typestore(Stores.EMPTY)
            store.register(typs)
        except (TypesysError, ValueError, IndexError) as exc:
            raise UnknownMessageTypeError(f"{unknown} ({exc})") from None
        if conn.msgtype not in store.types:
            raise unknown
        return store


def read_topic(path: str | Path, topic: str) -> list[BagMessage]:
    """Return every (decoded) message of ``topic`` in the bag at ``path``."""
    with BagReader(path) as reader:
        return reader.read_topic(topic)


# ---------------------------------------------------------------------------------------- writing
class BagWriter:
    """Write a rosbag2 MCAP bag (version 9) with the Jazzy typestore; use as a context manager.

    The bag is closed (metadata written) on exit even when the block raised, so what was
    written so far is kept.

    Parameters
    ----------
    path
        Bag directory to create; it must not exist.

    Raises
    ------
    BagError
        If the path already exists.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"bag {str(self.path)!r} already exists; not overwriting")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            self._writer.open()
        except WriterError as exc:
            raise BagError(f"cannot create bag {str(self.path)!r}: {exc}") from None
        self._connections: dict[str, Connection] = {}
        self._open = True

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def topics(self) -> dict[str, str]:
        """Topics added so far: name -> message type."""
        return {t: c.msgtype for t, c in self._connections.items()}

    def add_topic(
        self, topic: str, msgtype: str, qos: str | Qos | Iterable[Qos] = "default"
    ) -> None:
        """Declare ``topic`` with a Jazzy ``msgtype`` and its offered QoS record.

        Parameters
        ----------
        qos
            ``"default"``, ``"latched"``, ``"sensor"`` (see :data:`QOS_PROFILES`) or Qos objects.

        Raises
        ------
        UnknownMessageTypeError
            If ``msgtype`` is not a Jazzy type.
        BagError
            If the topic was already added with another type.
        """
        if topic in self._connections:
            if self._connections[topic].msgtype != msgtype:
                raise BagError(f"topic {topic} already holds {self._connections[topic].msgtype}")
            return
        store = jazzy_typestore()
        if msgtype not in store.types:
            raise UnknownMessageTypeError(f"message type {msgtype!r} is not a ROS 2 Jazzy type")
        if isinstance(qos, str):
            if qos not in QOS_PROFILES:
                raise BagError(f"unknown QoS profile {qos!r}; use one of {sorted(QOS_PROFILES)}")
            profiles = [QOS_PROFILES[qos]]
        elif isinstance(qos, Qos):
            profiles = [qos]
        else:
            profiles = list(qos)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=store, offered_qos_profiles=profiles
        )

    def write(self, topic: str, timestamp_ns: int, msg: Any) -> None:
        """Serialise a rosbags message (``msg.__msgtype__``) and write it; adds the topic if new."""
        msgtype = getattr(msg, "__msgtype__", None)
        if not isinstance(msgtype, str):
            raise BagError(
                f"{type(msg).__name__} is not a rosbags message; build it with "
                "msg_adapters.types.rosbags_factory() or write serialised bytes with write_raw()"
            )
        self.add_topic(topic, msgtype)
        try:
            data = jazzy_typestore().serialize_cdr(msg, msgtype)
        except (ValueError, TypeError, AttributeError, KeyError) as exc:
            raise BagError(f"cannot serialise a {msgtype} for {topic}: {exc}") from None
        self.write_raw(topic, timestamp_ns, data)

    def write_raw(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Write already-serialised CDR bytes to a topic added with :meth:`add_topic`."""
        if not self._open:
            raise BagError(f"bag {str(self.path)!r} is closed")
        if topic not in self._connections:
            raise BagError(f"topic {topic} was not added to bag {str(self.path)!r}")
        if timestamp_ns < 0:
            raise BagError(f"timestamp must be non-negative, got {timestamp_ns}")
        self._writer.write(self._connections[topic], int(timestamp_ns), data)

    def close(self) -> None:
        """Finish the bag (writes the MCAP summary and metadata.yaml); idempotent."""
        if self._open:
            self._open = False
            self._writer.close()
            for mcap_file in sorted(self.path.glob("*.mcap")):
                write_chunk_crcs(mcap_file)
