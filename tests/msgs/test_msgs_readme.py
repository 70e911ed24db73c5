"""The JSON examples in msgs/README.md are valid messages (documentation cannot drift)."""

from __future__ import annotations

import json
import re
import typing
from importlib.resources import files
from pathlib import Path

import msgspec

from oos.msgs import MESSAGE_TYPES, ReplyCode, decode, keys
from oos.msgs.tc import TC_SCHEMA_UNSIGNED

README = Path(str(files("oos.msgs") / "README.md"))
BLOCK = re.compile(r"```json\n(.*?)```", re.DOTALL)


def _type_by_schema() -> dict[str, object]:
    """schema version -> decodable type (a union's members share one version)."""
    out: dict[str, object] = {}
    for type_ in MESSAGE_TYPES.values():
        first: typing.Any = type_ if isinstance(type_, type) else typing.get_args(type_)[0]
        out[first.SCHEMA] = type_
    out[TC_SCHEMA_UNSIGNED] = MESSAGE_TYPES["tc"]  # the unsigned telecommand, for --insecure
    return out


def test_every_json_block_decodes() -> None:
    blocks = BLOCK.findall(README.read_text(encoding="utf-8"))
    assert len(blocks) >= 12
    types = _type_by_schema()
    seen = set()
    for block in blocks:
        version = json.loads(block)["schema"]
        msg = decode(block.encode(), types[version])
        seen.add(version)
        assert isinstance(msg, msgspec.Struct)
    assert seen >= set(types) - {TC_SCHEMA_UNSIGNED}, (
        f"README lacks an example of {set(types) - seen}"
    )


def test_tables_list_every_code_and_key() -> None:
    text = README.read_text(encoding="utf-8")
    for code in ReplyCode:
        assert f"| `{code}` |" in text
    for fn in (keys.tc, keys.tm_status, keys.tm_plan, keys.tm_event, keys.tm_world):
        assert f"(`{fn.__name__}`)" in text
    for arm_fn in (keys.arm_cmd, keys.arm_feedback, keys.arm_state, keys.alive):
        assert f"(`{arm_fn.__name__}`)" in text
