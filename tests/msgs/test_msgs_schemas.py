"""The JSON Schemas in msgs/schemas/ are current and agree with the decoder."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from oos.msgs import MESSAGE_TYPES, encode, export_schemas
from oos.msgs.examples import examples

CheckSchema = Callable[[Any, dict[str, Any]], list[str]]


def test_schema_files_are_not_stale() -> None:
    stale = export_schemas.stale()
    assert not stale, f"regenerate with `python -m msgs.export_schemas`: {stale}"
    on_disk = {p.stem for p in export_schemas.SCHEMA_DIR.glob("*.json")}
    assert on_disk == set(MESSAGE_TYPES), "a schema file has no message type, or is missing"


def test_check_flag_reports_stale_files(tmp_path: Path) -> None:
    assert export_schemas.main(["--check", "--dir", str(tmp_path)]) == 1
    assert export_schemas.main(["--dir", str(tmp_path)]) == 0
    assert export_schemas.main(["--check", "--dir", str(tmp_path)]) == 0
    (tmp_path / "tc.json").write_text("{}\n", encoding="utf-8")
    assert export_schemas.stale(tmp_path) == ["tc"]


def test_schema_is_required_and_pinned() -> None:
    for name, schema in export_schemas.schemas().items():
        for title, definition in schema["$defs"].items():
            if "schema" in definition.get("properties", {}):
                assert "schema" in definition["required"], (name, title)
                assert definition["properties"]["schema"]["const"].startswith("oos.")


EXAMPLES = [(name, msg) for name, msgs in examples().items() for msg in msgs]


@pytest.mark.parametrize(("name", "msg"), EXAMPLES, ids=[n for n, _ in EXAMPLES])
def test_examples_validate_against_their_schema(
    name: str, msg: object, check_schema: CheckSchema
) -> None:
    schema = json.loads((export_schemas.SCHEMA_DIR / f"{name}.json").read_text("utf-8"))
    assert check_schema(json.loads(encode(msg)), schema) == []  # type: ignore[arg-type]


# What the schema must reject too, so that it documents the decoder's rules.
BAD: list[tuple[str, int, str, object]] = [
    ("tc", 0, "placements.0.orientation", [0, 45, 0]),
    ("tc", 0, "placements.0.cell", [0, 0]),
    ("tc", 0, "placements", []),
    ("tc", 1, "id", ""),
    ("tc", 1, "schema", "oos.tc/3"),
    ("tc", 1, "kind", "launch"),
    ("tc", 1, "extra", 1),
    ("arm_feedback", 0, "progress", 1.5),
    ("arm_feedback", 0, "status", "runing"),
    ("arm_cmd", 1, "step.face", "+w"),
    ("arm_cmd", 0, "step.pose.offset", [0, 2, 0]),
    ("tm_status", 0, "seq", -1),
    ("tm_world", 0, "world.modules.1.payload", {"top": "antenna"}),
]


@pytest.mark.parametrize(("name", "index", "path", "value"), BAD, ids=[b[2] for b in BAD])
def test_schema_rejects_what_the_decoder_rejects(
    name: str, index: int, path: str, value: object, check_schema: CheckSchema
) -> None:
    doc = json.loads(encode(examples()[name][index]))
    *parents, last = path.split(".")
    node: Any = doc
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[last] = value
    schema = export_schemas.schemas()[name]
    assert check_schema(doc, schema) != []


def test_schema_without_version_is_rejected(check_schema: CheckSchema) -> None:
    doc = json.loads(encode(examples()["tm_status"][0]))
    del doc["schema"]
    assert check_schema(doc, export_schemas.schemas()["tm_status"]) != []
