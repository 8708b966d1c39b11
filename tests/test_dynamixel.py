"""Protocol 2.0 packets: the specification's byte strings, stuffing, and a parser no input crashes."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.protocol import (PING, READ, STATUS, SYNC_READ, SYNC_WRITE, WRITE, CorruptPacket, Packet,
                                           StreamDecoder, crc16, encode, encode_status, stuff, u16, u32, unstuff)
from dcoach.arm.dynamixel.servo_chain import Faults, ServoChain

# Examples of the ROBOTIS e-manual's Protocol 2.0 page (XM430 servos).
SPEC = {
    "ping id 1": ("ff ff fd 00 01 03 00 01 19 4e", lambda: encode(1, PING)),
    "ping status (model 1030, firmware 38)": ("ff ff fd 00 01 07 00 55 00 06 04 26 65 5d",
                                              lambda: encode_status(1, 0, bytes([0x06, 0x04, 0x26]))),
    "read present position": ("ff ff fd 00 01 07 00 02 84 00 04 00 1d 15", lambda: encode(1, READ, u16(132) + u16(4))),
    "write goal position 512": ("ff ff fd 00 01 09 00 03 74 00 00 02 00 00 ca 89",
                                lambda: encode(1, WRITE, u16(116) + u32(512))),
    "sync write goals 150, 170": ("ff ff fd 00 fe 11 00 83 74 00 04 00 01 96 00 00 00 02 aa 00 00 00 82 87",
                                  lambda: encode(0xFE, SYNC_WRITE, u16(116) + u16(4) + bytes([1]) + u32(150)
                                                 + bytes([2]) + u32(170))),
    "sync read positions of 1, 2": ("ff ff fd 00 fe 09 00 82 84 00 04 00 01 02 ce fa",
                                    lambda: encode(0xFE, SYNC_READ, u16(132) + u16(4) + bytes([1, 2]))),
}


def test_packets_match_the_specification_bytes():
    for name, (expected, make) in SPEC.items():
        assert make().hex(" ") == expected, name


def test_the_decoder_reads_the_specification_packets_back_even_split_byte_by_byte():
    stream = b"".join(bytes.fromhex(hex_) for hex_, _ in SPEC.values())
    decoder = StreamDecoder()
    packets = []
    for byte in stream:
        packets += decoder.feed(bytes([byte]))
    assert [p.instruction for p in packets] == [PING, STATUS, READ, WRITE, SYNC_WRITE, SYNC_READ]
    assert packets[1] == Packet(1, STATUS, bytes([0x06, 0x04, 0x26]), error=0)
    assert packets[3].params == u16(116) + u32(512)


def test_byte_stuffing_round_trips_and_a_bad_crc_is_reported_not_raised():
    payload = bytes.fromhex("ff ff fd 01 ff ff fd")
    assert stuff(payload) == bytes.fromhex("ff ff fd fd 01 ff ff fd fd") and unstuff(stuff(payload)) == payload
    packet = encode(3, WRITE, u16(116) + payload)
    assert StreamDecoder().feed(packet) == [Packet(3, WRITE, u16(116) + payload)]
    broken = packet[:-1] + bytes([packet[-1] ^ 1])
    decoded = StreamDecoder().feed(b"\x00\x13" + broken + encode(4, PING))
    assert isinstance(decoded[0], CorruptPacket) and decoded[1] == Packet(4, PING)
    assert crc16(b"") == 0


@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(max_size=64), max_size=20))
def test_no_input_crashes_the_parser(chunks):
    decoder = StreamDecoder()
    for chunk in chunks:
        for packet in decoder.feed(chunk):
            assert isinstance(packet, (Packet, CorruptPacket))


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 0xFE), st.sampled_from([PING, READ, WRITE, SYNC_READ, SYNC_WRITE]), st.binary(max_size=80),
       st.binary(max_size=20))
def test_any_packet_round_trips_through_noise(servo_id, instruction, params, noise):
    noise = noise.replace(b"\xff\xff\xfd", b"")
    decoded = StreamDecoder().feed(noise + encode(servo_id, instruction, params))
    assert decoded[-1] == Packet(servo_id, instruction, params)


def test_a_servo_chain_answers_as_servos_do():
    chain = ServoChain([1, 2, 3])
    decode = lambda replies: [StreamDecoder().feed(r.data)[0] for r in replies]  # noqa: E731
    pong = decode(chain.handle(Packet(2, PING)))
    assert pong == [Packet(2, STATUS, u16(table.XM430_W350) + bytes([48]), error=0)]
    assert chain.handle(Packet(9, PING)) == []  # nobody of that id: silence
    chain.handle(Packet(0xFE, SYNC_WRITE, u16(116) + u16(4) + bytes([1]) + u32(1000) + bytes([3]) + u32(3000)))
    assert chain.servos[1].goal == 1000 and chain.servos[3].goal == 3000 and chain.servos[2].goal == 2048
    replies = decode(chain.handle(Packet(0xFE, SYNC_READ, u16(116) + u16(4) + bytes([3, 1]))))
    assert [(p.id, int.from_bytes(p.params, "little")) for p in replies] == [(3, 3000), (1, 1000)]
    chain.faults.hardware_errors[2] = 1 << 5
    status = decode(chain.handle(Packet(2, READ, u16(70) + u16(1))))[0]
    assert status.error & 0x80 and status.params == bytes([0x20])


def test_injected_faults_drop_corrupt_and_delay_replies():
    chain = ServoChain([1], Faults(drop_probability=1.0))
    assert chain.handle(Packet(1, PING)) == []
    chain = ServoChain([1], Faults(corrupt_probability=1.0))
    assert isinstance(StreamDecoder().feed(chain.handle(Packet(1, PING))[0].data)[0], CorruptPacket)
    chain = ServoChain([1], Faults(late_probability=1.0, late_seconds=0.2))
    assert chain.handle(Packet(1, PING))[0].delay == 0.2 + 500e-6  # late, after the return delay time (500 us)
    assert np.isclose(ServoChain([1]).servos[1].u32(table.PRESENT_POSITION), 2048)
