"""The exact CDR bytes of a ROS message, as rosbag2 stores them.

``rclpy.serialization.serialize_message`` returns the rmw's buffer, whose length is
Fast DDS's size estimate: it reserves alignment for empty sequences of 8-byte numbers,
so a JointState with empty velocity and effort comes back 8 bytes longer than its CDR
content, with arbitrary bytes at the end. rosbag2 stores what a subscription received
(the content, padded to 4 bytes at most) and strict readers such as rosbags refuse
anything longer. ``serialized_size`` walks the message with its rosidl type
description and the CDR (XCDR1) alignment rules to find where the content ends;
``serialize`` returns the bytes cut there.
"""
from __future__ import annotations

import importlib
from typing import Any

from rclpy.serialization import serialize_message
from rosidl_parser.definition import (AbstractNestedType, AbstractString, AbstractWString,
                                      Array, BasicType, NamespacedType)

_HEADER = 4  # the encapsulation header; alignment counts from after it
_SIZES = {'boolean': 1, 'octet': 1, 'char': 1, 'uint8': 1, 'int8': 1,
          'int16': 2, 'uint16': 2, 'wchar': 2, 'int32': 4, 'uint32': 4, 'float': 4,
          'int64': 8, 'uint64': 8, 'double': 8}
_classes: dict[tuple[str, ...], type] = {}


def _align(pos: int, size: int) -> int:
    return pos + (-pos) % size


def _class_of(t: NamespacedType) -> type:
    key = tuple(t.namespaces) + (t.name,)
    cls = _classes.get(key)
    if cls is None:
        module = importlib.import_module('.'.join(t.namespaces))
        cls = _classes[key] = getattr(module, t.name)
    return cls


def _element(t: Any, value: Any, pos: int) -> int:
    if isinstance(t, BasicType):
        size = _SIZES[t.typename]
        return _align(pos, size) + size
    if isinstance(t, AbstractWString):
        return _align(pos, 4) + 4 + 4 * (len(value) + 1)
    if isinstance(t, AbstractString):
        return _align(pos, 4) + 4 + len(value.encode('utf-8')) + 1
    if isinstance(t, NamespacedType):
        return _message(value, pos)
    raise TypeError(f'no CDR size rule for {type(t).__name__}')


def _items(t: Any, values: Any, pos: int) -> int:
    inner = t.value_type
    if isinstance(inner, BasicType):
        if not len(values):
            return pos
        size = _SIZES[inner.typename]
        return _align(pos, size) + size * len(values)
    for value in values:
        pos = _element(inner, value, pos)
    return pos


def _message(msg: Any, pos: int) -> int:
    slots = type(msg).SLOT_TYPES
    if not slots:
        return pos + 1  # an empty structure carries one uint8
    for name, t in zip(type(msg).__slots__, slots):
        value = getattr(msg, name)
        if isinstance(t, Array):
            pos = _items(t, value, pos)
        elif isinstance(t, AbstractNestedType):
            pos = _items(t, value, _align(pos, 4) + 4)
        else:
            pos = _element(t, value, pos)
    return pos


def serialized_size(msg: Any) -> int:
    """Bytes of ``msg`` in CDR: the 4-byte encapsulation header and the content."""
    return _HEADER + _message(msg, 0)


def serialize(msg: Any) -> bytes:
    """CDR bytes of ``msg``, exactly its content (what rosbag2 records)."""
    data = serialize_message(msg)
    size = serialized_size(msg)
    if size > len(data):
        raise ValueError(f'CDR size {size} of {type(msg).__name__} exceeds the '
                         f'{len(data)} serialised bytes')
    return data[:size]
