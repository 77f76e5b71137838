"""Every key a configuration takes, with its type, default and help (``rtgrasp-robot config keys``).

Read off the dataclasses themselves (their :func:`~rtgrasp_robot.config.loader.setting` metadata),
so the list is the one description :func:`~rtgrasp_robot.config.loader.load` validates against. A
polymorphic section (camera, driver, predictor, a driver's world) lists its ``type`` and then the
keys of each registered backend, marked with the backend that takes them.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import typing
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal

from rtgrasp_robot.config.loader import Tagged, default_value, optional_of


@dataclass(frozen=True)
class KeyInfo:
    """One key of a configuration.

    Attributes:
        key: Its dotted key, e.g. ``motion.speed_scale``.
        backend: The backend that takes it, e.g. ``"camera sim"`` (empty: every workcell takes it).
        type_name: Its type, in words (``number``, ``list of 7 numbers``, ``one of: panda, fr3``).
        default: Its default as text (JSON); ``required`` where it has none.
        help: What it means, with its unit.
    """

    key: str
    backend: str
    type_name: str
    default: str
    help: str


def config_keys(cls: type, prefix: str = "", backend: str = "") -> Iterator[KeyInfo]:
    """Every key of the dataclass ``cls`` and its sections, in declaration order.

    Args:
        cls: A configuration dataclass, e.g. ``WorkcellConfig``.
        prefix: The dotted key ``cls`` sits at.
        backend: The backend whose section this is, for the keys' ``backend``.
    """
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = f"{prefix}.{f.name}" if prefix else f.name
        tp = optional_of(hints[f.name])
        if isinstance(tp, type) and issubclass(tp, Tagged):
            yield from _tagged_keys(tp, key, f, backend)
        elif isinstance(tp, type) and dataclasses.is_dataclass(tp):
            yield from config_keys(tp, key, backend)
        else:
            yield KeyInfo(key, backend, type_name(hints[f.name], f.metadata), _default_text(f), f.metadata.get("help", ""))


def _tagged_keys(kind: type[Tagged], key: str, f: dataclasses.Field, backend: str) -> Iterator[KeyInfo]:
    """A polymorphic section: its ``type``, then each registered backend's keys."""
    default = default_value(f)
    chosen = json.dumps(default.type) if isinstance(default, Tagged) else "required"
    yield KeyInfo(f"{key}.type", backend, f"one of: {', '.join(kind.choices())}", chosen, f"which {kind.kind} backend")
    for name in kind.choices():
        yield from config_keys(kind.lookup(name), key, f"{kind.kind} {name}")


def type_name(tp: Any, metadata: typing.Mapping[str, Any] | None = None) -> str:
    """A setting's type in words.

    Args:
        tp: Its annotation.
        metadata: Its :func:`~rtgrasp_robot.config.loader.setting` metadata (a fixed length, a path).
    """
    meta = metadata or {}
    inner = optional_of(tp)
    if inner is not tp:
        return f"{type_name(inner, meta)} or null"
    origin = typing.get_origin(tp)
    if origin is Literal:
        return f"one of: {', '.join(map(str, typing.get_args(tp)))}"
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            count = f"{meta['length']} " if meta.get("length") else ""
            return f"list of {count}{_plural(type_name(args[0]))}"
        if len(set(args)) == 1:
            return f"list of {len(args)} {_plural(type_name(args[0]))}"
        return f"list of ({', '.join(type_name(a) for a in args)})"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return f"one of: {', '.join(str(m.value) for m in tp)}"
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return "section"
    words = {bool: "true or false", int: "whole number", float: "number", str: "path" if meta.get("path") else "text"}
    return words.get(tp, getattr(tp, "__name__", str(tp)))


def _plural(name: str) -> str:
    return {
        "whole number": "whole numbers",
        "number": "numbers",
        "text": "texts",
        "path": "paths",
        "true or false": "true/false values",
    }.get(name, name)


def _default_text(f: dataclasses.Field) -> str:
    if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
        return "required"
    from rtgrasp_robot.config.loader import to_plain

    return json.dumps(to_plain(default_value(f)), ensure_ascii=False, default=lambda v: v.value if isinstance(v, enum.Enum) else str(v))
