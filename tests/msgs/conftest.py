"""Shared helpers of the msgs tests, as fixtures (the suite runs in importlib mode, so test
modules cannot import each other): a decode-error assertion and a small JSON Schema check.

`schema_errors` validates an instance against the subset of JSON Schema (2020-12) that
`msgspec.json.schema` emits plus our extras. It is used when the `jsonschema` package is
not installed, so the tests need no extra dependency; an unknown keyword fails loudly
instead of being skipped, so the subset cannot silently shrink.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from oos.msgs import DecodeError, ReplyCode, decode

_IGNORED = {"$schema", "title", "description", "default", "discriminator", "$defs"}
_TYPES: dict[str, tuple[type, ...]] = {
    "object": (dict,),
    "array": (list,),
    "string": (str,),
    "integer": (int,),
    "number": (int, float),
    "boolean": (bool,),
    "null": (type(None),),
}


def assert_decode_error(data: bytes, type_: object, code: ReplyCode, field: str) -> DecodeError:
    """Decoding `data` fails with `code`, and both `field` and the message name the field."""
    with pytest.raises(DecodeError) as info:
        decode(data, type_)
    err = info.value
    assert err.code is code, f"expected {code}, got {err.code}: {err}"
    assert err.field == field, f"expected field {field}, got {err.field}: {err}"
    leaf = field.rsplit(".", 1)[-1].split("[", 1)[0]
    assert leaf in str(err), f"message does not name {leaf!r}: {err}"
    return err


def schema_errors(instance: Any, schema: dict[str, Any]) -> list[str]:
    """Every violation of `schema` by `instance` (empty: valid)."""
    try:
        import jsonschema  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        errors: list[str] = []
        _check(instance, schema, schema, "$", errors)
        return errors
    validator = jsonschema.Draft202012Validator(schema)
    return [f"{list(e.path)}: {e.message}" for e in validator.iter_errors(instance)]


def _is_type(value: Any, name: str) -> bool:
    if isinstance(value, bool) and name in ("integer", "number"):
        return False
    return isinstance(value, _TYPES[name])


def _check(x: Any, s: dict[str, Any], root: dict[str, Any], at: str, errors: list[str]) -> None:
    for key, want in s.items():
        if key in _IGNORED:
            continue
        if key == "$ref":
            assert want.startswith("#/$defs/"), want
            _check(x, root["$defs"][want.removeprefix("#/$defs/")], root, at, errors)
        elif key == "type":
            if not _is_type(x, want):
                errors.append(f"{at}: expected {want}, got {type(x).__name__}")
                return
        elif key == "enum":
            if x not in want:
                errors.append(f"{at}: {x!r} not in {want}")
        elif key == "const":
            if x != want:
                errors.append(f"{at}: {x!r} != {want!r}")
        elif key == "anyOf":
            branches: list[list[str]] = [[] for _ in want]
            for branch, sub in zip(branches, want, strict=True):
                _check(x, sub, root, at, branch)
            if all(branches):
                errors.append(f"{at}: matches no branch: {[b[0] for b in branches]}")
        else:
            _check_keyword(key, want, x, s, root, at, errors)


def _check_keyword(
    key: str, want: Any, x: Any, s: dict[str, Any], root: dict[str, Any], at: str, errors: list[str]
) -> None:
    if key == "properties" and isinstance(x, dict):
        for name, sub in want.items():
            if name in x:
                _check(x[name], sub, root, f"{at}.{name}", errors)
    elif key == "required" and isinstance(x, dict):
        errors.extend(f"{at}: missing {name}" for name in want if name not in x)
    elif key == "additionalProperties" and isinstance(x, dict):
        known = s.get("properties", {})
        for name, value in x.items():
            if name in known:
                continue
            if want is False:
                errors.append(f"{at}: unknown property {name}")
            elif isinstance(want, dict):
                _check(value, want, root, f"{at}.{name}", errors)
    elif key == "propertyNames" and isinstance(x, dict):
        for name in x:
            _check(name, want, root, f"{at}.<{name}>", errors)
    elif key == "items" and isinstance(x, list):
        start = len(s.get("prefixItems", []))
        for i, item in enumerate(x[start:], start):
            _check(item, want, root, f"{at}[{i}]", errors)
    elif key == "prefixItems" and isinstance(x, list):
        for i, (item, sub) in enumerate(zip(x, want, strict=False)):
            _check(item, sub, root, f"{at}[{i}]", errors)
    elif key in ("minItems", "minLength") and isinstance(x, list | str):
        if len(x) < want:
            errors.append(f"{at}: length {len(x)} < {want}")
    elif key in ("maxItems", "maxLength") and isinstance(x, list | str):
        if len(x) > want:
            errors.append(f"{at}: length {len(x)} > {want}")
    elif key == "minimum" and _is_type(x, "number"):
        if x < want:
            errors.append(f"{at}: {x} < {want}")
    elif key == "maximum" and _is_type(x, "number"):
        if x > want:
            errors.append(f"{at}: {x} > {want}")
    elif key == "multipleOf" and _is_type(x, "number"):
        if x % want:
            errors.append(f"{at}: {x} not a multiple of {want}")
    elif key not in _KNOWN:
        raise AssertionError(f"schema keyword {key!r} not supported by the test validator")


_KNOWN = {
    "properties",
    "required",
    "additionalProperties",
    "propertyNames",
    "items",
    "prefixItems",
    "minItems",
    "minLength",
    "maxItems",
    "maxLength",
    "minimum",
    "maximum",
    "multipleOf",
}


@pytest.fixture
def decode_fails() -> Callable[[bytes, object, ReplyCode, str], DecodeError]:
    """`assert_decode_error` as a fixture."""
    return assert_decode_error


@pytest.fixture
def check_schema() -> Callable[[Any, dict[str, Any]], list[str]]:
    """`schema_errors` as a fixture."""
    return schema_errors
