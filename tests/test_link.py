"""The serial-link model: frames, checksum, wire times, and the delays each mode applies."""
import math
import struct

import numpy as np
import pytest

from cosim.loop.link import (COMMAND_FRAME, STATE_FRAME, FrameError, LinkSettings, LinkTooSlow, SerialLink,
                        decode_frame, encode_frame, fletcher16)


def test_fletcher16_reference_values():
    # The classic check values of Fletcher-16.
    assert fletcher16(b"abcde") == 0xC8F0
    assert fletcher16(b"abcdef") == 0x2057
    assert fletcher16(b"abcdefgh") == 0x0627


def floats_whose_bytes_need_escaping():
    """float32 values whose little-endian bytes contain the flag and the escape byte."""
    raw = [bytes([0x7E, 0x7D, 0x7E, 0x40]), bytes([0x7D, 0x7D, 0x00, 0x3F]), bytes([0x00, 0x7E, 0x20, 0x41])]
    return [struct.unpack("<f", r)[0] for r in raw]


def test_round_trip_with_payloads_that_need_escaping():
    values = np.array(floats_whose_bytes_need_escaping() + [1.5, -2.25, 1e-3] + [0.0] * 12)
    frame = encode_frame(STATE_FRAME, values)
    assert frame[0] == 0x7E and frame[-1] == 0x7E and 0x7E not in frame[1:-1]
    assert len(frame) > 77                      # the escapes made it longer
    decoded = decode_frame(frame, STATE_FRAME, 18)
    assert np.array_equal(decoded, values.astype(np.float32).astype(float))


def test_values_arrive_rounded_to_float32():
    x = np.array([0.1, 1 / 3, np.pi] + [0.0] * 15)
    got = decode_frame(encode_frame(STATE_FRAME, x), STATE_FRAME, 18)
    assert not np.array_equal(got, x)
    assert np.array_equal(got, x.astype(np.float32).astype(float))


@pytest.mark.parametrize("position", [1, 5, 40, 74, 75])
def test_a_corrupted_byte_is_rejected(position):
    frame = bytearray(encode_frame(STATE_FRAME, np.linspace(-1, 1, 18)))
    frame[position] ^= 0x04
    with pytest.raises(FrameError):
        decode_frame(bytes(frame), STATE_FRAME, 18)


def test_wrong_type_and_length_rejected():
    frame = encode_frame(COMMAND_FRAME, np.ones(7))
    with pytest.raises(FrameError, match="type"):
        decode_frame(frame, STATE_FRAME, 7)
    with pytest.raises(FrameError, match="length"):
        decode_frame(frame, COMMAND_FRAME, 18)


def test_wire_times_at_115200_baud():
    s = LinkSettings()
    assert s.byte_time() == pytest.approx(10 / 115200)          # 86.8 us, 8N1
    link = SerialLink(s)
    up, down = link.nominal_frame_bytes()
    assert (up, down) == (77, 33)
    assert s.wire_time(up) == pytest.approx(77 * 10 / 115200)   # 6.684 ms
    assert s.wire_time(down) == pytest.approx(33 * 10 / 115200)  # 2.865 ms
    assert link.nominal_delay() == pytest.approx(0.006684 + 0.001 + 0.002865, abs=1e-6)


def test_receiver_keeps_the_last_good_value_and_counts_rejections():
    # 616 bits a state frame: about 29 % of the frames arrive intact at this rate
    link = SerialLink(LinkSettings(bit_error_rate=0.002, seed=3))
    first = np.arange(18.0)
    sent, arrived = set(), set()
    for k in range(51):
        got, _ = link.uplink.send(first + k)
        sent.add(tuple((first + k).astype(np.float32)))
        arrived.add(tuple(got))
    stats = link.uplink.stats
    assert 10 < stats.rejected < 45 and stats.frames == 51
    # whatever arrived is a value that was sent (never a corrupted one), or the initial zeros
    assert arrived - sent <= {(0.0,) * 18} and len(arrived & sent) == 51 - stats.rejected


def test_dropped_frames_are_counted():
    link = SerialLink(LinkSettings(drop_rate=0.5, seed=1))
    for k in range(100):
        link.downlink.send(np.full(7, float(k)))
    assert 30 < link.downlink.stats.dropped < 70
    assert link.downlink.stats.rejected == link.downlink.stats.dropped


def test_free_running_refuses_a_link_too_slow_for_the_period():
    link = SerialLink(LinkSettings(mode="free-running"))
    with pytest.raises(LinkTooSlow, match=r"6\.68 ms on the wire.*Ts = 4 ms.*needs at least 192500 baud"):
        link.check_period(0.004)
    link.check_period(0.012)                     # one frame per 12 ms fits
    SerialLink(LinkSettings(mode="lock-step")).check_period(0.004)   # lock-step: wire time costs no sim time


def test_the_statistics_equal_a_recount_from_the_bytes_as_they_arrived():
    """What run.json reports per direction (frames, bytes, longest frame, rejected, dropped, the
    reasons, first good frame, longest gap), against a recount of our own: each frame the
    channel carried decoded again from the bytes as they reached the receiver (None: dropped)."""
    settings = LinkSettings(bit_error_rate=0.002, drop_rate=0.2, seed=5)
    link = SerialLink(settings)
    Ts = 0.004
    link.begin(Ts, np.zeros(18), np.zeros(7))
    channel = link.uplink
    tally, n_bytes, longest, good, gap, longest_gap = {}, 0, 0, [], 0, 0
    for k in range(300):
        frame = encode_frame(STATE_FRAME, np.linspace(-3.0, 3.0, 18) * k)   # escapes vary the length
        arrived = channel.carry(frame)
        n_bytes, longest = n_bytes + len(frame), max(longest, len(frame))
        try:
            if arrived is None:
                raise FrameError("dropped")
            decode_frame(arrived, STATE_FRAME, 18)
            good.append(k)
            gap = 0
        except FrameError as e:
            tally[str(e)] = tally.get(str(e), 0) + 1
            gap += 1
            longest_gap = max(longest_gap, gap)
    stats = channel.stats
    assert len(tally) >= 3, tally                 # dropped and at least two decoder reasons seen
    assert stats.reasons == tally
    assert stats.rejected == sum(tally.values()) == 300 - len(good) and stats.dropped == tally["dropped"]
    assert (stats.frames, stats.bytes) == (300, n_bytes) and len({n_bytes / 300, longest}) == 2
    assert stats.max_wire_time == settings.wire_time(longest)
    assert stats.first_good_time == good[0] * Ts and good[0] > 0
    assert stats.longest_without_good == longest_gap * Ts and longest_gap >= 2


def test_a_fault_free_frame_takes_the_one_call_transfer_and_its_wire_time_is_its_bytes():
    """Without faults each frame is one codec call (encode, check and decode at once), never the
    byte-by-byte path through carry(); send() gives the frame's wire time, its bytes at the
    byte time; integer values are sent as the floats they are."""
    link = SerialLink(LinkSettings())
    link.begin(0.004, np.zeros(18), np.zeros(7))
    channel = link.uplink

    def no_slow_path(frame):
        raise AssertionError("a fault-free frame went through carry()")
    channel.carry = no_slow_path
    values = np.arange(18)                                   # integers
    got, wire = channel.send(values)
    frame = encode_frame(STATE_FRAME, values.astype(float))
    assert np.array_equal(got, values) and wire == len(frame) * channel.byte_time
    assert encode_frame(STATE_FRAME, list(range(18))) == frame
    stats = channel.stats
    assert (stats.frames, stats.bytes, stats.rejected, stats.first_good_time) == (1, len(frame), 0, 0.0)


def test_a_fault_free_channel_decodes_a_ready_made_frame_as_the_board_sends_it():
    """The PIL board's frames come whole, through carry() on a link without faults too."""
    link = SerialLink(LinkSettings())
    values = np.linspace(-1.0, 1.0, 7)
    arrived = link.downlink.carry(encode_frame(COMMAND_FRAME, values))
    assert arrived == encode_frame(COMMAND_FRAME, values)
    assert np.array_equal(link.downlink.received, values.astype(np.float32)) and link.downlink.stats.rejected == 0


def test_bit_errors_flip_single_bits_anywhere_in_the_frame_at_the_set_rate_and_the_seed_repeats_them():
    """Compared byte for byte with the frame sent: the bits that differ are as many as the rate
    gives (binomial: within 5 standard deviations), every byte of the frame is hit, and the same
    seed gives the same corruption, another seed another."""
    def corrupted(seed):
        link = SerialLink(LinkSettings(bit_error_rate=1e-3, seed=seed))
        frame = encode_frame(STATE_FRAME, np.linspace(-3.0, 3.0, 18))
        hits, flipped = np.zeros(len(frame), int), 0
        for _ in range(2000):
            arrived = link.uplink.carry(frame)
            for i, (a, b) in enumerate(zip(frame, arrived)):
                hits[i] += bin(a ^ b).count("1")
        return frame, hits
    frame, hits = corrupted(7)
    n_bits = 2000 * 8 * len(frame)
    expected = n_bits * 1e-3
    assert abs(hits.sum() - expected) < 5 * math.sqrt(expected), (hits.sum(), expected)
    assert (hits > 0).all(), hits
    assert np.array_equal(corrupted(7)[1], hits) and not np.array_equal(corrupted(8)[1], hits)


def test_a_link_dead_from_the_start_says_so_and_a_wrong_mode_names_the_modes():
    link = SerialLink(LinkSettings(drop_rate=1.0))
    link.begin(0.004, np.zeros(18), np.zeros(7))
    for _ in range(200):
        link.uplink.send(np.zeros(18))
        link.downlink.send(np.zeros(7))
    assert link.lost(0.004).endswith("(since the start)")
    with pytest.raises(ValueError, match=r"^link mode 'x': expected one of lock-step, free-running$"):
        SerialLink(LinkSettings(mode="x"))


def test_free_running_at_the_baud_rate_it_asks_for_is_accepted():
    """The refusal names the least baud rate that carries a state frame per period (the same
    figure `uam-cosim stability` prints): at that rate the link is accepted, just below it not."""
    slow = SerialLink(LinkSettings(mode="free-running"))
    with pytest.raises(LinkTooSlow, match=r"needs at least 192500 baud, or Ts >= 6\.68 ms$"):
        slow.check_period(0.004)
    SerialLink(LinkSettings(mode="free-running", baud=192500)).check_period(0.004)
    with pytest.raises(LinkTooSlow):
        SerialLink(LinkSettings(mode="free-running", baud=192499)).check_period(0.004)
