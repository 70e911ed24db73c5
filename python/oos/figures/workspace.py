"""The workspace picture (like the paper's Fig. 2): forward model and inverse model views."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from oos.kin_core import WorkspaceModel
from oos.kin_core.workspace import FACES, offset_vector


def _forward_cells(model: WorkspaceModel, kind: int) -> tuple[np.ndarray, np.ndarray]:
    """Cells (N, 3) with a non-zero reachability index and the index (share of faces, 0..1)."""
    r = model.radius
    cells, index = [], []
    for dz in range(-r, r + 1):
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                n = sum(model.quality(kind, (dx, dy, dz), f) >= 0 for f in range(6))
                if n:
                    cells.append((dx, dy, dz))
                    index.append(n / 6)
    return np.array(cells, dtype=float), np.array(index)


def _inverse_cells(model: WorkspaceModel, face: int) -> tuple[np.ndarray, np.ndarray]:
    """Base cells (N, 3) from which some pose kind reaches `face` of the module at the origin,
    with the share of the 64 pose kinds that do."""
    counts: dict[tuple[int, int, int], int] = {}
    for (cell, _offset, _orientation), _quality in model.poses_reaching((0, 0, 0), face):
        counts[cell] = counts.get(cell, 0) + 1
    keys = sorted(counts)
    return np.array(keys, dtype=float), np.array([counts[k] / 64 for k in keys])


def draw_workspace(
    model: WorkspaceModel, offset: int, orientation: int, face: int, out: Path
) -> None:
    """Writes a two-panel PNG: reachability index per cell from one servicer pose class, and
    the servicer base cells that reach one face of a module at the origin."""
    kind = 8 * offset + orientation
    fig = plt.figure(figsize=(13, 6))
    cmap = plt.get_cmap("RdYlBu")  # red: low, blue: high (the paper's colours)

    ax = fig.add_subplot(1, 2, 1, projection="3d")
    cells, index = _forward_cells(model, kind)
    base = 0.5 * np.array(offset_vector(offset), dtype=float)
    if len(cells):
        sc = ax.scatter(*cells.T, c=index, cmap=cmap, vmin=0, vmax=1, s=40 + 120 * index, alpha=0.8)
        fig.colorbar(sc, ax=ax, shrink=0.6, label="reachability index (share of 6 faces)")
    tilt = np.radians(45 * orientation)
    z_axis = np.array([0.0, -np.sin(tilt), np.cos(tilt)])
    ax.quiver(*base, *(1.5 * z_axis), color="k", linewidth=2)
    ax.scatter(*base, color="k", marker="^", s=120, label="arm base (z axis arrow)")
    ax.set_title(
        f"forward model: offset {offset} {offset_vector(offset)}, orientation {orientation}\n"
        f"{len(cells)} cells reachable, {model.edge} m cells"
    )
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.set_zlabel("z (cells)")
    ax.legend(loc="lower left")

    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    cells2, share = _inverse_cells(model, face)
    if len(cells2):
        sc2 = ax2.scatter(
            *cells2.T, c=share, cmap=cmap, vmin=0, vmax=share.max(), s=30 + 200 * share, alpha=0.8
        )
        fig.colorbar(sc2, ax=ax2, shrink=0.6, label="share of the 64 pose kinds reaching it")
    ax2.bar3d(-0.5, -0.5, -0.5, 1, 1, 1, color="grey", alpha=0.4)
    d = np.array(
        [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)][face], dtype=float
    )
    ax2.quiver(*(0.5 * d), *d, color="r", linewidth=2)
    ax2.set_title(
        f"inverse model: servicer base cells that grasp face {FACES[face]}\n"
        f"of the module at the origin (grey); {len(cells2)} cells"
    )
    ax2.set_xlabel("x (cells)")
    ax2.set_ylabel("y (cells)")
    ax2.set_zlabel("z (cells)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
