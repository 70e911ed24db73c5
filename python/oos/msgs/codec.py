"""JSON encoding and validating decoding of wire messages.

    >>> from oos.msgs import Pause, decode_tc, encode
    >>> data = encode(Pause(id="c-17"))
    >>> data
    b'{"kind":"pause","schema":"oos.tc/2","id":"c-17","sender":null,"auth":null}'
    >>> decode_tc(data) == Pause(id="c-17")
    True

Every failure to decode raises one exception type, `DecodeError`, whose `code` is the
`ReplyCode` to answer with (FORMAT_ERROR or VALIDATION_ERROR) and whose `field` is the
JSON path of the offending value, so a queryable handler is `except DecodeError as e:
reply Ack(id=e.id, code=e.code, message=str(e))`. (`e.id` is the request's `id` when
it could still be read, so the sender can match the refusal to its command.)

Encoder and decoders are msgspec instances built once (a decoder per target type, cached),
because the executive decodes every feedback and status on the hot path.

Before any decoding, the payload's size is checked against its message type's limit
(`MAX_BYTES`, VALIDATION_ERROR) and its nesting against `MAX_DEPTH` (FORMAT_ERROR), so a huge
or deeply nested payload costs a length check and one scan, never a decode
(msgs/README.md, "Size limits").
"""

from __future__ import annotations

import functools
import re
import typing
from typing import Any, TypeVar, overload

import msgspec

from oos.msgs.base import Message
from oos.msgs.codes import ReplyCode
from oos.msgs.tc import Telecommand
from oos.msgs.validate import MAX_ID_LENGTH, FieldError

__all__ = ["DEFAULT_MAX_BYTES", "MAX_BYTES", "MAX_DEPTH", "DecodeError", "decode", "decode_tc",
           "encode"]  # fmt: skip

KIB = 1024
MAX_BYTES: dict[str, int] = {
    "oos.tc/2": 64 * KIB,
    "oos.query/1": 1 * KIB,
    "oos.ack/1": 16 * KIB,
    "oos.arm.cmd/2": 16 * KIB,
    "oos.arm.feedback/1": 8 * KIB,
    "oos.arm.stop/2": 1 * KIB,
    "oos.arm.state_request/2": 1 * KIB,
    "oos.arm.state/1": 1024 * KIB,
    "oos.tm.status/1": 16 * KIB,
    "oos.tm.event/1": 8 * KIB,
    "oos.tm.world/1": 1024 * KIB,
    "oos.plan/1": 4096 * KIB,
    "oos.plan/2": 4096 * KIB,
}
"""Largest payload accepted per schema (bytes of JSON), checked before decoding."""
DEFAULT_MAX_BYTES = 1024 * KIB
"""The limit for a schema not in MAX_BYTES."""
MAX_DEPTH = 32
"""Deepest nesting of JSON arrays and objects accepted (the contract needs 6)."""
_TOKENS = re.compile(rb'"(?:[^"\\]|\\.)*"|[\[\]{}]')

M = TypeVar("M", bound=Message)

_ENCODER = msgspec.json.Encoder()
_AT = re.compile(r"^(?P<text>.*?)(?: - at `(?P<path>\$[^`]*)`)?$", re.DOTALL)
_NAMED = re.compile(r"(?:unknown|missing required) field `(?P<name>[^`]+)`")


class DecodeError(ValueError):
    """A payload is not a valid message. `code` is the reply code to answer with; `field`
    is the JSON path of the bad value (`$` for the whole payload); `detail` the reason;
    `id` the top-level `id` of the payload if it was readable (for the `Ack`), else None."""

    def __init__(self, code: ReplyCode, field: str, detail: str, id: str | None = None) -> None:
        detail, field = _cut(detail), _cut(field, 100)  # they echo the sender's values
        super().__init__(f"{code}: {detail} (at {field})")
        self.code = code
        self.field = field
        self.detail = detail
        self.id = id


MAX_DETAIL = 400
"""Longest reason a DecodeError gives: it goes back in an `Ack` (16 KiB at most), and it
may quote a value or a field name of the sender's, of any length."""


def _cut(text: str, limit: int = MAX_DETAIL) -> str:
    """`text`, or its first `limit` characters and how long it was."""
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


class _Header(msgspec.Struct):
    """The fields read apart from the full decode, whatever their type: `schema` to tell a
    missing version from the default one, `id` to echo in the refusal of a bad request."""

    schema: Any = None
    id: Any = None


def _request_id(data: bytes | bytearray | memoryview) -> str | None:
    """The `id` of a payload that failed to decode, if it is a usable id, else None."""
    try:
        found = _HEADER.decode(data).id
    except (msgspec.MsgspecError, RecursionError):
        return None
    if isinstance(found, str) and found and found == found.strip() and len(found) <= MAX_ID_LENGTH:
        return found
    return None


_HEADER = msgspec.json.Decoder(_Header)


def encode(msg: Message) -> bytes:
    """JSON bytes of one message (compact, UTF-8, fields in declaration order)."""
    return _ENCODER.encode(msg)


@functools.cache
def _decoder(type_: Any) -> msgspec.json.Decoder[Any]:
    return msgspec.json.Decoder(type_)


@functools.cache
def _limit(type_: Any) -> tuple[int, str]:
    """The byte limit of a message type (of a union: its largest member's) and its name."""
    members = typing.get_args(type_) or (type_,)
    schemas = [getattr(m, "SCHEMA", "") for m in members]
    limit = max(MAX_BYTES.get(s, DEFAULT_MAX_BYTES) for s in schemas)
    return limit, " | ".join(sorted(set(schemas))) or "message"


def _too_deep(data: bytes) -> bool:
    """Arrays and objects nested deeper than MAX_DEPTH (strings skipped whole)."""
    if data.count(b"[") + data.count(b"{") <= MAX_DEPTH:
        return False
    depth = 0
    for m in _TOKENS.finditer(data):
        c = m.group()[0]
        if c in b"[{":
            depth += 1
            if depth > MAX_DEPTH:
                return True
        elif c in b"]}":
            depth -= 1
    return False


def _check_bounds(data: bytes | bytearray | memoryview, type_: object) -> bytes:
    """The payload as bytes, if within its type's size limit and MAX_DEPTH; else raises."""
    raw = bytes(data)
    limit, name = _limit(type_)
    if len(raw) > limit:
        raise DecodeError(
            ReplyCode.VALIDATION_ERROR, "$",
            f"payload of {len(raw)} bytes is over the limit of {limit} bytes for {name}",
        )  # fmt: skip
    if _too_deep(raw):
        raise DecodeError(ReplyCode.FORMAT_ERROR, "$", f"nested deeper than {MAX_DEPTH} levels")
    return raw


@overload
def decode(data: bytes | bytearray | memoryview, type_: type[M]) -> M: ...
@overload
def decode(data: bytes | bytearray | memoryview, type_: object) -> Any: ...
def decode(data: bytes | bytearray | memoryview, type_: object) -> Any:
    """Decode and validate JSON `data` as a message of `type_` (a `Message` subclass, or a
    union such as `Telecommand`; prefer `decode_tc` for that, it is typed).

    Raises `DecodeError` with FORMAT_ERROR (not JSON, wrong type, unknown or missing field,
    unknown tag, nested deeper than MAX_DEPTH) or VALIDATION_ERROR (a value out of range,
    unknown schema version, a payload over its MAX_BYTES).
    """
    data = _check_bounds(data, type_)
    try:
        msg = _decoder(type_).decode(data)
    except msgspec.ValidationError as exc:
        raise _translate(exc, _request_id(data)) from exc
    except msgspec.DecodeError as exc:
        raise DecodeError(ReplyCode.FORMAT_ERROR, "$", f"malformed JSON: {exc}") from exc
    # Struct defaults make `schema` optional to Python callers; on the wire it is not.
    if _HEADER.decode(data).schema is None:
        raise DecodeError(
            ReplyCode.FORMAT_ERROR, "$.schema", "missing required field `schema`", _request_id(data)
        )
    return msg


def decode_tc(data: bytes | bytearray | memoryview) -> Telecommand:
    """Decode a `<ns>/tc` payload: a `Goal`, `Pause`, `Resume` or `Abort`."""
    msg: Telecommand = decode(data, Telecommand)
    return msg


def _translate(exc: msgspec.ValidationError, id: str | None) -> DecodeError:
    """Map msgspec's error to our code and a JSON path that ends at the offending field."""
    match = _AT.match(str(exc))
    assert match is not None  # the pattern matches any string
    text, path = match["text"], match["path"] or "$"
    cause = exc.__cause__
    if isinstance(cause, FieldError):
        return DecodeError(ReplyCode.VALIDATION_ERROR, f"{path}.{cause.field}", str(cause), id)
    named = _NAMED.search(text)
    if named:
        path = f"{path}.{named['name']}"
    return DecodeError(ReplyCode.FORMAT_ERROR, path, text, id)
