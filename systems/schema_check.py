"""Path-aware checking of raw YAML against a typed schema, before Drake loads it.

Drake's ``yaml_load_typed`` rejects bad input but does not say where ("The fields ['y'] were
unknown to the schema"). We walk the same schema over the raw document first, so that a
misspelt key or a wrong type is reported as ``objects[2].categroy``; Drake then does the real
loading. The walker understands Python dataclasses, pydrake's bound structs (``__fields__``),
``list``/``dict``/``Optional``/``Union`` (``!Tag`` variants) and scalars; types it does not
know are left to Drake.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml


@dataclass
class Tagged:
    """A YAML node written with a ``!Tag``; keeps the tag so variants can be checked."""

    tag: str
    value: Any


class _TagKeepingLoader(yaml.SafeLoader):
    """SafeLoader that turns ``!Tag`` nodes into :class:`Tagged` instead of failing.

    It builds only plain data (dicts, lists, scalars), never arbitrary objects.
    """


def _construct_tagged(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Tagged:
    if isinstance(node, yaml.MappingNode):
        value: Any = loader.construct_mapping(node, deep=True)
    elif isinstance(node, yaml.SequenceNode):
        value = loader.construct_sequence(node, deep=True)
    else:
        value = loader.construct_scalar(node)
    return Tagged(tag=suffix, value=value)


_TagKeepingLoader.add_multi_constructor("!", _construct_tagged)


def load_raw(text: str) -> Any:
    """Parse YAML text into plain data, keeping ``!Tag`` annotations."""
    return yaml.load(text, Loader=_TagKeepingLoader)  # noqa: S506 - SafeLoader subclass


class SchemaMismatch(ValueError):
    """Raised with the dotted path of the first node that does not fit the schema."""

    def __init__(self, path: str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


def _struct_fields(cls: Any) -> dict[str, Any] | None:
    if dataclasses.is_dataclass(cls):
        hints = typing.get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls)}
    fields = getattr(cls, "__fields__", None)
    if isinstance(fields, tuple) and fields and hasattr(fields[0], "name"):
        return {f.name: f.type for f in fields}
    return None


def _type_name(schema: Any) -> str:
    return getattr(schema, "__name__", None) or str(schema).replace("typing.", "")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def check(schema: Any, value: Any, path: str = "") -> None:
    """Raise :class:`SchemaMismatch` where ``value`` cannot be loaded as ``schema``."""
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)

    if origin is typing.Union:
        members = [a for a in args if a is not type(None)]
        if value is None and type(None) in args:
            return
        if isinstance(value, Tagged):
            by_name = {getattr(m, "__name__", ""): m for m in members}
            if value.tag not in by_name:
                known = ", ".join(f"!{n}" for n in by_name if n)
                raise SchemaMismatch(path, f"unknown tag !{value.tag} (expected one of {known})")
            check(by_name[value.tag], value.value, path)
            return
        # Untagged: Drake picks the first alternative.
        check(members[0], value, path)
        return

    if isinstance(value, Tagged):
        # A tag on a non-variant field: accepted only if it names the field's own type.
        if value.tag != getattr(schema, "__name__", None):
            raise SchemaMismatch(path, f"unexpected tag !{value.tag} for a {_type_name(schema)}")
        value = value.value

    if origin in (list, typing.List, typing.Sequence) or schema in (list,):
        if not isinstance(value, list):
            raise SchemaMismatch(path, f"expected a list, got {type(value).__name__}")
        (item,) = args or (Any,)
        for i, element in enumerate(value):
            check(item, element, f"{path}[{i}]")
        return

    if origin in (dict, typing.Dict, typing.Mapping) or schema in (dict,):
        if not isinstance(value, dict):
            raise SchemaMismatch(path, f"expected a mapping, got {type(value).__name__}")
        item = args[1] if len(args) == 2 else Any
        for key, element in value.items():
            check(item, element, _join(path, str(key)))
        return

    fields = _struct_fields(schema)
    if fields is not None:
        if value is None:
            return
        if not isinstance(value, dict):
            raise SchemaMismatch(
                path, f"expected a mapping of {_type_name(schema)} fields, got {type(value).__name__}"
            )
        for key, element in value.items():
            if key not in fields:
                known = ", ".join(sorted(fields))
                raise SchemaMismatch(_join(path, str(key)), f"unknown field (known fields: {known})")
            check(fields[key], element, _join(path, str(key)))
        return

    _check_scalar(schema, value, path)


def _check_scalar(schema: Any, value: Any, path: str) -> None:
    if schema is bool:
        if not isinstance(value, bool):
            raise SchemaMismatch(path, f"expected true/false, got {value!r}")
    elif schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SchemaMismatch(path, f"expected an integer, got {value!r}")
    elif schema is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SchemaMismatch(path, f"expected a number, got {value!r}")
    elif schema is str:
        if not isinstance(value, str):
            raise SchemaMismatch(path, f"expected a string, got {value!r}")
    elif schema is np.ndarray:
        flat = value if isinstance(value, list) else [value]
        for element in flat:
            if isinstance(element, list):
                check(np.ndarray, element, path)
            elif isinstance(element, bool) or not isinstance(element, (int, float)):
                raise SchemaMismatch(path, f"expected numbers, got {element!r}")
    # Anything else (pydrake value types such as Rgba) is left to Drake's loader.
