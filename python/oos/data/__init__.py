"""The files oos ships: arm descriptions and example scenarios.

They are package data, found through `importlib.resources` wherever oos is installed (an
editable checkout or a wheel), never by walking up from a source file.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

ARMS = Path(str(files(__package__) / "arms"))
"""The packaged arm descriptions, `<name>.yaml` each."""

SCENARIOS = Path(str(files(__package__) / "scenarios"))
"""The packaged example scenarios, `<name>.yaml` each."""

DEFAULT_ARM = "lwr4"
"""The arm a scenario without `arm:` uses (the paper's KUKA LWR 4+)."""


def arm_names() -> list[str]:
    """The names of the packaged arms, sorted."""
    return sorted(p.stem for p in ARMS.glob("*.yaml"))


def packaged_arm(name: str) -> Path:
    """The file of the packaged arm `name` (e.g. `lwr4`); ValueError naming the choices."""
    path = ARMS / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"no packaged arm {name!r}; packaged arms: {', '.join(arm_names())}")
    return path
