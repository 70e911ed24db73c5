"""The canonical byte form: one spelling per value, and what the MAC covers."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from oos.security.canonical import canonical_bytes, mac_input, without_mac

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(), inner, max_size=4),
    max_leaves=20,
)


@given(json_values)
def test_canonical_bytes_are_ascii_and_a_fixed_point(value: object) -> None:
    data = canonical_bytes(value)
    assert data.isascii()
    assert json.loads(data) == value
    assert canonical_bytes(json.loads(data)) == data


def test_the_rules_by_example() -> None:
    assert canonical_bytes({"b": 1, "a": [1.0, 2]}) == b'{"a":[1.0,2],"b":1}'
    assert canonical_bytes({"sender": "Zoë 🛰"}) == b'{"sender":"Zo\\u00eb \\ud83d\\udef0"}'
    assert canonical_bytes(1700000000.25) == b"1700000000.25"
    assert canonical_bytes(1e-7) == b"1e-07"
    assert canonical_bytes(2**64 - 1) == b"18446744073709551615"
    assert canonical_bytes({"B": 0, "a": 0, "_": 0}) == b'{"B":0,"_":0,"a":0}'  # code points


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_and_infinity_have_no_canonical_form(bad: float) -> None:
    with pytest.raises(ValueError):
        canonical_bytes({"x": bad})


def test_the_mac_covers_spi_seq_namespace_but_not_the_mac() -> None:
    cmd: dict[str, Any] = {"kind": "abort", "auth": {"spi": 1, "seq": 2, "mac": "ab" * 32}}
    assert without_mac(cmd) == {"kind": "abort", "auth": {"spi": 1, "seq": 2}}
    assert cmd["auth"]["mac"] == "ab" * 32  # the input is not changed
    assert (
        mac_input(cmd, "oos/s1")
        == b'["oos.auth/1","oos/s1",{"auth":{"seq":2,"spi":1},"kind":"abort"}]'
    )
    assert mac_input(cmd, "oos/s1") != mac_input(cmd, "oos/s2")
