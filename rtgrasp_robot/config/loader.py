"""Strict loading of frozen dataclasses from YAML-shaped data.

Every configuration in the project (workcell, objects, calibration) is a tree of frozen
dataclasses. :func:`load` turns plain data into that tree and refuses anything it does not
understand: unknown keys, wrong types, out-of-range values and missing required keys all raise
:class:`~rtgrasp_robot.errors.ConfigError` naming the file and the dotted key.

Constraints live next to the field, in its metadata (see :func:`setting`), so the dataclass is
the single description of a setting: its type, default, range, meaning, and whether it names a
file (``path=True``, so the workcell knows which values to resolve; :func:`field_at` finds one).

Polymorphic sections (the driver, the camera, a shape part) derive from :class:`Tagged`: their
``type`` key picks the subclass from a registry filled by ``@Base.register("name")``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar, Literal, TypeVar, Union

import yaml

from rtgrasp_robot.errors import ConfigError, UnknownBackendError

T = TypeVar("T")
TaggedT = TypeVar("TaggedT", bound="Tagged")

_MISSING = dataclasses.MISSING


def setting(
    default: Any = _MISSING,
    *,
    help: str = "",
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    length: int | None = None,
    max_length: int | None = None,
    pattern: Callable[[str], bool] | None = None,
    pattern_help: str = "",
    path: bool = False,
) -> Any:
    """Declare a dataclass field with its documentation and constraints.

    Args:
        default: Default value; omit for a required key.
        help: One line that says what the setting means, with its unit.
        ge: Inclusive lower bound for numbers (each element, for sequences).
        gt: Exclusive lower bound.
        le: Inclusive upper bound.
        lt: Exclusive upper bound.
        length: Exact length for tuple-valued settings.
        max_length: Largest length for tuple-valued settings read from a file (objects built in
            code may exceed it).
        pattern: Predicate a string value must satisfy.
        pattern_help: What ``pattern`` demands, in words, for the error message.
        path: The value names a file or folder; a relative one is resolved where it was written.

    Returns:
        A ``dataclasses.field`` carrying the constraints in its metadata.
    """
    metadata = {
        "help": help,
        "ge": ge,
        "gt": gt,
        "le": le,
        "lt": lt,
        "length": length,
        "max_length": max_length,
        "pattern": pattern,
        "pattern_help": pattern_help,
        "path": path,
    }
    if default is _MISSING:
        return dataclasses.field(metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


class Tagged:
    """Base for polymorphic sections chosen by their ``type`` key.

    A subclass that sets ``kind`` in its own body is a *kind* (e.g. ``DriverConfig``) with its
    own registry; its subclasses register under a name with ``@DriverConfig.register("mock")``.
    """

    kind: ClassVar[str] = "section"
    _registry: ClassVar[dict[str, type]]
    type_name: ClassVar[str]
    """A registered type's name (set by :meth:`register`; a kind has none, so hasattr tells them apart)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:
            cls._registry = {}

    @classmethod
    def register(cls, name: str) -> Callable[[type[T]], type[T]]:
        """Class decorator that registers a backend config under ``name``."""

        def decorate(sub: type[T]) -> type[T]:
            if name in cls._registry:
                raise ValueError(f"{cls.kind} '{name}' is registered twice")
            cls._registry[name] = sub
            sub.type_name = name  # type: ignore[attr-defined]  # any class can be registered: it gains its name here
            return sub

        return decorate

    @classmethod
    def default(cls: type[TaggedT], name: str) -> Callable[[], TaggedT]:
        """A ``default_factory`` that builds the backend registered as ``name`` with its defaults.

        The name is looked up when the default is built, so a configuration can name a backend
        without importing it; :mod:`rtgrasp_robot.workcell.backends` fills the registries before that.
        """

        def build() -> TaggedT:
            if name not in cls._registry:
                raise LookupError(
                    f"the default {cls.kind} '{name}' is not registered (registered: {', '.join(cls.choices()) or 'none'}); "
                    "import rtgrasp_robot.workcell.backends first"
                )
            return cls._registry[name]()

        return build

    @classmethod
    def choices(cls) -> list[str]:
        """Registered names, sorted."""
        return sorted(cls._registry)

    @classmethod
    def lookup(cls, name: str, source: str = "<code>", key: str = "type") -> type:
        """Return the registered subclass for ``name``.

        Raises:
            UnknownBackendError: ``name`` is not registered.
        """
        if not isinstance(name, str):
            raise ConfigError(
                source, key, f"expected the name of a {cls.kind} (text), got {_describe(name)}; choose one of: {', '.join(cls.choices())}"
            )
        try:
            return cls._registry[name]
        except KeyError:
            raise UnknownBackendError(source, key, cls.kind, name, cls.choices()) from None

    @property
    def type(self) -> str:
        """The registered name of this section's backend."""
        return type(self).type_name


class BackendConfig(Tagged):
    """Base of the pluggable kinds' configs (camera, driver, predictor, world): a config builds
    its backend with :meth:`make`."""

    def make(self, context: Any) -> Any:  # pragma: no cover - abstract
        """Build the backend this config describes from a ``BuildContext``."""
        raise NotImplementedError(f"{type(self).__name__} does not build a backend")


def load(cls: type[T], data: Any, source: str, key: str = "") -> T:
    """Build a dataclass tree from plain data, strictly.

    Args:
        cls: The dataclass (or :class:`Tagged` kind) to build.
        data: A mapping, as parsed from YAML or JSON.
        source: Where the data came from, for error messages (usually a file path).
        key: Dotted prefix of ``data`` inside the source, for error messages.

    Returns:
        An instance of ``cls`` (or of the registered subclass its ``type`` names).

    Raises:
        ConfigError: Unknown or missing keys, wrong types or values out of range.
    """
    return _convert(data, cls, source, key, None)


def field_at(cls: type, data: Mapping[str, Any], dotted_key: str) -> dataclasses.Field | None:
    """The field that a dotted key names in data for ``cls``, or ``None`` where it names none.

    A polymorphic section's fields are its backend's: the one its ``type`` key in ``data`` picks,
    else the default's.

    Args:
        cls: The dataclass the data is for (e.g. ``WorkcellConfig``).
        data: Plain data, as :func:`load` would take it.
        dotted_key: For example ``camera.calibration``.

    Returns:
        The field, with its :func:`setting` metadata; ``None`` for an unknown key or backend (which
        :func:`load` reports).
    """
    section: Any = data
    found: dataclasses.Field | None = None
    default: Any = None
    for name in dotted_key.split("."):
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            return None
        section = section if isinstance(section, Mapping) else {}
        if issubclass(cls, Tagged) and not hasattr(cls, "type_name"):
            tag = section.get("type", getattr(default, "type", None))
            chosen = cls._registry.get(tag) if isinstance(tag, str) else None
            if chosen is None:
                return None
            cls = chosen
        found = next((f for f in dataclasses.fields(cls) if f.name == name), None)
        if found is None:
            return None
        cls = optional_of(typing.get_type_hints(cls)[name])
        default = default_value(found)
        section = section.get(name)
    return found


def optional_of(tp: Any) -> Any:
    """``X`` for ``X | None``; any other type unchanged (``tp`` itself, so ``optional_of(tp) is tp`` says it was not optional)."""
    if typing.get_origin(tp) in (Union, types.UnionType):
        non_none = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(non_none) == 1:
            return non_none[0]
    return tp


def load_yaml_file(path: Path) -> Any:
    """Parse a YAML file, turning I/O and syntax problems into :class:`ConfigError`.

    Args:
        path: The file to read.

    Returns:
        The parsed document (``{}`` for an empty file).

    Raises:
        ConfigError: The file is missing, unreadable or not valid YAML.
    """
    return parse_yaml(read_config_bytes(path), path)


def read_config_bytes(path: Path) -> bytes:
    """A configuration file's bytes, read once (a pipe such as ``<(cat file)`` has them only once).

    Raises:
        ConfigError: The file is missing, a directory, a socket or device, unreadable, or a pipe
            that gives no data in time (a FIFO with no writer).
    """
    from rtgrasp_robot.config.inputs import read_bytes

    return read_bytes(path, "YAML file", pipes=True)


def parse_yaml(data: bytes, path: Path | str) -> Any:
    """Parse a configuration file's bytes as YAML.

    Args:
        data: The file's bytes.
        path: Where they came from, for errors.

    Returns:
        The parsed document (``{}`` for an empty file).

    Raises:
        ConfigError: Not UTF-8 text, or not valid YAML.
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            str(path), "", f"is not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start}); is it the right file?"
        ) from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "somewhere"
        problem = getattr(err, "problem", None) or str(err)
        raise ConfigError(str(path), "", f"is not valid YAML ({where}): {problem}") from None
    return {} if doc is None else doc


def to_plain(obj: Any) -> Any:
    """Turn a dataclass tree back into plain data (the inverse of :func:`load`)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {}
        if isinstance(obj, Tagged):
            out["type"] = obj.type
        for f in dataclasses.fields(obj):
            out[f.name] = to_plain(getattr(obj, f.name))
        return out
    if isinstance(obj, (tuple, list)):
        return [to_plain(v) for v in obj]
    return obj


class _FlowDumper(yaml.SafeDumper):
    """Writes lists of plain values on one line (``[1, 2, 3]``), everything else in block style."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(v, (int, float, str, bool)) and not (isinstance(v, str) and len(v) > 40) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow and len(data) > 0)


_FlowDumper.add_representer(list, _represent_list)


def dump_yaml(doc: Any) -> str:
    """YAML text for plain data, in file order, with short lists of values on one line."""
    return yaml.dump(doc, Dumper=_FlowDumper, sort_keys=False, width=120, allow_unicode=True)


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    text = _show(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else repr(value)
    return f"{type(value).__name__} {text[:80]}"


def _show(number: float) -> str:
    """A number for a message; a whole number too long to print is shortened to its size."""
    if isinstance(number, int) and abs(number) >= 10**16:
        return f"{'-' if number < 0 else ''}a {len(str(abs(number)))}-digit number"
    return f"{number:g}"


# A number as YAML 1.2 writes it: PyYAML (YAML 1.1) reads ``5e-1`` or ``1e3`` as text.
_NUMBER_TEXT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")


def load_enum(enum_cls: type[enum.Enum], value: Any, source: str, key: str) -> Any:
    """The member of ``enum_cls`` whose value is ``value``, or a :class:`ConfigError` naming the choices.

    Args:
        enum_cls: The enumeration.
        value: Its value as read from a file.
        source: The file, for the message.
        key: The key, for the message.

    Raises:
        ConfigError: ``value`` is no member's value.
    """
    choices = [m.value for m in enum_cls]
    try:
        if value in choices:
            return enum_cls(value)
    except TypeError:  # an unhashable value
        pass
    raise ConfigError(source, key, f"got {_describe(value)}; choose one of: {', '.join(map(str, choices))}")


def _convert(value: Any, tp: Any, source: str, key: str, meta: Mapping[str, Any] | None) -> Any:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        non_none = [a for a in args if a is not type(None)]
        if len(non_none) != 1:
            raise TypeError(f"unsupported union {tp!r} at {key}")
        return _convert(value, non_none[0], source, key, meta)
    if origin is Literal:
        choices = typing.get_args(tp)
        if value not in choices:
            raise ConfigError(source, key, f"got {_describe(value)}; choose one of: {', '.join(map(str, choices))}")
        return value
    if origin is tuple:
        return _convert_tuple(value, tp, source, key, meta)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return load_enum(tp, value, source, key)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return _convert_dataclass(value, tp, source, key)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(source, key, f"expected true or false, got {_describe(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(source, key, f"expected a whole number, got {_describe(value)}")
        _check_range(value, source, key, meta)
        return value
    if tp is float:
        if isinstance(value, str) and _NUMBER_TEXT.fullmatch(value.strip()):
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(source, key, f"expected a number, got {_describe(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise ConfigError(source, key, f"{_show(value)} is too large for a number; give a value within the setting's range") from None
        if not math.isfinite(number):
            raise ConfigError(source, key, f"expected a finite number, got {value!r}")
        _check_range(number, source, key, meta)
        return number
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(source, key, f"expected text, got {_describe(value)}")
        if meta and meta.get("pattern") and not meta["pattern"](value):
            raise ConfigError(source, key, f"{value!r} is not valid: {meta['pattern_help']}")
        return value
    raise TypeError(f"unsupported setting type {tp!r} at {key}")


def _check_range(number: float, source: str, key: str, meta: Mapping[str, Any] | None) -> None:
    if not meta:
        return
    checks = (
        ("ge", lambda b: number >= b, ">="),
        ("gt", lambda b: number > b, ">"),
        ("le", lambda b: number <= b, "<="),
        ("lt", lambda b: number < b, "<"),
    )
    for name, ok, symbol in checks:
        bound = meta.get(name)
        if bound is not None and not ok(bound):
            raise ConfigError(source, key, f"{_show(number)} is out of range: it must be {symbol} {bound:g}")


def _convert_tuple(value: Any, tp: Any, source: str, key: str, meta: Mapping[str, Any] | None) -> tuple:
    if not isinstance(value, (list, tuple)):
        raise ConfigError(source, key, f"expected a list, got {_describe(value)}")
    args = typing.get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis:
        item_types = [args[0]] * len(value)
        expected = meta.get("length") if meta else None
    else:
        item_types = list(args)
        expected = len(args)
    if expected is not None and len(value) != expected:
        raise ConfigError(source, key, f"expected exactly {expected} values, got {len(value)}")
    longest = meta.get("max_length") if meta else None
    if longest is not None and len(value) > longest:
        raise ConfigError(source, key, f"give at most {longest} values, not {len(value)}")
    out = []
    for i, (item, item_tp) in enumerate(zip(value, item_types)):
        item_key = f"{key}[{i}]"
        if isinstance(item, Mapping) and isinstance(item.get("name"), str):
            item_key += f" ({item['name']})"
        out.append(_convert(item, item_tp, source, item_key, meta))
    return tuple(out)


def default_value(f: dataclasses.Field) -> Any:
    """A field's default, built fresh where it has a factory; ``None`` for a required field."""
    if f.default is not _MISSING:
        return f.default
    if f.default_factory is not _MISSING:
        return f.default_factory()
    return None


def _convert_dataclass(value: Any, cls: type, source: str, key: str) -> Any:
    if not isinstance(value, Mapping):
        raise ConfigError(source, key or "<top>", f"expected a mapping of keys, got {_describe(value)}")
    data = dict(value)
    if issubclass(cls, Tagged) and not hasattr(cls, "type_name"):
        if "type" not in data:
            raise ConfigError(source, _join(key, "type"), f"is required; choose one of: {', '.join(cls.choices())}")
        cls = cls.lookup(data.pop("type"), source, _join(key, "type"))
    elif issubclass(cls, Tagged):
        tag = data.pop("type", cls.type_name)
        if tag != cls.type_name:
            raise ConfigError(source, _join(key, "type"), f"expected '{cls.type_name}', got {tag!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields), key=str)
    if unknown:
        raise ConfigError(
            source,
            _join(key, str(unknown[0])),
            f"unknown key; valid keys here are: {', '.join(sorted(fields))}",
        )
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            item = data[name]
            if isinstance(item, Mapping) and "type" not in item:
                default = default_value(f)
                if isinstance(default, Tagged):
                    item = {"type": default.type, **item}
            kwargs[name] = _convert(item, hints[name], source, _join(key, name), f.metadata)
        elif f.default is _MISSING and f.default_factory is _MISSING:
            raise ConfigError(source, _join(key, name), "is required but missing")
    try:
        return cls(**kwargs)
    except ValueError as err:
        raise ConfigError(source, key or "<top>", str(err)) from None
