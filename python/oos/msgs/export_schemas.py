"""Export the JSON Schemas of the wire messages to `msgs/schemas/<name>.json`.

    python -m msgs.export_schemas            # rewrite the files
    python -m msgs.export_schemas --check    # exit 1 if any file is stale

The structs are the source of truth; the schemas are generated from them (msgspec) for
people who write a ground station or an arm driver in another language. Two things the
struct cannot tell msgspec are added here: `schema` is required on the wire (the struct
defaults it for Python callers) and must equal the struct's version (`const`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import msgspec

from oos.msgs import MESSAGE_TYPES
from oos.msgs.base import Message

__all__ = ["SCHEMA_DIR", "main", "render", "schemas", "write"]

SCHEMA_DIR = Path(__file__).parent / "schemas"
"""Where the exported schemas live, next to the package."""

_DRAFT = "https://json-schema.org/draft/2020-12/schema"


def _pin_versions(schema: dict[str, Any]) -> None:
    """Mark `schema` required and constant in every top-level message definition."""
    versions = {cls.__name__: cls.SCHEMA for cls in _message_classes(Message)}
    for name, definition in schema.get("$defs", {}).items():
        if name in versions and "schema" in definition.get("properties", {}):
            prop = definition["properties"]["schema"]
            prop["const"] = versions[name]
            definition["required"] = sorted({*definition.get("required", []), "schema"})


def _message_classes(root: type[Message]) -> list[type[Message]]:
    found = []
    for sub in root.__subclasses__():
        if sub.SCHEMA:
            found.append(sub)
        found.extend(_message_classes(sub))
    return found


def schemas() -> dict[str, dict[str, Any]]:
    """The JSON Schema of every top-level message type, by file name (without `.json`)."""
    out: dict[str, dict[str, Any]] = {}
    for name, type_ in MESSAGE_TYPES.items():
        schema = msgspec.json.schema(type_)
        _pin_versions(schema)
        out[name] = {"$schema": _DRAFT, "title": f"oos {name}", **schema}
    return out


def render(schema: dict[str, Any]) -> str:
    """Stable text of one schema (sorted keys, 2-space indent), so diffs are meaningful."""
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"


def write(directory: Path = SCHEMA_DIR) -> list[Path]:
    """Write every schema to `directory`; return the files written."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, schema in schemas().items():
        path = directory / f"{name}.json"
        path.write_text(render(schema), encoding="utf-8")
        paths.append(path)
    return paths


def stale(directory: Path = SCHEMA_DIR) -> list[str]:
    """Names whose file is missing or differs from what the structs generate now."""
    out = []
    for name, schema in schemas().items():
        path = directory / f"{name}.json"
        if not path.exists() or path.read_text(encoding="utf-8") != render(schema):
            out.append(name)
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: write the schemas, or with `--check` report stale ones (exit 1)."""
    parser = argparse.ArgumentParser(prog="python -m msgs.export_schemas", description=__doc__)
    parser.add_argument("--check", action="store_true", help="only check, exit 1 if stale")
    parser.add_argument("--dir", type=Path, default=SCHEMA_DIR, help="output directory")
    args = parser.parse_args(argv)
    if args.check:
        names = stale(args.dir)
        for name in names:
            print(f"stale: {args.dir / name}.json (run python -m msgs.export_schemas)")
        return 1 if names else 0
    for path in write(args.dir):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
