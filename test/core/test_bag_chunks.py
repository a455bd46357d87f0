"""MCAP chunk CRCs: BagWriter writes them; a damaged chunk is named and its messages skipped."""

import shutil

import pytest

from tref6_ros.bag_chunks import damaged_chunks, write_chunk_crcs
from tref6_ros.bags import BagReader, BagWriter, jazzy_typestore

T0 = 1_700_000_000_000_000_000
N = 18
SIZE = 200_000  # bytes a message: rosbags closes a chunk after 1 MiB, so a few chunks


def write_bag(path):
    string = jazzy_typestore().types["std_msgs/msg/String"]
    with BagWriter(path) as bag:
        for i in range(N):
            bag.write("/big", T0 + i * 10_000_000, string(data=chr(65 + i) * SIZE))
    return path / f"{path.name}.mcap"


def chunk_offsets(mcap_file):
    from mcap.reader import make_reader

    with open(mcap_file, "rb") as f:
        summary = make_reader(f).get_summary()
    return sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)


def garble(mcap_file, chunk, nbytes=4096):
    offset, length = chunk_offsets(mcap_file)[chunk]
    with open(mcap_file, "r+b") as f:
        f.seek(offset + length // 2)
        f.write(bytes(range(256)) * (nbytes // 256))


def test_bag_writer_writes_chunk_crcs(tmp_path):
    mcap_file = write_bag(tmp_path / "bag")
    assert len(chunk_offsets(mcap_file)) >= 3
    assert damaged_chunks(mcap_file) == []
    assert write_chunk_crcs(mcap_file) == 0  # every chunk already has its CRC
    from mcap.reader import make_reader

    with open(mcap_file, "rb") as f:  # the mcap reader checks and accepts them
        assert sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages()) == N


def test_a_garbled_chunk_is_named_and_its_messages_skipped(tmp_path):
    mcap_file = write_bag(tmp_path / "bag")
    garble(mcap_file, 1)
    (damaged,) = damaged_chunks(mcap_file)
    assert damaged.index == 1 and damaged.offset == chunk_offsets(mcap_file)[1][0]
    assert "CRC mismatch" in damaged.reason
    assert damaged.describe().startswith("chunk 1 of bag.mcap (byte ")
    with BagReader(tmp_path / "bag") as reader:
        assert reader.damaged_chunks == [damaged]
        played = list(reader.messages())
    skipped = [i for i in range(N) if not damaged.start_ns <= T0 + i * 10_000_000
               <= damaged.end_ns]
    assert 0 < len(played) < N
    assert [m.timestamp for m in played] == [T0 + i * 10_000_000 for i in skipped]
    for m in played:  # what is played is intact
        i = (m.timestamp - T0) // 10_000_000
        assert m.msg.data == chr(65 + i) * SIZE


def test_chunks_without_crc_pass_unchecked_until_given_one(tmp_path):
    mcap_file = write_bag(tmp_path / "bag")
    with open(mcap_file, "r+b") as f:  # as rosbags writes them: CRC 0, "not computed"
        for offset, _ in chunk_offsets(mcap_file):
            f.seek(offset + 33)
            f.write(b"\0\0\0\0")
    assert damaged_chunks(mcap_file) == []
    assert write_chunk_crcs(mcap_file) == len(chunk_offsets(mcap_file))
    copy = tmp_path / "copy.mcap"
    shutil.copy(mcap_file, copy)
    garble(copy, 0)
    assert [d.index for d in damaged_chunks(copy)] == [0]


@pytest.mark.parametrize("where", ["header", "records"])
def test_damage_that_stops_decoding_is_reported_too(tmp_path, where):
    mcap_file = write_bag(tmp_path / "bag")
    offset, length = chunk_offsets(mcap_file)[2]
    with open(mcap_file, "r+b") as f:
        # the records' length field, or the records themselves
        f.seek(offset + 1 + 8 + 8 + 8 + 8 + 4 + 4 if where == "header" else offset + length // 3)
        f.write(b"\xff" * 8)
    (damaged,) = damaged_chunks(mcap_file)
    assert damaged.index == 2
