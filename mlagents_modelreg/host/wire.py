"""Protocol Buffers wire format: the few primitives the host needs to skip the protobuf runtime.

The protobuf 3.20 wheels for Python 3.11 are pure Python, where building a 12-agent
``UnityMessageProto`` costs about a millisecond. Writing the bytes directly is some 20 times
faster, so the hot path encodes and decodes by hand; the rare messages still use the
generated classes.
"""

from __future__ import annotations

from collections.abc import Iterator

from mlagents_modelreg.host.errors import HostError

VARINT = 0
FIXED64 = 1
LENGTH_DELIMITED = 2
FIXED32 = 5

_SMALL_VARINTS = tuple(bytes((value,)) for value in range(0x80))


def encode_varint(value: int) -> bytes:
    """Encodes an integer as a base-128 varint (negative values as 64-bit two's complement).

    Args:
        value: The integer.

    Returns:
        The varint bytes.
    """
    if 0 <= value < 0x80:
        return _SMALL_VARINTS[value]
    if value < 0:
        value += 1 << 64
    out = bytearray()
    while value > 0x7F:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def tag(field_number: int, wire_type: int) -> bytes:
    """Encodes a field key.

    Args:
        field_number: The field number in the .proto file.
        wire_type: One of VARINT, FIXED64, LENGTH_DELIMITED, FIXED32.

    Returns:
        The key bytes.
    """
    return encode_varint(field_number << 3 | wire_type)


def length_delimited(field_number: int, payload: bytes) -> bytes:
    """Encodes a length-delimited field (a string, bytes, sub-message or packed array).

    Args:
        field_number: The field number.
        payload: The field's content.

    Returns:
        Key, length and payload.
    """
    return tag(field_number, LENGTH_DELIMITED) + encode_varint(len(payload)) + payload


def varint_field(field_number: int, value: int) -> bytes:
    """Encodes a varint field (int32, enum, bool).

    Args:
        field_number: The field number.
        value: The value.

    Returns:
        Key and value.
    """
    return tag(field_number, VARINT) + encode_varint(value)


def packed_varints(field_number: int, values: tuple[int, ...] | list[int]) -> bytes:
    """Encodes a packed repeated int32 field; empty when there are no values.

    Args:
        field_number: The field number.
        values: The values.

    Returns:
        The field bytes.
    """
    if not values:
        return b""
    return length_delimited(field_number, b"".join(encode_varint(v) for v in values))


def read_varint(buf: bytes, pos: int) -> tuple[int, int]:
    """Reads a varint.

    Args:
        buf: The message bytes.
        pos: Offset of the varint.

    Returns:
        (value, offset after the varint), the value as an unsigned 64-bit integer.

    Raises:
        HostError: The varint is truncated or longer than 10 bytes.
    """
    result = 0
    shift = 0
    end = len(buf)
    while pos < end:
        byte = buf[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if byte < 0x80:
            return result, pos
        shift += 7
        if shift >= 70:
            break
    raise HostError("malformed message from the trainer: bad varint")


def to_int32(value: int) -> int:
    """Reinterprets an unsigned varint value as a signed int32/int64 field value.

    Args:
        value: The value read by read_varint.

    Returns:
        The signed value.
    """
    return value - (1 << 64) if value >= 1 << 63 else value


def iter_fields(
    buf: bytes, start: int = 0, end: int | None = None
) -> Iterator[tuple[int, int, int, int]]:
    """Walks the fields of one message.

    Args:
        buf: Bytes holding the message.
        start: Offset of the message's first field.
        end: Offset just past the message (default: the end of buf).

    Yields:
        (field_number, wire_type, a, b): for VARINT, a is the value and b is unused; for the
        other wire types, buf[a:b] is the field's payload.

    Raises:
        HostError: The message is truncated or uses the deprecated group wire types.
    """
    if end is None:
        end = len(buf)
    pos = start
    while pos < end:
        key = buf[pos]
        if key < 0x80:
            pos += 1
        else:
            key, pos = read_varint(buf, pos)
        field_number = key >> 3
        wire_type = key & 7
        if wire_type == VARINT:
            value, pos = read_varint(buf, pos)
            yield field_number, wire_type, value, pos
            continue
        if wire_type == LENGTH_DELIMITED:
            length = buf[pos]
            if length < 0x80:
                pos += 1
            else:
                length, pos = read_varint(buf, pos)
            payload_start, pos = pos, pos + length
        elif wire_type == FIXED32:
            payload_start, pos = pos, pos + 4
        elif wire_type == FIXED64:
            payload_start, pos = pos, pos + 8
        else:
            raise HostError(f"malformed message from the trainer: wire type {wire_type}")
        if pos > end:
            raise HostError("malformed message from the trainer: truncated field")
        yield field_number, wire_type, payload_start, pos
