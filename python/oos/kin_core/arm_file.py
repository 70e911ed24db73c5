"""Loading an arm description file (python/oos/data/arms/*.yaml) with full validation.

Every error names the file and the field (``lwr4.yaml: segments[2].lower: ...``), so that a
person can fix the file without reading code. The content hash keys the workspace cache: a
changed arm file never reads a stale model.

`stow` is the configuration the arm folds into before the servicer moves (degrees in the
file, radians in `ArmFile.stow`): within the joint limits, and free of the arm's own links and
the servicer body with nothing held (checked at load, so a bad stow names the file).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from oos.kin_core._core import (
    ArmDescription,
    ArmModel,
    BoxDescription,
    CollisionScene,
    InputError,
    JointPathChecker,
    SegmentDescription,
    ToolDescription,
)


class ArmFileError(ValueError):
    """An arm file that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class ArmFile:
    """A loaded arm: its model, where it came from, and the hash of its content."""

    path: Path
    model: ArmModel
    content_hash: str
    stow: NDArray[np.float64]
    """Joints (radians) of the stowed arm, folded over the servicer body."""


def _vector(raw: Any, field: str) -> NDArray[np.float64]:
    if not isinstance(raw, list) or len(raw) != 3:
        raise InputError(f"{field}: expected a list of 3 numbers, got {raw!r}")
    return np.array([_number(v, f"{field}[{i}]") for i, v in enumerate(raw)])


def _number(raw: Any, field: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float) or not math.isfinite(raw):
        raise InputError(f"{field}: expected a finite number, got {raw!r}")
    return float(raw)


def _mapping(raw: Any, field: str, required: set[str]) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise InputError(f"{field}: expected a mapping, got {type(raw).__name__}")
    missing = sorted(required - raw.keys())
    if missing:
        raise InputError(f"{field}.{missing[0]}: missing")
    unknown = sorted(set(raw) - required)
    if unknown:
        raise InputError(f"{field}.{unknown[0]}: unknown field")
    return raw


def _segment(raw: Any, field: str) -> SegmentDescription:
    m = _mapping(raw, field, {"name", "axis", "lower", "upper", "translation", "radius"})
    s = SegmentDescription()
    s.name = str(m["name"])
    s.axis = _vector(m["axis"], f"{field}.axis")
    s.lower = math.radians(_number(m["lower"], f"{field}.lower"))
    s.upper = math.radians(_number(m["upper"], f"{field}.upper"))
    s.translation = _vector(m["translation"], f"{field}.translation")
    s.radius = _number(m["radius"], f"{field}.radius")
    return s


def description_from_dict(raw: Any) -> ArmDescription:
    """Builds an ArmDescription (SI units) from the parsed YAML; raises InputError."""
    top = _mapping(raw, "arm", {"name", "segments", "tool", "servicer_body", "stow"})
    d = ArmDescription()
    d.name = str(top["name"])
    if not isinstance(top["segments"], list) or not top["segments"]:
        raise InputError("segments: expected a non-empty list")
    d.segments = [_segment(s, f"segments[{i}]") for i, s in enumerate(top["segments"])]
    tool_raw = _mapping(top["tool"], "tool", {"name", "translation", "radius"})
    tool = ToolDescription()
    tool.name = str(tool_raw["name"])
    tool.translation = _vector(tool_raw["translation"], "tool.translation")
    tool.radius = _number(tool_raw["radius"], "tool.radius")
    d.tool = tool
    body_raw = _mapping(top["servicer_body"], "servicer_body", {"size", "center"})
    body = BoxDescription()
    body.size = _vector(body_raw["size"], "servicer_body.size")
    body.center = _vector(body_raw["center"], "servicer_body.center")
    d.servicer_body = body
    return d


def stow_from_dict(raw: Any, model: ArmModel) -> NDArray[np.float64]:
    """The `stow` joints (radians) of the parsed YAML, checked against `model`: one number
    (degrees) per joint, within the limits, free of the arm's links and the servicer body
    with nothing held; raises InputError naming the field."""
    stow = raw["stow"]
    if not isinstance(stow, list) or len(stow) != model.dof:
        raise InputError(f"stow: expected a list of {model.dof} numbers (degrees), got {stow!r}")
    q = np.radians([_number(v, f"stow[{i}]") for i, v in enumerate(stow)])
    for i, (lo, hi) in enumerate(zip(model.lower, model.upper, strict=True)):
        if not lo - 1e-9 <= q[i] <= hi + 1e-9:
            raise InputError(
                f"stow[{i}]: {stow[i]} deg is outside the joint limits "
                f"[{math.degrees(lo):g}, {math.degrees(hi):g}]"
            )
    hit = JointPathChecker(model).check(CollisionScene(model), np.eye(4), np.array([q, q]))
    if not hit.ok:
        raise InputError(f"stow: the stowed arm collides with nothing held: {hit.description}")
    return q


def content_hash(raw: Any) -> str:
    """SHA-256 of the file's meaning (canonical JSON of the parsed YAML), not of its bytes."""
    return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()


def load_arm(path: str | Path) -> ArmFile:
    """Loads and validates an arm file; raises ArmFileError naming the file and field."""
    p = Path(path)
    try:
        raw = yaml.safe_load(p.read_text())
    except OSError as e:
        raise ArmFileError(f"{p}: cannot read: {e.strerror}") from e
    except yaml.YAMLError as e:
        raise ArmFileError(f"{p}: not valid YAML: {e}") from e
    try:
        model = ArmModel(description_from_dict(raw))
        stow = stow_from_dict(raw, model)
    except InputError as e:
        raise ArmFileError(f"{p}: {e}") from e
    return ArmFile(path=p, model=model, content_hash=content_hash(raw), stow=stow)
