"""The link's frames byte for byte against an encoding written here from the format itself
(0x7E flags, 0x7D escape with the next byte XOR 0x20, type byte, float32 little-endian payload,
Fletcher-16 over type and payload, its 16-bit value high byte first). Round trips through the
codec cannot see a slip made the same way on both sides (a wrong XOR, byte order or modulus);
an independent encoding can."""
import struct

import numpy as np
import pytest

from cosim.loop.link import COMMAND_FRAME, STATE_FRAME, decode_frame, encode_frame


def fletcher16_by_hand(data):
    s1 = s2 = 0
    for byte in data:
        s1 = (s1 + byte) % 255
        s2 = (s2 + s1) % 255
    return s2, s1


def frame_by_hand(frame_type, values):
    body = bytes([frame_type]) + struct.pack(f"<{len(values)}f", *values)
    body += bytes(fletcher16_by_hand(body))
    stuffed = bytearray()
    for byte in body:
        stuffed += bytes([0x7D, byte ^ 0x20]) if byte in (0x7E, 0x7D) else bytes([byte])
    return bytes([0x7E]) + bytes(stuffed) + bytes([0x7E])


# float32 values whose little-endian bytes hold the flag and the escape byte
ESCAPED = [struct.unpack("<f", bytes(b))[0] for b in ([0x7E, 0x7D, 0x7E, 0x40], [0x7D, 0x00, 0x20, 0x3F])]


def test_command_frame_bytes_equal_the_hand_encoding():
    values = ESCAPED + [6.0, -0.0485, 0.0916, 1.5, -2.25]
    expected = frame_by_hand(COMMAND_FRAME, values)
    assert bytes([0x7D, 0x5E]) in expected and bytes([0x7D, 0x5D]) in expected   # both escapes occur
    assert encode_frame(COMMAND_FRAME, values) == expected


def test_state_frame_bytes_equal_the_hand_encoding():
    values = list(np.linspace(-3, 3, 18, dtype=np.float32))
    values[4:6] = ESCAPED
    assert encode_frame(STATE_FRAME, values) == frame_by_hand(STATE_FRAME, values)


def test_a_hand_encoded_frame_decodes_to_its_values():
    values = ESCAPED + [0.25, 3.0, -7.5, 1e-3, 42.0]
    decoded = decode_frame(frame_by_hand(COMMAND_FRAME, values), COMMAND_FRAME, 7)
    assert np.array_equal(decoded, np.array(values, dtype=np.float32).astype(float))


def test_an_escape_of_a_byte_that_needs_none_is_rejected():
    """0x7D may only precede an escaped flag or escape. A frame whose checksum is right but that
    escapes a plain byte (0x41 sent as 0x7D 0x61) is not a frame this format can produce, so the
    receiver rejects it rather than reading it."""
    import pytest
    from cosim.loop.link import FrameError
    values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    good = frame_by_hand(COMMAND_FRAME, values)
    position = good.index(0x40)          # a plain byte of the payload (1.0f ends in 0x3F 0x80; 2.0f is 0x40)
    bad = good[:position] + bytes([0x7D, 0x40 ^ 0x20]) + good[position + 1:]
    assert np.array_equal(decode_frame(good, COMMAND_FRAME, 7), values)
    with pytest.raises(FrameError, match="invalid escape sequence"):
        decode_frame(bad, COMMAND_FRAME, 7)


def test_a_corrupted_closing_flag_is_rejected():
    """A bit error in the last byte leaves type, payload and checksum intact: only the closing
    flag shows the frame is not whole, so the decoder must read it."""
    import pytest
    from cosim.loop.link import FrameError
    good = frame_by_hand(COMMAND_FRAME, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    for bad in (good[:-1] + bytes([0x7E ^ 0x01]), good[:-1] + bytes([0x00])):
        with pytest.raises(FrameError, match="flag"):
            decode_frame(bad, COMMAND_FRAME, 7)


def test_a_frame_of_the_other_type_is_rejected_even_with_a_right_checksum():
    """The type byte tells the directions apart: a state frame's type on a command's body, with
    its checksum recomputed, is not a command."""
    import pytest
    from cosim.loop.link import FrameError
    values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    wrong = frame_by_hand(STATE_FRAME, values)            # 7 values: a command's length
    with pytest.raises(FrameError, match="type"):
        decode_frame(wrong, COMMAND_FRAME, 7)


@pytest.mark.parametrize("drop_rate", [1e-9, 0.0])
def test_the_longest_frame_is_the_longest_sent_not_the_last(drop_rate):
    """max_wire_time: a frame that needs many escapes, then plain ones; on a faulty link (the
    counting path that encodes apart, in Python) and on a fault-free one (the codec's
    link_transfer counts in C)."""
    from cosim.loop.link import LinkSettings, SerialLink
    link = SerialLink(LinkSettings(drop_rate=drop_rate))
    channel = link.downlink
    assert channel.faulty == (drop_rate > 0)
    channel.send(ESCAPED * 3 + [1.0])
    long_bytes = len(encode_frame(COMMAND_FRAME, ESCAPED * 3 + [1.0]))
    channel.send([1.0] * 7)
    assert len(encode_frame(COMMAND_FRAME, [1.0] * 7)) < long_bytes
    assert channel.stats.max_wire_time == long_bytes * link.settings.byte_time()
