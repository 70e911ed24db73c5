"""Write scenario files, among them the paper's evaluation scenarios (section 7, Fig. 6).

`stack_scenario(n, k, reverse)`: a straight stack M0..M{n-1} along +x, anchored at M0 (the
x = 0 end). The k modules at the far end are moved, in the order they are taken (M{n-1}
first), to the cells beyond the anchor, -1, -2, ..., -k. Forward: M{n-1} -> -1, M{n-2} ->
-2, ... (pick and place alternate). `reverse=True` inverts the placement order (M{n-1} ->
-k, ..., M{n-k} -> -1), which forces temporary places (paper Table 2). The servicer starts
beside the anchor, two cells off the stack in -y.

`exchange_scenario()`: the paper's Fig. 4: a 3 x 3 plate whose centre module M4 is replaced
by the spare S1 docked at the plate's edge; M4 goes to a parking cell. M4 has only two free
sides, so a neighbour must first be moved away (and is put back afterwards).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from oos.data import DEFAULT_ARM


def stack_scenario(blocks: int, move: int, reverse: bool = False) -> dict[str, Any]:
    """Scenario document of the paper's stack experiment; needs 1 <= move < blocks."""
    if blocks < 2 or not 1 <= move < blocks:
        raise ValueError(f"need blocks >= 2 and 1 <= move < blocks, got {blocks}, {move}")
    taken = [blocks - 1 - i for i in range(move)]
    targets = [-(i + 1) for i in range(move)]
    if reverse:
        targets.reverse()
    name = f"stack-{blocks}-move-{move}" + ("-reversed" if reverse else "")
    return {
        "name": name,
        "edge": 0.40,
        "arm": DEFAULT_ARM,
        "modules": [
            {"id": f"M{i}", "cell": [i, 0, 0], "orientation": [0, 0, 0]} for i in range(blocks)
        ],
        "locks": "all",
        "anchor": "M0",
        "servicer": {"cell": [0, -2, 0], "offset": [0, 0, 0], "orientation": 0},
        "goal": [
            {"module": f"M{m}", "cell": [x, 0, 0], "orientation": [0, 0, 0]}
            for m, x in zip(taken, targets, strict=True)
        ],
    }


def exchange_scenario() -> dict[str, Any]:
    """The Fig. 4-like exchange: replace plate centre M4 with spare S1, park M4."""
    modules: list[dict[str, Any]] = []
    for j in range(3):
        for i in range(3):
            modules.append({"id": f"M{3 * j + i}", "cell": [i, j, 0], "orientation": [0, 0, 0]})
    modules[2]["payload"] = {"-z": "camera"}
    modules[8]["payload"] = {"+z": "antenna"}
    modules.append({"id": "S1", "cell": [3, 1, 0], "orientation": [0, 0, 0]})
    return {
        "name": "exchange-plate-3x3",
        "edge": 0.40,
        "arm": DEFAULT_ARM,
        "modules": modules,
        "locks": "all",
        "anchor": "M0",
        "servicer": {"cell": [1, 1, 2], "offset": [0, 0, 0], "orientation": 0},
        "goal": [
            {"module": "M4", "cell": [1, -1, 0], "orientation": [0, 0, 0]},
            {"module": "S1", "cell": [1, 1, 0], "orientation": [0, 0, 0]},
        ],
    }


def _flow(v: Any) -> str:
    """One-line YAML (flow style) for a small value; JSON-compatible, so YAML reads it."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_flow(k)}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    if isinstance(v, str):
        return f'"{v}"' if not v.replace("-", "").replace("_", "").isalnum() else v
    return repr(v)


def scenario_yaml(doc: dict[str, Any]) -> str:
    """The document as readable YAML: one line per module, lock and goal."""
    lines = [f"# oos scenario {doc['name']}"]
    for key in ("name", "edge", "arm"):
        if key in doc:
            lines.append(f"{key}: {_flow(doc[key])}")
    lines.append("modules:")
    lines += [f"  - {_flow(m)}" for m in doc["modules"]]
    if isinstance(doc.get("locks", "all"), str):
        lines.append(f"locks: {doc.get('locks', 'all')}")
    else:
        lines.append("locks:")
        lines += [f"  - {_flow(pair)}" for pair in doc["locks"]]
    lines.append(f"anchor: {doc['anchor']}")
    lines.append(f"servicer: {_flow(doc['servicer'])}")
    lines.append("goal:")
    lines += [f"  - {_flow(g)}" for g in doc["goal"]]
    return "\n".join(lines) + "\n"


def write_scenario(doc: dict[str, Any], path: str | Path) -> Path:
    """Write `doc` as YAML to `path` (parent directories created); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(scenario_yaml(doc), encoding="utf-8")
    return p
