"""BagWriter: definitions, hash checks, flushes, refusals (no ROS)."""

import pytest
from rosbags.rosbag2 import Reader

from mmir_bag.bag_writer import BagWriter, RecordError
from mmir_bag.repair import read_complete_records
from mmir_msgtypes.definitions import make_typestore

STRING_CDR = b'\x00\x01\x00\x00\x02\x00\x00\x00a\x00'  # std_msgs/String 'a'


def test_publisher_hash_mismatch_is_reported(tmp_path):
    bag = BagWriter(tmp_path / 'bag', make_typestore())
    right = bag.typestore.hash_rihs01('std_msgs/msg/String')
    assert bag.add_topic('/a', 'std_msgs/msg/String', [], type_hash=right) is None
    warning = bag.add_topic('/b', 'std_msgs/msg/String', [], type_hash='RIHS01_' + '0' * 64)
    assert warning.startswith('/b: publisher type hash RIHS01_000')
    bag.close()


def test_flush_puts_every_message_in_the_file(tmp_path):
    bag = BagWriter(tmp_path / 'bag', make_typestore(), {'robot': 'mmir_v2'})
    bag.add_topic('/a', 'std_msgs/msg/String', [])
    for k in range(5):
        bag.received('/a')
        bag.write('/a', 1000 + k, STRING_CDR)
    bag.flush()
    _, channels, messages, stopped = read_complete_records(bag.mcap_path)
    assert [m.log_time for m in messages] == [1000, 1001, 1002, 1003, 1004]
    assert channels[1].topic == '/a'
    assert stopped is not None  # no summary yet: the file ends after the flushed chunk
    assert (bag.counts['/a'].received, bag.counts['/a'].written) == (5, 5)
    assert 'mmir_v2' in (tmp_path / 'bag' / 'recording.yaml').read_text()
    bag.close()
    assert not (tmp_path / 'bag' / 'recording.yaml').exists()
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()
    assert read_complete_records(bag.mcap_path)[3] is None
    with Reader(tmp_path / 'bag') as reader:  # the metadata still reads, now saying jazzy
        assert reader.ros_distro == 'jazzy'
        assert reader.message_count == 5


def test_existing_bag_is_not_overwritten(tmp_path):
    (tmp_path / 'bag').mkdir()
    with pytest.raises(RecordError, match='exists already'):
        BagWriter(tmp_path / 'bag', make_typestore())


def test_a_read_only_file_system_is_named_as_such(tmp_path, monkeypatch):
    """statvfs of a read-only mount reports little free space: the problem is the mount."""
    import os

    real_statvfs = os.statvfs

    def read_only(path):
        stats = real_statvfs(path)
        return os.statvfs_result(
            (
                stats.f_bsize,
                stats.f_frsize,
                256,
                0,
                0,
                stats.f_files,
                0,
                0,
                stats.f_flag | os.ST_RDONLY,
                stats.f_namemax,
            )
        )

    monkeypatch.setattr(os, 'statvfs', read_only)
    with pytest.raises(RecordError) as error:
        BagWriter(tmp_path / 'bag', make_typestore())
    assert str(error.value) == (f'{tmp_path}: read-only file system, cannot create the bag in it')
    assert not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('value', ['-1', 'nan', 'inf'])
def test_stats_period_must_be_a_time(value, capsys):
    from mmir_bag.record import parse_args

    with pytest.raises(SystemExit) as done:
        parse_args(['--stats-period', value])
    err = capsys.readouterr().err.strip()
    assert done.value.code == 2
    assert err == (
        'record: error: argument --stats-period: must be a finite number of seconds '
        f'>= 0, got {value}'
    )
    assert parse_args(['--stats-period', '2.5']).stats_period == 2.5
