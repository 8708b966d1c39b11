"""The emulated XM430-W350 against its e-manual: register semantics and every instruction, through
dynamixel-sdk on a real pty (servos on a bench), and random instruction streams that never crash it."""

import functools
import time
import warnings

import dynamixel_sdk as sdk
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.bench import ServoBench
from dcoach.arm.dynamixel.protocol import (ACTION, BACKUP, BROADCAST_ID, BULK_READ, BULK_WRITE, CLEAR,
                                           ERROR_ACCESS, ERROR_CRC, ERROR_DATA_LENGTH, ERROR_DATA_LIMIT,
                                           ERROR_DATA_RANGE, ERROR_INSTRUCTION, ERROR_RESULT_FAIL, FACTORY_RESET,
                                           FAST_BULK_READ, FAST_SYNC_READ, INSTRUCTIONS, PING, READ, REBOOT,
                                           REG_WRITE, STATUS, SYNC_READ, SYNC_WRITE, WRITE, CorruptPacket, Packet,
                                           StreamDecoder, crc16, encode, u16, u32)
from dcoach.arm.dynamixel.servo import VirtualServo
from dcoach.arm.dynamixel.servo_chain import ServoChain


@pytest.fixture
def bus(monkeypatch):
    """Servos 1 and 2 on a bench at 57600 baud, and an SDK port and packet handler on its pty.
    (The bench moves its shafts when a packet comes: watch them through the bus.) The SDK's latency
    timer is set as for a slow adapter, 250 ms instead of 16: the bench answers from this process,
    which a loaded machine can hold up past the SDK's 34 ms reply timeout."""
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", 250)
    with ServoBench([1, 2]) as bench:
        port = sdk.PortHandler(bench.port_path)
        assert port.openPort() and port.setBaudRate(57600)
        yield bench, port, sdk.PacketHandler(2.0)
        port.closePort()


def ok(result):
    """(value..., comm result, error) of an SDK call that must have succeeded without error."""
    *value, comm, error = result if isinstance(result, tuple) else (result, 0)
    assert comm == sdk.COMM_SUCCESS and error == 0, (comm, error)
    return value[0] if value else None


def polled(bench, read, port, *args):
    """The value of an SDK read made while polling (`read(port, *args)`). A read that got no reply
    is made again, at most twice, as the driver's own exchanges retry (`dcoach.arm.dynamixel.driver`):
    in 2 of 3 suite runs one polling read of one test got no reply within 500 ms, a test's first
    exchanges having been answered (the cause is not found yet). Every other exchange must succeed
    at once. A lost reply is reported as a warning with what the `bench` saw, to find the cause."""
    for _ in range(2):
        handled = bench.chain.packets_handled
        start = time.monotonic()
        result = read(port, *args)
        if result[-2] != sdk.COMM_RX_TIMEOUT:
            return ok(result)
        waited = time.monotonic() - start
        time.sleep(0.05)
        late = port.readPort(port.getBytesAvailable())  # a reply that came late
        warnings.warn(f"a polling read got no reply in {waited:.3f} s; the bench handled "
                      f"{bench.chain.packets_handled - handled} packet(s) meanwhile, and {len(late)} byte(s) came in "
                      f"the next 50 ms", stacklevel=2)
    return ok(read(port, *args))


def wait_for(condition, seconds=30.0):
    """Poll until `condition()` holds; the deadline only keeps a broken emulator from hanging the suite."""
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def drop_unawaited_reply(port, length=11, seconds=30.0):
    """Wait for a status packet the SDK does not wait for (`length` bytes: one without parameters)
    and drop it, or the next call takes it for its own reply; on a loaded machine it may come late."""
    received = []
    deadline = time.monotonic() + seconds
    while len(received) < length:
        assert time.monotonic() < deadline, f"{len(received)} of the reply's {length} bytes came"
        received += port.readPort(length - len(received))
        time.sleep(0.005)
    assert received[:4] == [0xFF, 0xFF, 0xFD, 0x00], received


# -- through the SDK, on a pty ---------------------------------------------------------------------
def test_ping_broadcast_ping_and_read_write_move_the_shaft(bus):
    bench, port, packets = bus
    assert ok(packets.ping(port, 1)) == table.XM430_W350
    found, result = packets.broadcastPing(port)
    assert result == sdk.COMM_SUCCESS and found == {1: [1020, 48], 2: [1020, 48]}
    ok(packets.write1ByteTxRx(port, 1, table.TORQUE_ENABLE, 1))
    ok(packets.write4ByteTxRx(port, 1, table.GOAL_POSITION, 3000))
    assert ok(packets.read1ByteTxRx(port, 1, table.MOVING)) == 1
    wait_for(lambda: polled(bench, packets.read4ByteTxRx, port, 1, table.PRESENT_POSITION) == 3000)
    assert ok(packets.read1ByteTxRx(port, 1, table.MOVING)) == 0
    assert ok(packets.read1ByteTxRx(port, 1, table.MOVING_STATUS)) & 1  # in position
    assert ok(packets.read2ByteTxRx(port, 1, table.PRESENT_INPUT_VOLTAGE)) == 120
    assert 20 <= ok(packets.read1ByteTxRx(port, 1, table.PRESENT_TEMPERATURE)) <= 40


def test_sync_bulk_and_fast_reads_and_writes(bus):
    bench, port, packets = bus
    for servo_id in (1, 2):
        ok(packets.write1ByteTxRx(port, servo_id, table.TORQUE_ENABLE, 1))
    bulk_write = sdk.GroupBulkWrite(port, packets)
    bulk_write.addParam(1, table.GOAL_POSITION, 4, list(u32(1000)))
    bulk_write.addParam(2, table.LED, 1, [1])
    assert bulk_write.txPacket() == sdk.COMM_SUCCESS
    wait_for(lambda: polled(bench, packets.read4ByteTxRx, port, 1, table.PRESENT_POSITION) == 1000)
    bulk_read = sdk.GroupBulkRead(port, packets)
    bulk_read.addParam(1, table.PRESENT_POSITION, 4)
    bulk_read.addParam(2, table.LED, 1)
    assert bulk_read.txRxPacket() == sdk.COMM_SUCCESS
    assert bulk_read.getData(1, table.PRESENT_POSITION, 4) == 1000 and bulk_read.getData(2, table.LED, 1) == 1
    assert bulk_read.fastBulkRead() == sdk.COMM_SUCCESS
    assert bulk_read.getData(1, table.PRESENT_POSITION, 4) == 1000 and bulk_read.getData(2, table.LED, 1) == 1
    sync_write = sdk.GroupSyncWrite(port, packets, table.GOAL_POSITION, 4)
    sync_write.addParam(1, list(u32(500)))
    sync_write.addParam(2, list(u32(3500)))
    assert sync_write.txPacket() == sdk.COMM_SUCCESS
    positions = [functools.partial(polled, bench, packets.read4ByteTxRx, port, i, table.PRESENT_POSITION) for i in (1, 2)]
    wait_for(lambda: [position() for position in positions] == [500, 3500])
    sync_read = sdk.GroupSyncRead(port, packets, table.PRESENT_POSITION, 4)
    sync_read.addParam(1)
    sync_read.addParam(2)
    assert sync_read.txRxPacket() == sdk.COMM_SUCCESS
    assert [sync_read.getData(i, table.PRESENT_POSITION, 4) for i in (1, 2)] == [500, 3500]
    assert sync_read.fastSyncRead() == sdk.COMM_SUCCESS
    assert [sync_read.getData(i, table.PRESENT_POSITION, 4) for i in (1, 2)] == [500, 3500]


def test_reg_write_waits_for_action_and_broadcast_writes_reach_every_servo_without_a_reply(bus):
    bench, port, packets = bus
    ok(packets.regWriteTxRx(port, 1, table.LED, 1, [1]))
    assert ok(packets.read1ByteTxRx(port, 1, table.REGISTERED_INSTRUCTION)) == 1
    assert ok(packets.read1ByteTxRx(port, 1, table.LED)) == 0
    assert packets.action(port, sdk.BROADCAST_ID) == sdk.COMM_SUCCESS
    wait_for(lambda: bench.chain.servos[1].memory[table.LED] == 1)
    assert packets.write1ByteTxRx(port, sdk.BROADCAST_ID, table.LED, 1)[0] == sdk.COMM_SUCCESS
    wait_for(lambda: all(s.memory[table.LED] for s in bench.chain.bus))
    time.sleep(0.05)
    assert port.getBytesAvailable() == 0  # no status packets


def test_id_change_answers_under_the_new_id_and_eeprom_is_locked_while_torque_is_on(bus):
    bench, port, packets = bus
    ok(packets.write1ByteTxRx(port, 2, table.TORQUE_ENABLE, 1))
    assert packets.write1ByteTxRx(port, 2, table.ID, 7) == (sdk.COMM_SUCCESS, ERROR_ACCESS)
    ok(packets.write1ByteTxRx(port, 2, table.TORQUE_ENABLE, 0))
    # The status of the write comes from id 7 already: the SDK, waiting for id 2's, times out.
    assert packets.write1ByteTxRx(port, 2, table.ID, 7)[0] == sdk.COMM_RX_TIMEOUT
    assert ok(packets.ping(port, 7)) == 1020 and packets.ping(port, 2)[1] == sdk.COMM_RX_TIMEOUT


def test_status_return_level_and_return_delay(bus):
    bench, port, packets = bus
    # Like an ID, a new level applies at once, to the status of its own write too.
    assert packets.write1ByteTxRx(port, 1, table.STATUS_RETURN_LEVEL, 1)[0] == sdk.COMM_RX_TIMEOUT
    assert packets.write1ByteTxRx(port, 1, table.LED, 1)[0] == sdk.COMM_RX_TIMEOUT  # written, not answered
    assert ok(packets.read1ByteTxRx(port, 1, table.LED)) == 1
    assert packets.write1ByteTxRx(port, 1, table.STATUS_RETURN_LEVEL, 0)[0] == sdk.COMM_RX_TIMEOUT
    assert packets.read1ByteTxRx(port, 1, table.LED)[1] == sdk.COMM_RX_TIMEOUT
    assert ok(packets.ping(port, 1)) == 1020  # a ping is always answered
    assert bench.chain.servos[2].return_delay == pytest.approx(500e-6)


def test_a_baud_rate_change_takes_effect_and_factory_reset_restores_it(bus):
    bench, port, packets = bus
    ok(packets.write1ByteTxRx(port, 1, table.BAUD_RATE, 3))  # answered at the old speed
    assert packets.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT  # it now listens at 1 Mbps
    assert port.setBaudRate(1_000_000) and ok(packets.ping(port, 1)) == 1020
    ok(packets.write1ByteTxRx(port, 1, table.LED, 1))
    ok(packets.factoryReset(port, 1, 0x02))  # all but the ID and baud rate
    assert ok(packets.read1ByteTxRx(port, 1, table.LED)) == 0 and ok(packets.read1ByteTxRx(port, 1, table.BAUD_RATE)) == 3
    ok(packets.factoryReset(port, 1, 0xFF))
    assert port.setBaudRate(57600) and ok(packets.read1ByteTxRx(port, 1, table.BAUD_RATE)) == 1


def test_reboot_turns_torque_off_and_clears_a_hardware_error(bus):
    bench, port, packets = bus
    ok(packets.write1ByteTxRx(port, 1, table.TORQUE_ENABLE, 1))
    bench.faults.hardware_errors[1] = 1 << 2
    value, comm, error = packets.read1ByteTxRx(port, 1, table.HARDWARE_ERROR_STATUS)
    assert comm == sdk.COMM_SUCCESS and error & 0x80 and value == 4
    assert packets.write1ByteTxRx(port, 1, table.TORQUE_ENABLE, 1)[1] & 0x7F == ERROR_ACCESS
    assert packets.reboot(port, 1) == (sdk.COMM_SUCCESS, 0x80)  # answered before it reboots
    assert ok(packets.read1ByteTxRx(port, 1, table.HARDWARE_ERROR_STATUS)) == 0
    assert ok(packets.read1ByteTxRx(port, 1, table.TORQUE_ENABLE)) == 0


def test_extended_position_homing_offset_and_clear_multi_turn(bus):
    bench, port, packets = bus
    ok(packets.write4ByteTxRx(port, 1, table.HOMING_OFFSET, 100))
    assert ok(packets.read4ByteTxRx(port, 1, table.PRESENT_POSITION)) == 2148
    ok(packets.write1ByteTxRx(port, 1, table.OPERATING_MODE, table.EXTENDED_POSITION_CONTROL))
    ok(packets.write1ByteTxRx(port, 1, table.TORQUE_ENABLE, 1))
    ok(packets.write4ByteTxRx(port, 1, table.GOAL_POSITION, 2 * 4096 + 1100))  # two turns on
    position = functools.partial(polled, bench, packets.read4ByteTxRx, port, 1, table.PRESENT_POSITION)
    wait_for(lambda: position() == 2 * 4096 + 1100, seconds=6)
    wait_for(lambda: polled(bench, packets.read1ByteTxRx, port, 1, table.MOVING) == 0)
    ok(packets.clearMultiTurn(port, 1))
    assert ok(packets.read4ByteTxRx(port, 1, table.PRESENT_POSITION)) == 1100  # within one turn, plus the offset
    assert bench.chain.servos[1].goal == 1100  # so it stays where it is


def test_velocity_mode_and_indirect_addresses(bus):
    bench, port, packets = bus
    ok(packets.write1ByteTxRx(port, 1, table.OPERATING_MODE, table.VELOCITY_CONTROL))
    ok(packets.write1ByteTxRx(port, 1, table.TORQUE_ENABLE, 1))
    assert packets.write4ByteTxRx(port, 1, table.GOAL_VELOCITY, 300)[1] == ERROR_DATA_LIMIT  # past the limit 200
    ok(packets.write4ByteTxRx(port, 1, table.GOAL_VELOCITY, 100))
    wait_for(lambda: polled(bench, packets.read4ByteTxRx, port, 1, table.PRESENT_VELOCITY) == 100)
    # Indirect Address 1..5 -> LED and Goal Position, 6..10 -> Moving and Present Position.
    for n, address in enumerate([table.LED, *range(116, 120), table.MOVING, *range(132, 136)]):
        ok(packets.write2ByteTxRx(port, 2, 168 + 2 * n, address))
    ok(packets.write1ByteTxRx(port, 2, table.TORQUE_ENABLE, 1))
    ok(packets.writeTxRx(port, 2, 224, 5, [1, *u32(2500)]))
    servo = bench.chain.servos[2]
    assert servo.memory[table.LED] == 1 and servo.goal == 2500
    # Through the indirect data: Moving falls to 0 once the velocity is under the moving threshold,
    # which may be a few steps after the position first reads 2500.
    wait_for(lambda: polled(bench, packets.readTxRx, port, 2, 229, 5) == [0, *u32(2500)])
    assert ok(packets.read1ByteTxRx(port, 2, table.MOVING)) == 0


def test_refusals_carry_the_e_manual_error_numbers(bus):
    bench, port, packets = bus
    assert packets.write4ByteTxRx(port, 1, table.PRESENT_POSITION, 5)[1] == ERROR_ACCESS  # read-only
    assert packets.write1ByteTxRx(port, 1, 14, 5)[1] == ERROR_ACCESS  # reserved
    assert packets.write1ByteTxRx(port, 1, table.GOAL_POSITION, 5)[1] == ERROR_DATA_LENGTH  # part of an item
    assert packets.write1ByteTxRx(port, 1, table.OPERATING_MODE, 2)[1] == ERROR_DATA_RANGE
    ok(packets.write4ByteTxRx(port, 1, table.MAX_POSITION_LIMIT, 3000))
    ok(packets.write1ByteTxRx(port, 1, table.TORQUE_ENABLE, 1))
    assert packets.write4ByteTxRx(port, 1, table.GOAL_POSITION, 3500)[1] == ERROR_DATA_LIMIT
    assert packets.write4ByteTxRx(port, 1, table.MAX_POSITION_LIMIT, 4000)[1] == ERROR_ACCESS  # EEPROM, torque on
    assert packets.action(port, 1) == sdk.COMM_SUCCESS  # nothing registered: the servo answers a result failure
    drop_unawaited_reply(port)
    # A read past the end of the table: an access error, and no IndexError in the SDK.
    value, comm, error = packets.read4ByteTxRx(port, 1, table.TABLE_END - 2)
    assert (value, comm, error) == (0, sdk.COMM_SUCCESS, ERROR_ACCESS)


# -- the chain, packet by packet -------------------------------------------------------------------
def replies(chain, packet, baud=None):
    decoded = []
    for reply in chain.handle(packet, baud):
        decoded += StreamDecoder().feed(reply.data)
    return decoded


def test_instruction_errors_crc_errors_and_broadcast_silence():
    chain = ServoChain([1, 2])
    assert [p.error for p in replies(chain, Packet(1, 0x77))] == [ERROR_INSTRUCTION]
    assert replies(chain, Packet(BROADCAST_ID, 0x77)) == []
    assert replies(chain, Packet(BROADCAST_ID, READ, u16(132) + u16(4))) == []
    assert [p.error for p in replies(chain, Packet(1, SYNC_READ, u16(132) + u16(4) + bytes([1])))] == [ERROR_INSTRUCTION]
    assert [p.error for p in replies(chain, CorruptPacket("bad", 2, READ))] == [ERROR_CRC]
    assert [p.error for p in replies(chain, Packet(1, ACTION))] == [ERROR_RESULT_FAIL]
    assert [p.error for p in replies(chain, Packet(1, READ, u16(132)))] == [ERROR_DATA_LENGTH]
    assert [p.error for p in replies(chain, Packet(1, CLEAR, b"\x01DXL!"))] == [ERROR_DATA_RANGE]
    assert [p.error for p in replies(chain, Packet(1, FACTORY_RESET, b"\x05"))] == [ERROR_DATA_RANGE]
    assert replies(chain, Packet(1, PING), baud=1_000_000) == []  # it listens at 57600
    chain.handle(Packet(BROADCAST_ID, WRITE, u16(table.ID) + bytes([9])))  # refused for none: both become 9
    assert list(chain.servos) == [9]


def test_reboot_factory_reset_and_backup_by_packet():
    chain = ServoChain([3])
    servo = chain.servos[3]
    chain.handle(Packet(3, WRITE, u16(table.RETURN_DELAY_TIME) + bytes([0])))
    chain.handle(Packet(3, WRITE, u16(table.LED) + bytes([1])))
    assert [p.error for p in replies(chain, Packet(3, BACKUP, b"\x01CTRL"))] == [0]
    assert servo.memory[table.BACKUP_READY] == 1
    chain.handle(Packet(BROADCAST_ID, REBOOT))
    assert servo.memory[table.LED] == 0 and servo.memory[table.RETURN_DELAY_TIME] == 0  # RAM reset, EEPROM kept
    assert replies(chain, Packet(BROADCAST_ID, FACTORY_RESET, b"\xff")) == [] and servo.id == 3  # ignored
    assert [p.id for p in replies(chain, Packet(3, FACTORY_RESET, b"\xff"))] == [3]  # answered, then reset
    assert servo.id == 1 and servo.memory[table.RETURN_DELAY_TIME] == 250
    assert [p.error for p in replies(chain, Packet(1, BACKUP, b"\x02CTRL"))] == [0]
    assert servo.id == 3 and servo.memory[table.LED] == 1


def test_fast_sync_read_is_one_packet_with_each_servos_part():
    chain = ServoChain([1, 2])
    chain.faults.hardware_errors[2] = 1 << 5
    (reply,) = chain.handle(Packet(BROADCAST_ID, FAST_SYNC_READ, u16(132) + u16(4) + bytes([2, 1])))
    data = reply.data
    assert data[4] == BROADCAST_ID and data[7] == STATUS and crc16(data[:-2]) == int.from_bytes(data[-2:], "little")
    assert data[8:10] == bytes([0x80, 2]) and data[10:14] == u32(2048) and data[16:18] == bytes([0, 1])
    (bulk,) = chain.handle(Packet(BROADCAST_ID, FAST_BULK_READ, bytes([1]) + u16(65) + u16(1) + bytes([2]) + u16(7) + u16(1)))
    assert bulk.data[8:11] == bytes([0, 1, 0]) and bulk.data[13:16] == bytes([0x80, 2, 2])


def test_the_control_table_matches_the_e_manual_at_its_landmarks():
    by = table.BY_NAME
    assert (by["Operating Mode"].address, by["Homing Offset"].address, by["Goal Position"].address) == (11, 20, 116)
    assert (by["Present Temperature"].address, by["Indirect Address 1"].address, by["Indirect Data 28"].address) \
        == (146, 168, 251)
    assert (by["Indirect Address 29"].address, by["Indirect Data 56"].address, table.TABLE_END) == (578, 661, 662)
    assert all(f.area is table.Area.EEPROM for f in table.FIELDS if f.address < 64)
    servo = VirtualServo(1)
    assert servo.get(table.MAX_POSITION_LIMIT) == 4095 and servo.get(table.VELOCITY_LIMIT) == 200
    assert servo.baud == 57600 and servo.status_return_level == 2 and servo.mode == 3


# -- random instruction streams ----------------------------------------------------------------------
INSTRUCTION_CODES = sorted(INSTRUCTIONS) + [0x00, 0x07, 0x77, 0xFF]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([1, 2, 3, BROADCAST_ID]), st.sampled_from(INSTRUCTION_CODES),
                          st.one_of(st.binary(max_size=24),
                                    st.builds(lambda a, n: u16(a) + u16(n), st.integers(0, 700), st.integers(0, 40)),
                                    st.builds(lambda a, d: u16(a) + d, st.integers(0, 700), st.binary(min_size=1, max_size=8)))),
                min_size=1, max_size=25))
def test_random_instruction_streams_never_crash_it_and_get_well_formed_replies_or_silence(stream):
    chain = ServoChain([1, 2, 3])
    for servo_id, instruction, params in stream:
        packet = StreamDecoder().feed(encode(servo_id, instruction, params))[0]
        ids_before = {servo.id for servo in chain.bus}
        out = chain.handle(packet)
        if servo_id == BROADCAST_ID and instruction not in (PING, SYNC_READ, BULK_READ, FAST_SYNC_READ, FAST_BULK_READ):
            assert out == []  # the e-manual's silence
        if instruction in (SYNC_WRITE, BULK_WRITE, STATUS, REG_WRITE) and servo_id == BROADCAST_ID:
            assert out == []
        for reply in out:
            decoded = StreamDecoder().feed(reply.data)
            assert len(decoded) == 1 and isinstance(decoded[0], Packet) and decoded[0].is_status
            assert decoded[0].id in ids_before | {servo.id for servo in chain.bus} | {BROADCAST_ID}
            assert decoded[0].error & 0x7F <= ERROR_ACCESS
