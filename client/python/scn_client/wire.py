"""Request bytes for large queries without per-element protobuf work.

Setting a repeated field from a NumPy array converts every element (about
50 ms for 100,000 poses); the wire form of a packed float field is the
array's bytes behind a tag and a length. A query is sent as the protobuf
serialization of its small fields (ids, threshold, flags) followed by one
more occurrence of the query's sub-message holding only the packed arrays:
protobuf merges repeated occurrences of a sub-message field, so the server
parses exactly the message the fields describe.

The message is assembled in one allocation (bytes.join over the arrays'
buffers): every extra multi-megabyte temporary costs page faults that, on a
small machine, take longer than the copy itself.
"""

import sys
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

_WIRE_LENGTH_DELIMITED = 2
Piece = Union[bytes, memoryview]


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        byte = n & 0x7F
        n >>= 7
        if n:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def _tag(number: int) -> bytes:
    return _varint((number << 3) | _WIRE_LENGTH_DELIMITED)


def _array_bytes(values: np.ndarray) -> memoryview:
    """The array's bytes, little-endian and C order (no copy when it is already)."""
    a = np.ascontiguousarray(values)
    if sys.byteorder != "little" and a.dtype.itemsize > 1:
        a = a.byteswap()
    return memoryview(a).cast("B")


def _packed_pieces(field_number: int, values: np.ndarray) -> List[Piece]:
    if values.size == 0:
        return []  # an empty repeated field is absent, as protobuf writes it
    data = _array_bytes(values)
    return [_tag(field_number), _varint(len(data)), data]


def packed(field_number: int, values: np.ndarray) -> bytes:
    """A top-level packed repeated float/double field: tag, length, values."""
    return b"".join(_packed_pieces(field_number, values))


def with_packed(header: bytes, submessage_field: int,
                fields: Sequence[Tuple[int, np.ndarray]]) -> bytes:
    """`header` (a serialized message whose sub-message field
    `submessage_field` holds the small fields) plus one more occurrence of
    that sub-message holding `fields`: (packed field number, array) pairs."""
    inner: List[Piece] = []
    for number, values in fields:
        inner += _packed_pieces(number, values)
    inner_len = sum(len(p) for p in inner)
    return b"".join([header, _tag(submessage_field), _varint(inner_len)] + inner)


def _read_varint(data: memoryview, pos: int) -> Tuple[int, int]:
    result = 0
    shift = 0
    while True:
        if pos >= len(data):
            raise ValueError("truncated varint")
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return result, pos
        shift += 7


def packed_arrays(data: bytes, dtypes: Dict[int, type]) -> Optional[Dict[int, np.ndarray]]:
    """The top-level packed repeated fields `dtypes` (field number: np.float32
    or bool) of a serialized message, read straight from its bytes; absent
    fields are empty. None when a field is not in packed form (never from
    the server's C++ protobuf; the caller then reads the parsed message)."""
    mv = memoryview(data)
    parts: Dict[int, List[memoryview]] = {}
    pos = 0
    try:
        while pos < len(mv):
            key, pos = _read_varint(mv, pos)
            number, wire_type = key >> 3, key & 7
            if wire_type == _WIRE_LENGTH_DELIMITED:
                length, pos = _read_varint(mv, pos)
                if number in dtypes:
                    parts.setdefault(number, []).append(mv[pos:pos + length])
                pos += length
            elif number in dtypes:
                return None
            elif wire_type == 0:
                _, pos = _read_varint(mv, pos)
            elif wire_type == 1:
                pos += 8
            elif wire_type == 5:
                pos += 4
            else:
                return None
    except ValueError:
        return None
    out: Dict[int, np.ndarray] = {}
    for number, dtype in dtypes.items():
        chunks = parts.get(number, [])
        buf = chunks[0] if len(chunks) == 1 else b"".join(chunks)
        if dtype is bool:
            # Bools are one-byte varints, 0 or 1.
            out[number] = np.frombuffer(buf, dtype=np.uint8) != 0
        else:
            out[number] = np.frombuffer(buf, dtype=np.dtype(dtype).newbyteorder("<")).astype(
                dtype)
    return out
