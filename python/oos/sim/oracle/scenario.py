"""Reading the files the oracle needs: a scenario's YAML, its arm file and cell edge.

Deliberately minimal: `yaml.safe_load` and the few fields the rules use. A scenario the
executive's loader accepts is read here the same way; this reader does not re-validate
the file's schema, it refuses what it cannot use, naming the file and the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from oos import data
from oos.sim.oracle.world import ScenarioDocError

DEFAULT_EDGE = 0.40
"""The cell edge of a scenario without `edge:` (metres)."""


def read_yaml(path: str | Path, error: type[Exception]) -> Any:
    """The parsed YAML document at `path`; an `error` naming the file if it cannot be read
    or parsed (every input file of the simulator: scenarios, fault scripts, schedules)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise error(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise error(f"{path}: not valid YAML: {e}") from None


def read_scenario(path: str | Path) -> dict[str, Any]:
    """The scenario document at `path` (a mapping), or ScenarioDocError."""
    doc = read_yaml(path, ScenarioDocError)
    if not isinstance(doc, dict):
        raise ScenarioDocError(f"{path}: expected a mapping, got {type(doc).__name__}")
    return doc


def edge_of(doc: dict[str, Any], where: str) -> float:
    """The scenario's cell edge in metres."""
    edge = doc.get("edge", DEFAULT_EDGE)
    if isinstance(edge, bool) or not isinstance(edge, int | float) or edge <= 0:
        raise ScenarioDocError(f"{where}: scenario: edge: expected a positive length, got {edge!r}")
    return float(edge)


def arm_of(doc: dict[str, Any], where: str) -> Path:
    """The arm file `arm:` names (docs/domain.md#files): a packaged arm's name, else a path
    relative to the scenario's folder; the packaged default when absent."""
    raw = doc.get("arm")
    if raw is None:
        return data.packaged_arm(data.DEFAULT_ARM)
    if not isinstance(raw, str) or not raw:
        raise ScenarioDocError(f"{where}: scenario: arm: expected a name or a path, got {raw!r}")
    if "/" not in raw and not raw.endswith(".yaml"):
        if raw not in data.arm_names():
            raise ScenarioDocError(f"{where}: scenario: arm: unknown arm {raw!r}")
        return data.packaged_arm(raw)
    path = Path(raw)
    if not path.is_absolute():
        path = (Path(where).parent / path).resolve()
    if not path.is_file():
        raise ScenarioDocError(f"{where}: scenario: arm: no such file {raw!r} ({path})")
    return path
