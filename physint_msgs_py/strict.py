"""Strict JSON (de)serialisation for dataclass records.

Every record carries `version`; decoding rejects unknown keys, missing required keys,
a different version and values of the wrong type, with a message naming the record and
the field path (e.g. `PhysicalInteractionTask.limits.force_cap_N`).
"""
from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from typing import Any, ClassVar, Union


class RecordError(ValueError):
    """A record could not be decoded or encoded; the message names the field."""


def _type_name(tp: Any) -> str:
    return getattr(tp, '__name__', None) or str(tp).replace('typing.', '')


def _decode(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for option in args:
            if option is type(None):
                continue
            try:
                return _decode(value, option, where)
            except RecordError as err:
                errors.append(str(err))
        raise RecordError(errors[-1] if errors else f'{where}: got {value!r}')
    if isinstance(tp, type) and issubclass(tp, Record):
        return tp.from_dict(value, where)
    if origin is list:
        if not isinstance(value, list):
            raise RecordError(f'{where}: expected a list, got {type(value).__name__} {value!r}')
        return [_decode(v, args[0], f'{where}[{i}]') for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise RecordError(f'{where}: expected a mapping, got {type(value).__name__}')
        out = {}
        for key, v in value.items():
            if not isinstance(key, str):
                raise RecordError(f'{where}: keys must be strings, got {key!r}')
            out[key] = _decode(v, args[1], f'{where}.{key}')
        return out
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise RecordError(f'{where}: expected a number, got {type(value).__name__} {value!r}')
        if not math.isfinite(value):
            raise RecordError(f'{where}: expected a finite number, got {value!r}')
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise RecordError(f'{where}: expected an integer, got {type(value).__name__} '
                              f'{value!r}')
        return value
    if tp in (str, bool):
        if not isinstance(value, tp):
            raise RecordError(f'{where}: expected {tp.__name__}, got {type(value).__name__} '
                              f'{value!r}')
        return value
    raise RecordError(f'{where}: unsupported field type {_type_name(tp)}')


def _encode(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, (list, tuple)):
        return [_encode(v) for v in value]
    if isinstance(value, dict):
        return {k: _encode(v) for k, v in value.items()}
    if hasattr(value, 'tolist'):  # numpy arrays and scalars
        return value.tolist()
    return value


class Record:
    """Base of the dataclass records. Subclasses set VERSION and may rename a field in
    JSON with `field(metadata={'json': 'class'})`."""

    VERSION: ClassVar[int | None] = 1

    @classmethod
    def _fields(cls) -> tuple:
        """(field, JSON key, resolved type) per field, resolved once per class: resolving
        type hints costs more than encoding a whole record."""
        cached = cls.__dict__.get('_field_cache')
        if cached is None:
            hints = typing.get_type_hints(cls)
            cached = tuple((f, f.metadata.get('json', f.name), hints[f.name])
                           for f in dataclasses.fields(cls))
            cls._field_cache = cached
        return cached

    def to_dict(self) -> dict:
        out = {} if self.VERSION is None else {'version': self.VERSION}
        for f, key, _ in self._fields():
            out[key] = _encode(getattr(self, f.name))
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), allow_nan=False)

    @classmethod
    def from_dict(cls, data: Any, where: str | None = None):
        where = where or cls.__name__
        if not isinstance(data, dict):
            raise RecordError(f'{where}: expected a JSON object, got {type(data).__name__}')
        known = set()
        if cls.VERSION is not None:  # nested value records (a frame) carry no version
            if 'version' not in data:
                raise RecordError(f'{where}: missing field "version"')
            if data['version'] != cls.VERSION:
                raise RecordError(f'{where}.version: expected {cls.VERSION}, '
                                  f'got {data["version"]!r}')
            known.add('version')
        kwargs = {}
        missing = []
        for f, key, tp in cls._fields():
            known.add(key)
            if key in data:
                kwargs[f.name] = _decode(data[key], tp, f'{where}.{key}')
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                missing.append(key)
        unknown = sorted(set(data) - known)
        if unknown:
            raise RecordError(f'{where}: unknown field(s) {", ".join(unknown)}')
        if missing:
            raise RecordError(f'{where}: missing field(s) {", ".join(missing)}')
        record = cls(**kwargs)
        record.validate(where)
        return record

    @classmethod
    def from_json(cls, text: str | bytes):
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise RecordError(f'{cls.__name__}: not valid JSON ({err})') from None
        return cls.from_dict(data)

    def validate(self, where: str) -> None:
        """Checks beyond types (lengths, enumerations); raise RecordError naming the field."""


def check_len(values: list, n: int, where: str) -> None:
    if len(values) != n:
        raise RecordError(f'{where}: expected {n} entries, got {len(values)}')


def check_choice(value: str, choices: typing.Iterable[str], where: str) -> None:
    choices = tuple(choices)
    if value not in choices:
        raise RecordError(f'{where}: expected one of {", ".join(choices)}, got {value!r}')
