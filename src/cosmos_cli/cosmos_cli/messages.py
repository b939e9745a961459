"""
ROS 2 messages to and from YAML, for the `ros2` stand-in's echo, pub and call.

rosidl_runtime_py (what ros2cli uses for this) is not on the package registries, so this is
the project's own: a message is walked through its type description
(``get_fields_and_field_types`` and ``SLOT_TYPES``), never through its Python class's
internals. ``to_yaml`` writes the format `ros2 topic echo` prints (block style, fields in
declaration order, float arrays as lists); ``from_yaml`` fills a new message from a YAML
mapping of some of its fields (the others keep their defaults), and a key that is not a
field, or a value of the wrong kind, raises ValueError naming the field and the value.
"""

from __future__ import annotations

import importlib
from typing import Any, Dict

from rosidl_parser.definition import (AbstractNestedType, AbstractString, AbstractWString,
                                      NamespacedType)
import yaml

_INTEGERS = {'octet', 'char', 'uint8', 'int8', 'uint16', 'int16', 'uint32', 'int32',
             'uint64', 'int64'}
_FLOATS = {'float', 'double', 'long double'}


def message_class(name: str):
    """Return the class of 'pkg/msg/Type' (or 'pkg/Type'); ValueError when there is none."""
    parts = name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"type {name!r}: expected 'package/msg/Type' (or 'package/Type')")
    package, kind, type_name = parts
    try:
        module = importlib.import_module(f'{package}.{kind}')
        return getattr(module, type_name)
    except (ImportError, AttributeError):
        raise ValueError(f'type {name!r}: no such message or service type here') from None


def type_name(cls) -> str:
    """Return 'pkg/msg/Type' of a message or service class."""
    module = cls.__module__.split('.')
    return f'{module[0]}/{module[1]}/{cls.__name__}'


def _namespaced_class(slot: NamespacedType):
    return getattr(importlib.import_module('.'.join(slot.namespaces)), slot.name)


def to_plain(msg) -> Dict[str, Any]:
    """Return a message as nested dicts and lists of Python numbers, strings and bools."""
    out: Dict[str, Any] = {}
    for (name, _), slot in zip(msg.get_fields_and_field_types().items(), msg.SLOT_TYPES):
        out[name] = _plain_value(getattr(msg, name), slot)
    return out


def _plain_value(value, slot):
    if isinstance(slot, NamespacedType):
        return to_plain(value)
    if isinstance(slot, AbstractNestedType):
        inner = slot.value_type
        if isinstance(inner, NamespacedType):
            return [to_plain(v) for v in value]
        if isinstance(value, (bytes, bytearray)):
            return list(value)
        return [_scalar(v) for v in value]
    return _scalar(value)


def _scalar(value):
    """Return a number, string or bool; an octet (rclpy: bytes of one) as its integer."""
    if hasattr(value, 'item'):          # numpy scalars
        return value.item()
    if isinstance(value, bytes) and len(value) == 1:
        return value[0]
    return value


def to_yaml(msg) -> str:
    """Return a message as YAML, as `ros2 topic echo` prints it."""
    return yaml.safe_dump(to_plain(msg), default_flow_style=False, sort_keys=False,
                          allow_unicode=True)


def field(msg, path: str):
    """Return the value at a dotted field path ('header.stamp'), as plain data."""
    plain: Any = to_plain(msg)
    for part in path.split('.'):
        if isinstance(plain, dict) and part in plain:
            plain = plain[part]
        elif isinstance(plain, list) and part.isdigit() and int(part) < len(plain):
            plain = plain[int(part)]
        else:
            raise ValueError(f'field {path!r}: {part!r} is not a field of {type_name(type(msg))}')
    return plain


def check_field(cls, path: str) -> None:
    """Raise ValueError unless ``path`` names a field of ``cls`` (indices into sequences)."""
    slot = NamespacedType(cls.__module__.split('.')[:2], cls.__name__)
    for part in path.split('.'):
        if isinstance(slot, AbstractNestedType) and part.isdigit():
            slot = slot.value_type
            continue
        if not isinstance(slot, NamespacedType):
            raise ValueError(f'field {path!r}: {part!r} is not a field (nothing below here)')
        current = _namespaced_class(slot)
        fields = dict(zip(current.get_fields_and_field_types(), current.SLOT_TYPES))
        if part not in fields:
            raise ValueError(f'field {path!r}: {part!r} is not a field of '
                             f'{type_name(current)}')
        slot = fields[part]


def from_plain(cls, data, where: str = ''):
    """Return a new ``cls`` with the fields of the mapping ``data`` set (module docstring)."""
    msg = cls()
    if data is None:
        return msg
    if not isinstance(data, dict):
        raise ValueError(f'{where or type_name(cls)} = {data!r}: expected a mapping of '
                         f'{type_name(cls)} fields')
    fields = dict(zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES))
    for key, value in data.items():
        path = f'{where}.{key}' if where else str(key)
        if key not in fields:
            raise ValueError(f'field {path!r}: not a field of {type_name(cls)} (fields: '
                             f'{", ".join(fields)})')
        try:
            setattr(msg, key, _message_value(fields[key], value, path))
        except (AssertionError, TypeError, ValueError) as err:
            if isinstance(err, ValueError) and str(err).startswith('field '):
                raise
            raise ValueError(f'field {path!r} = {value!r}: {err}') from None
    return msg


def _message_value(slot, value, path: str):
    if isinstance(slot, NamespacedType):
        return from_plain(_namespaced_class(slot), value, path)
    if isinstance(slot, AbstractNestedType):
        if not isinstance(value, list):
            raise ValueError(f'field {path!r} = {value!r}: expected a list')
        inner = slot.value_type
        return [_message_value(inner, v, f'{path}.{i}') for i, v in enumerate(value)]
    if isinstance(slot, (AbstractString, AbstractWString)):
        if not isinstance(value, str):
            raise ValueError(f'field {path!r} = {value!r}: expected a string')
        return value
    name = slot.typename
    if name == 'boolean':
        if not isinstance(value, bool):
            raise ValueError(f'field {path!r} = {value!r}: expected true or false')
        return value
    if name in _INTEGERS:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f'field {path!r} = {value!r}: expected an integer ({name})')
        if name == 'octet':
            if not 0 <= value <= 255:
                raise ValueError(f'field {path!r} = {value!r}: expected 0..255 (octet)')
            return bytes([value])
        return value
    if name in _FLOATS:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f'field {path!r} = {value!r}: expected a number ({name})')
        return float(value)
    raise ValueError(f'field {path!r}: type {name} is not supported')


def from_yaml(cls, text: str):
    """Return a new ``cls`` from YAML text (a mapping of some of its fields; '' for none)."""
    try:
        data = yaml.safe_load(text) if text and text.strip() else None
    except yaml.YAMLError as err:
        raise ValueError(f'not YAML: {err}') from None
    return from_plain(cls, data)
