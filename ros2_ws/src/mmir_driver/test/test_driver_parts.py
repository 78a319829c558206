"""Fault channel rules, key files, MCU clock mapping and driver parameter validation."""

import itertools
import random

import pytest

from mmir_driver.driver_settings import PARAMETERS, SettingsError, validate
from mmir_driver.faults import REORDER_HOLD_S, FaultChannel, FaultSettings
from mmir_driver.keys import PskError, key_id, load_psk
from mmir_driver.protocol import MsgType
from mmir_driver.timebase import WRAP_US, McuClock, RateDivider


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


def test_key_file(tmp_path):
    path = tmp_path / 'robot.psk'
    path.write_text('00' * 16 + '\n' + 'ff' * 16 + '\n')
    key = load_psk(str(path))
    assert key == bytes(16) + b'\xff' * 16
    assert key.hex() not in key_id(key)
    path.write_text('abcd')
    with pytest.raises(PskError, match='at least 16'):
        load_psk(str(path))
    path.write_text('not hex at all')
    with pytest.raises(PskError, match='hexadecimal'):
        load_psk(str(path))
    with pytest.raises(PskError, match='cannot read'):
        load_psk(str(tmp_path / 'missing'))


def test_mcu_clock_unwraps_and_removes_network_jitter():
    clock = McuClock()
    base_ns = 10**18
    stamps = []
    for k, jitter_ns in enumerate([0, 3_000_000, 1_000_000, 2_000_000]):
        mcu_us = (WRAP_US - 10_000 + 5_000 * k) % WRAP_US  # wraps after the second sample
        stamps.append(clock.stamp_ns(mcu_us, base_ns + 5_000_000 * k + jitter_ns))
    assert [b - a for a, b in itertools.pairwise(stamps)] == [5_000_000] * 3
    assert stamps[0] == base_ns  # the least delayed frame defines the offset


def test_rate_divider_halves_the_sample_rate():
    divider = RateDivider(64.0)
    assert sum(divider.due(k / 128.0) for k in range(256)) == 128


def defaults():
    return {spec.name: spec.default for spec in PARAMETERS}


def test_driver_parameters_defaults_valid_and_config_derived():
    values = validate(defaults())
    assert values['link_config'].camera_period_ms == 1000
    assert values['link_config'].telemetry_hz == 200


@pytest.mark.parametrize('name, value, message', [
    ('transport', 'can', 'transport'),
    ('robot_port', 0, 'robot_port'),
    ('telemetry_rate_hz', 400, 'telemetry_rate_hz'),
    ('failsafe_timeout_ms', 500, 'failsafe_timeout_ms'),
    ('camera_rate_hz', 50.0, 'camera_rate_hz'),
    ('mag_rate_hz', 300.0, 'mag_rate_hz'),
    ('command_timeout_s', float('nan'), 'command_timeout_s'),
    ('imu_frame_id', ' ', 'imu_frame_id'),
])
def test_bad_driver_parameters_name_themselves(name, value, message):
    values = defaults()
    values[name] = value
    with pytest.raises(SettingsError, match=message):
        validate(values)
