"""The reply-code table is exactly msgs/README.md's, and reads as words on the wire."""

from __future__ import annotations

import ast
import inspect

import msgspec

from oos.msgs import ReplyCode
from oos.msgs import codes as codes_module

CONTRACT_CODES = [
    "OK",
    "FORMAT_ERROR",
    "VALIDATION_ERROR",
    "UNAUTHENTICATED",
    "FORBIDDEN",
    "REPLAYED",
    "BUSY",
    "INFEASIBLE",
    "EXECUTION_ERROR",
    "TIMEOUT",
]


def test_exactly_the_design_codes_in_order() -> None:
    assert [c.name for c in ReplyCode] == CONTRACT_CODES


def test_values_equal_names_and_encode_as_words() -> None:
    for code in ReplyCode:
        assert code.value == code.name
        assert msgspec.json.encode(code) == f'"{code.name}"'.encode()


def test_every_code_is_documented() -> None:
    """Each member is followed by a docstring (a bare string statement) in the source."""
    tree = ast.parse(inspect.getsource(codes_module))
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "ReplyCode")
    documented = set()
    for stmt, following in zip(cls.body, cls.body[1:], strict=False):
        if isinstance(stmt, ast.Assign) and isinstance(following, ast.Expr):
            documented.add(stmt.targets[0].id)  # type: ignore[attr-defined]
    assert documented == set(CONTRACT_CODES)
