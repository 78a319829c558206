"""The MCU emulator's fault channel rules and its command line (no ROS)."""

import random

import pytest

from mmir_driver.protocol import MsgType
from mmir_sim.emulator.faults import REORDER_HOLD_S, FaultChannel, FaultSettings


def frame(seq, msg_type=MsgType.TELEMETRY):
    return bytes([0xA5, 1, msg_type, 0]) + seq.to_bytes(4, 'little') + bytes(20)


def test_reordered_frame_follows_the_next_intact_one():
    channel = FaultChannel(FaultSettings(reorder_pct=100.0), random.Random(0))
    channel.push(frame(1), 0.0)
    channel.push(frame(2), 0.001)
    assert [f for f, _ in channel.due(0.001)] == [frame(2), frame(1)]
    assert channel.counts.reordered == 1


def test_held_frame_goes_out_in_order_after_the_hold_time():
    channel = FaultChannel(FaultSettings(reorder_pct=100.0), random.Random(0))
    channel.push(frame(1), 0.0)
    assert channel.due(REORDER_HOLD_S / 2) == []
    assert [f for f, _ in channel.due(REORDER_HOLD_S * 1.5)] == [frame(1)]
    assert channel.counts.reordered == 0


def test_handshake_frames_pass_untouched_and_blackout_drops_the_rest():
    settings = FaultSettings(loss_pct=100.0, blackout_at_s=1.0, blackout_s=1.0)
    channel = FaultChannel(settings, random.Random(0))
    channel.push(frame(0, MsgType.HELLO_ACK), 0.0)
    channel.push(frame(1), 0.0)
    channel.push(frame(2), 1.5)
    assert [f for f, _ in channel.due(2.0)] == [frame(0, MsgType.HELLO_ACK)]
    assert (channel.counts.dropped, channel.counts.blackout_dropped) == (1, 1)


def test_corruption_changes_one_byte_after_the_header():
    channel = FaultChannel(FaultSettings(corrupt_pct=100.0), random.Random(5))
    original = frame(7)
    channel.push(original, 0.0)
    (damaged, _), = channel.due(0.0)
    diff = [i for i, (a, b) in enumerate(zip(original, damaged, strict=True)) if a != b]
    assert len(diff) == 1 and 14 <= diff[0] < len(original) - 2


def test_delay_keeps_order():
    channel = FaultChannel(FaultSettings(delay_ms=10.0), random.Random(0))
    channel.push(frame(1), 0.0)
    channel.push(frame(2), 0.005)
    assert channel.due(0.009) == []
    assert [f for f, _ in channel.due(0.015)] == [frame(1), frame(2)]


def test_bad_fault_settings_are_refused():
    with pytest.raises(ValueError, match='loss_pct'):
        FaultChannel(FaultSettings(loss_pct=120.0), random.Random(0))


