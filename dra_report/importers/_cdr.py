"""Vectorised decoding of serialized ROS messages (ROS 2 CDR and ROS 1).

Deserializing one message at a time costs tens of microseconds in Python (a 10-minute joint
state stream at 500 Hz is 300 000 messages). Messages of one topic nearly always share their
*layout*: the same byte length and the same string lengths and sequence counts, so every field
sits at the same offset. This module walks one message of each layout once (a template) and
then reads every field of all messages with that layout as numpy columns.

The layout of a message is fully determined by its type and the values of its length prefixes
(string lengths and sequence counts) read in order, so two messages of the same length whose
prefix bytes are equal have the same layout. Rows are grouped that way; string *contents*
(joint names, frame ids) are not part of the layout: :meth:`Block.split_by_strings` splits a
block where they differ.

Only the standard encodings are handled: CDR (ROS 2; little- or big-endian, alignment relative
to the end of the 4-byte encapsulation header, strings with a terminating NUL) and ROS 1
(little-endian, no alignment, strings without NUL). ``wstring`` fields are not supported. A
message this module cannot walk goes, one by one, to a ``fallback`` decoder when the caller
gives one (the importer gives rosbags' own deserializer): what that decoder reads is
re-serialized in the standard encoding and read here like the rest, so that a message neither
can read is the only one that fails the import.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Block", "CdrError", "Layout", "blocks", "walk"]

#: Primitive type -> (numpy kind without byte order, size in bytes): ``int<bits>`` is
#: ``i<bytes>``, ``uint<bits>`` is ``u<bytes>``, ``float<bits>`` is ``f<bytes>``.
_PRIMITIVES: dict[str, tuple[str, int]] = {
    "bool": ("u1", 1),
    "byte": ("u1", 1),
    "char": ("u1", 1),
    **{
        f"{name}{8 * size}": (f"{kind}{size}", size)
        for size in (1, 2, 4, 8)
        for name, kind in (("int", "i"), ("uint", "u"))
    },
    **{f"float{8 * size}": (f"f{size}", size) for size in (4, 8)},
}

# rosbags' Nodetype values (rosbags.typesys.base.Nodetype), kept as ints so that this module
# does not import rosbags.
_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4


class CdrError(ValueError):
    """A message cannot be decoded (truncated or corrupted bytes, unsupported field).

    Attributes:
        index: position of the message in the input sequence.
    """

    def __init__(self, index: int, message: str):
        self.index = index
        super().__init__(message)


@dataclass
class Layout:
    """Where each field of one message layout is.

    Attributes:
        size: message length in bytes.
        byteorder: ``<`` or ``>``.
        scalars: field path (``header.stamp.sec``, ``markers[3].pose.position.x``) ->
            (offset, numpy dtype string).
        arrays: path of a sequence or array of primitives -> (offset, count, dtype string).
        strings: path -> (offset of the first character, length in bytes without NUL).
        counts: offsets of every 4-byte length prefix (and of the CDR header).
        lengths: path of a sequence -> its element count.
    """

    size: int
    byteorder: str
    scalars: dict[str, tuple[int, str]] = field(default_factory=dict)
    arrays: dict[str, tuple[int, int, str]] = field(default_factory=dict)
    strings: dict[str, tuple[int, int]] = field(default_factory=dict)
    counts: list[int] = field(default_factory=list)
    lengths: dict[str, int] = field(default_factory=dict)


FieldDefs = Mapping[str, tuple[Any, list[tuple[str, tuple[Any, Any]]]]]


class _Walker:
    def __init__(self, data: bytes, fielddefs: FieldDefs, *, cdr: bool, index: int):
        self.data = data
        self.fielddefs = fielddefs
        self.cdr = cdr
        self.index = index
        if cdr:
            if len(data) < 4:
                raise CdrError(index, f"{len(data)} bytes: shorter than the 4-byte CDR header")
            if data[1] not in (0, 1):
                raise CdrError(index, f"unknown CDR encapsulation {data[:2].hex()}")
            self.order = "<" if data[1] == 1 else ">"
            self.origin = 4
        else:
            self.order = "<"
            self.origin = 0
        self.pos = self.origin
        self.layout = Layout(size=len(data), byteorder=self.order)
        if cdr:
            self.layout.counts.append(0)

    def fail(self, what: str) -> CdrError:
        return CdrError(self.index, f"{what} at byte {self.pos} of a {len(self.data)}-byte message")

    def align(self, size: int) -> None:
        if self.cdr and size > 1:
            rel = self.pos - self.origin
            self.pos = self.origin + (rel + size - 1) // size * size

    def take(self, size: int, what: str) -> int:
        start = self.pos
        if start + size > len(self.data):
            raise self.fail(f"message ends inside {what}")
        self.pos = start + size
        return start

    def count(self, path: str) -> int:
        self.align(4)
        start = self.take(4, f"the length of {path}")
        self.layout.counts.append(start)
        return int.from_bytes(
            self.data[start : start + 4], "little" if self.order == "<" else "big"
        )

    def string(self, path: str) -> None:
        n = self.count(path)
        if self.cdr:
            if n == 0:
                raise self.fail(f"string {path} has length 0 (CDR strings end with NUL)")
            start = self.take(n, f"string {path}")
            self.layout.strings[path] = (start, n - 1)
        else:
            start = self.take(n, f"string {path}")
            self.layout.strings[path] = (start, n)

    def message(self, msgtype: str, prefix: str) -> None:
        try:
            fields = self.fielddefs[msgtype][1]
        except KeyError:
            raise CdrError(self.index, f"message type {msgtype} is not defined") from None
        for name, (nodetype, detail) in fields:
            self.node(int(nodetype), detail, f"{prefix}{name}")

    def node(self, nodetype: int, detail: Any, path: str) -> None:
        if nodetype == _BASE:
            typename = detail[0]
            if typename == "string":
                self.string(path)
            else:
                kind, size = self.primitive(typename, path)
                self.align(size)
                start = self.take(size, path)
                self.layout.scalars[path] = (start, f"{self.order}{kind}")
        elif nodetype == _NAME:
            self.message(detail, f"{path}.")
        elif nodetype in (_ARRAY, _SEQUENCE):
            sub, length = detail
            if nodetype == _SEQUENCE:
                length = self.count(path)
                self.layout.lengths[path] = length
            self.elements(sub, int(length), path)
        else:
            raise CdrError(self.index, f"field {path}: unsupported node type {nodetype}")

    def primitive(self, typename: str, path: str) -> tuple[str, int]:
        try:
            return _PRIMITIVES[typename]
        except KeyError:
            raise CdrError(self.index, f"field {path}: unsupported type {typename}") from None

    def elements(self, sub: tuple[Any, Any], length: int, path: str) -> None:
        subtype, subdetail = int(sub[0]), sub[1]
        if subtype == _BASE and subdetail[0] != "string":
            kind, size = self.primitive(subdetail[0], path)
            if length:
                self.align(size)
            if length * size > len(self.data) - self.pos:
                raise self.fail(f"{path} claims {length} elements; message ends before")
            start = self.take(length * size, path)
            self.layout.arrays[path] = (start, length, f"{self.order}{kind}")
            return
        if length > len(self.data) - self.pos:
            raise self.fail(f"{path} claims {length} elements; message ends before")
        for i in range(length):
            self.node(subtype, subdetail, f"{path}[{i}]")


def walk(data: bytes, fielddefs: FieldDefs, msgtype: str, *, cdr: bool, index: int = 0) -> Layout:
    """Find where every field of one serialized message is.

    Args:
        data: the serialized message.
        fielddefs: the typestore's field definitions (``typestore.fielddefs``).
        msgtype: the message type (``sensor_msgs/msg/JointState``).
        cdr: True for ROS 2 CDR, False for ROS 1 serialization.
        index: position of the message, named in errors.

    Returns:
        The message's layout.

    Raises:
        CdrError: the message is truncated, has bytes left over or an unsupported field.
    """
    walker = _Walker(data, fielddefs, cdr=cdr, index=index)
    walker.message(msgtype, "")
    # CDR pads messages to a multiple of 4 bytes; anything beyond that is not this type.
    if len(data) - walker.pos >= (4 if cdr else 1):
        raise CdrError(
            index,
            f"{len(data) - walker.pos} bytes left over after a {msgtype} "
            f"({walker.pos} of {len(data)} bytes used): not this message type or corrupted",
        )
    return walker.layout


@dataclass(frozen=True, eq=False)
class Block:
    """Messages that share one layout: their bytes as an (n, size) uint8 array.

    Attributes:
        index: (n,) positions of the messages in the input sequence.
        rows: (n, size) the messages' bytes.
        layout: their common layout.
    """

    index: np.ndarray
    rows: np.ndarray
    layout: Layout

    def _columns(self, offset: int, nbytes: int) -> np.ndarray:
        return np.ascontiguousarray(self.rows[:, offset : offset + nbytes])

    def scalar(self, path: str) -> np.ndarray:
        """(n,) values of a primitive field."""
        offset, dtype = self.layout.scalars[path]
        size = np.dtype(dtype).itemsize
        return (
            self._columns(offset, size).view(dtype)[:, 0].astype(np.dtype(dtype).newbyteorder("="))
        )

    def scalars(self, paths: Sequence[str]) -> np.ndarray:
        """(n, len(paths)) values of primitive fields that share one dtype."""
        if not paths:
            return np.zeros((len(self.index), 0))
        dtypes = {self.layout.scalars[p][1] for p in paths}
        if len(dtypes) != 1:
            raise ValueError(f"fields of different types: {sorted(dtypes)}")
        dtype = np.dtype(dtypes.pop())
        offsets = np.asarray([self.layout.scalars[p][0] for p in paths], dtype=np.intp)
        cols = (offsets[:, None] + np.arange(dtype.itemsize)).reshape(-1)
        raw = np.ascontiguousarray(self.rows[:, cols])
        return raw.view(dtype).reshape(len(self.index), len(paths)).astype(dtype.newbyteorder("="))

    def array(self, path: str) -> np.ndarray:
        """(n, count) values of a sequence (or fixed array) of primitives."""
        offset, count, dtype = self.layout.arrays[path]
        size = np.dtype(dtype).itemsize
        if count == 0:
            return np.zeros((len(self.index), 0), dtype=np.dtype(dtype).newbyteorder("="))
        out = self._columns(offset, count * size).view(dtype)
        return out.astype(np.dtype(dtype).newbyteorder("="))

    def string(self, path: str) -> str:
        """A string field of the first message (see :meth:`split_by_strings`)."""
        offset, length = self.layout.strings[path]
        return bytes(self.rows[0, offset : offset + length]).decode("utf-8", errors="replace")

    def split_by_strings(self, paths: Sequence[str]) -> list[Block]:
        """Split into blocks whose messages have the same text in the string fields ``paths``."""
        cols = [
            np.arange(offset, offset + length)
            for offset, length in (self.layout.strings[p] for p in paths)
        ]
        if not cols or sum(len(c) for c in cols) == 0 or len(self.index) == 1:
            return [self]
        key = self.rows[:, np.concatenate(cols)]
        first = key[0]
        same = np.all(key == first, axis=1)
        if same.all():
            return [self]
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        return [
            Block(self.index[inverse == k], self.rows[inverse == k], self.layout)
            for k in range(int(inverse.max()) + 1)
        ]


def blocks(
    messages: Sequence[bytes],
    fielddefs: FieldDefs,
    msgtype: str,
    *,
    cdr: bool,
    fallback: Callable[[bytes], bytes] | None = None,
) -> Iterator[Block]:
    """Group serialized messages by layout, walking one template message per layout.

    Args:
        messages: the serialized messages of one type.
        fielddefs: the typestore's field definitions.
        msgtype: their message type.
        cdr: True for ROS 2 CDR, False for ROS 1 serialization.
        fallback: ``fallback(raw) -> raw``: another decoder for a message this module cannot
            walk (an encoding or field it does not handle), returning the message re-serialized
            in the standard encoding (``cdr``); it raises when it cannot decode it either.
            Without it such a message is an error.

    Yields:
        Blocks of messages with a common layout; every message is in exactly one block.

    Raises:
        CdrError: a message cannot be decoded, by this module nor by ``fallback`` (names its
            position).
    """
    converted: dict[int, bytes] = {}
    yield from _blocks(messages, fielddefs, msgtype, cdr, fallback, converted)
    if converted:
        index = np.fromiter(converted, dtype=np.intp, count=len(converted))
        again = [converted[int(i)] for i in index]
        for block in _blocks(again, fielddefs, msgtype, cdr, None, {}):
            yield Block(index[block.index], block.rows, block.layout)


def _blocks(
    messages: Sequence[bytes],
    fielddefs: FieldDefs,
    msgtype: str,
    cdr: bool,
    fallback: Callable[[bytes], bytes] | None,
    converted: dict[int, bytes],
) -> Iterator[Block]:
    """:func:`blocks` without the second pass: messages ``fallback`` decoded go to ``converted``."""
    if not messages:
        return
    lengths = np.fromiter((len(m) for m in messages), dtype=np.int64, count=len(messages))
    order = np.argsort(lengths, kind="stable")
    sorted_lengths = lengths[order]
    bounds = np.flatnonzero(np.diff(sorted_lengths)) + 1
    for group in np.split(order, bounds):
        size = int(lengths[group[0]])
        rows = np.frombuffer(b"".join([messages[i] for i in group]), dtype=np.uint8)
        rows = rows.reshape(len(group), size)
        remaining = np.arange(len(group))
        while len(remaining):
            first = int(remaining[0])
            index = int(group[first])
            try:
                layout = walk(messages[index], fielddefs, msgtype, cdr=cdr, index=index)
            except CdrError as exc:
                if fallback is None:
                    raise
                converted[index] = _fall_back(fallback, messages[index], exc)
                remaining = remaining[1:]
                continue
            if layout.counts:
                cols = (np.asarray(layout.counts)[:, None] + np.arange(4)).reshape(-1)
                key = rows[np.ix_(remaining, cols)]
                match = np.all(key == rows[first, cols], axis=1)
            else:
                match = np.ones(len(remaining), dtype=bool)
            chosen = remaining[match]
            yield Block(group[chosen], rows[chosen], layout)
            remaining = remaining[~match]


def _fall_back(fallback: Callable[[bytes], bytes], data: bytes, error: CdrError) -> bytes:
    """The message re-serialized by ``fallback``; ``error`` (with its reason) when it fails."""
    try:
        return bytes(fallback(data))
    except Exception as exc:  # the other decoder's own errors: it cannot read the message either
        raise CdrError(
            error.index, f"{error}; the message cannot be deserialized either ({exc})"
        ) from None
