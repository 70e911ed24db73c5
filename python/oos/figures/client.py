"""Pictures of the client: modules as cubes, before and after a run (PNG)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from oos import msgs
from oos.executive.world.geometry import payload_direction


def _draw(ax: Any, world: msgs.WorldSnapshot, highlight: set[str], title: str) -> None:
    for m in world.modules:
        x, y, z = m.cell
        colour = "tab:orange" if m.id in highlight else "tab:blue"
        if m.id == world.anchor:
            colour = "dimgrey"
        ax.bar3d(
            x - 0.45,
            y - 0.45,
            z - 0.45,
            0.9,
            0.9,
            0.9,
            color=colour,
            alpha=0.55,
            shade=True,
            edgecolor="k",
            linewidth=0.3,
        )
        ax.text(x, y, z + 0.55, m.id, ha="center", fontsize=7)
        for face, kind in m.payload.items():
            d = np.array(payload_direction(m.orientation, face), dtype=float)
            ax.quiver(x, y, z, *(0.9 * d), color="red", linewidth=1.5)
            ax.text(x + d[0], y + d[1], z + d[2], kind, color="red", fontsize=6)
    s = world.servicer
    base = np.array(s.cell, dtype=float) + 0.5 * np.array(s.offset)
    t = np.radians(45 * s.orientation)
    ax.scatter(*base, color="k", marker="^", s=60)
    ax.quiver(*base, 0, -np.sin(t), np.cos(t), color="k", linewidth=2)
    ax.set_title(title)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def draw_before_after(
    before: msgs.WorldSnapshot, after: msgs.WorldSnapshot, out: Path, caption: str = ""
) -> None:
    """Two 3D views side by side; modules whose place changed are orange, the anchor grey,
    payload faces red arrows, the servicer base a black arrow (its z axis)."""
    moved = {
        a.id
        for a, b in zip(after.modules, before.modules, strict=False)
        if a.id == b.id
        and (tuple(a.cell), tuple(a.orientation)) != (tuple(b.cell), tuple(b.orientation))
    }
    fig = plt.figure(figsize=(12, 5.5))
    for i, (world, title) in enumerate(((before, "before"), (after, "after"))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        _draw(ax, world, moved, title)
        cells = np.array([m.cell for m in before.modules + after.modules] + [before.servicer.cell])
        lo, hi = cells.min(axis=0) - 1, cells.max(axis=0) + 1
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
    if caption:
        fig.suptitle(caption)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
