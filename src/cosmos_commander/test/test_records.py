"""records.Recording: serialized samples read back as the messages a list would hold."""

from cosmos_commander.records import Recording
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState


def state(i: int) -> JointState:
    msg = JointState()
    msg.header.stamp.sec = i
    msg.position = [0.1 * i, -0.2 * i]
    return msg


def test_reads_back_what_was_recorded_as_a_list_would():
    record = Recording(JointState)
    assert not record and len(record) == 0
    for i in range(5):
        record.add(serialize_message(state(i)))
    own = state(99)
    record.append(own)                  # a decoded message of the test's own
    assert len(record) == 6 and record
    assert record[-1] is own
    assert [m.header.stamp.sec for m in record] == [0, 1, 2, 3, 4, 99]
    assert [m.header.stamp.sec for m in record[1:4]] == [1, 2, 3]
    assert [m.header.stamp.sec for m in record[-2:]] == [4, 99]
    assert list(record[2].position) == pytest.approx([0.2, -0.4])
    assert record[-6].header.stamp.sec == 0
    with pytest.raises(IndexError):
        record[6]
    with pytest.raises(IndexError):
        record[-7]


def test_a_sample_is_decoded_once_and_clear_empties():
    record = Recording(JointState)
    record.add(serialize_message(state(3)))
    first = record[0]
    assert record[0] is first and record[-1] is first   # the same object: decoded once
    first.position[0] = 7.0                 # what a reader changes stays (as in a list)
    assert record[0].position[0] == 7.0
    record.clear()
    assert len(record) == 0 and list(record) == []
    record.add(serialize_message(state(8)))
    assert record[0].header.stamp.sec == 8
