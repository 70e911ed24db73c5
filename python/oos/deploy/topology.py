"""The picture of a deployment (`oos deploy check FILE --figure out.png`): hosts as boxes with
their nodes inside, each client joined to its router, routers joined to each other, and the
space links drawn through their link simulator with its schedule in words."""

from __future__ import annotations

from pathlib import Path

from oos.deploy.deployment import Deployment, Node

_COLOURS = {
    "router": "#1f77b4",
    "link": "#d62728",
    "executive": "#2ca02c",
    "arm": "#9467bd",
    "ground": "#8c564b",
    "recorder": "#7f7f7f",
}
_W, _H, _GAP = 3.2, 0.55, 0.25


def _label(dep: Deployment, n: Node) -> str:
    if n.kind in ("executive", "arm"):
        return f"{n.kind} {n.servicer}"
    if n.kind == "router":
        return f"router {n.name} :{n.port}" + (" (TLS)" if n.tls else "")
    if n.kind == "link":
        return f"link {n.name} :{n.port}"
    served = "all" if n.servicers is None else ", ".join(n.servicers)
    return f"{n.kind} ({served})"


def _schedule_text(n: Node) -> str:
    s = n.schedule
    if s is None:
        return "always up"
    gaps = [(a, b) for (_, a), (b, _) in zip(s.windows, s.windows[1:], strict=False)]
    parts = []
    if s.windows and s.windows[0][0] > 0:
        parts.append(f"down until {s.windows[0][0]:g} s")
    parts += [f"down {a:g}-{b:g} s" for a, b in gaps]
    if s.windows and s.windows[-1][1] < 1e8:
        parts.append(f"down from {s.windows[-1][1]:g} s")
    return "; ".join(parts) or "always up"


def draw_topology(dep: Deployment, out: Path) -> Path:
    """Writes the picture of `dep` to `out` (PNG) and returns it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    hosts = list(dep.hosts)
    ground = [h for h in hosts if any(n.kind in ("ground", "recorder") for n in dep.on(h))]
    others = [h for h in hosts if h not in ground]
    # ground hosts in a left column, the others in a right column
    if not (ground and others):
        ground, others = hosts[:1], hosts[1:]
    columns = [c for c in (ground, others) if c]
    pos: dict[str, tuple[float, float]] = {}
    boxes: list[tuple[str, float, float, float]] = []
    width = 0.0
    height = 0.0
    for ci, col in enumerate(columns):
        x = ci * (_W + 3.0)
        y = 0.0
        for h in col:
            nodes = dep.on(h)
            bh = len(nodes) * (_H + _GAP) + _GAP + 0.4
            boxes.append((h, x, y, bh))
            for i, n in enumerate(nodes):
                pos[n.name] = (x + 0.2, y + bh - 0.5 - i * (_H + _GAP) - _H)
            y += bh + 0.6
        width = max(width, x + _W + 0.4)
        height = max(height, y)
    fig, ax = plt.subplots(figsize=(max(6.0, width * 1.1), max(3.0, height * 0.9)))
    for h, x, y, bh in boxes:
        ax.add_patch(FancyBboxPatch((x, y), _W + 0.4, bh, boxstyle="round,pad=0.05",
                                    fc="#f4f4f4", ec="#333333", lw=1.2))  # fmt: skip
        ax.text(x + 0.1, y + bh - 0.22, h, fontsize=10, weight="bold", va="center")
    for n in dep.nodes:
        x, y = pos[n.name]
        ax.add_patch(FancyBboxPatch((x, y), _W, _H, boxstyle="round,pad=0.02",
                                    fc=_COLOURS[n.kind], ec="none", alpha=0.85))  # fmt: skip
        ax.text(x + _W / 2, y + _H / 2, _label(dep, n), color="white", fontsize=8,
                ha="center", va="center")  # fmt: skip

    def mid(name: str, side: str) -> tuple[float, float]:
        x, y = pos[name]
        return (x + (_W if side == "r" else 0.0), y + _H / 2)

    def join(a: str, b: str, style: str, colour: str, text: str = "") -> None:
        ax1, bx = pos[a][0], pos[b][0]
        pa = mid(a, "r" if ax1 < bx else "l") if abs(ax1 - bx) > 0.1 else mid(a, "l")
        pb = mid(b, "l" if ax1 < bx else "r") if abs(ax1 - bx) > 0.1 else mid(b, "l")
        rad = 0.0 if abs(ax1 - bx) > 0.1 else 0.5
        ax.annotate("", xy=pb, xytext=pa, arrowprops={"arrowstyle": "-", "ls": style,
                    "color": colour, "lw": 1.4, "connectionstyle": f"arc3,rad={rad}"})  # fmt: skip
        if text:
            ax.text((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2 + 0.12, text, fontsize=7,
                    color=colour, ha="center")  # fmt: skip

    for n in dep.nodes:
        if n.router is not None:
            join(n.name, n.router, ":", "#555555")
        for c in n.connect:
            far = dep.node(c)
            join(n.name, c, "-", _COLOURS["link" if far.kind == "link" else "router"])
        if n.kind == "link" and n.target is not None:
            join(n.name, n.target, "--", _COLOURS["link"], f"space link: {_schedule_text(n)}")
    ax.set_xlim(-0.3, width + 0.3)
    ax.set_ylim(-0.3, height + 0.1)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"deployment {dep.name}: {len(dep.hosts)} hosts, {len(dep.nodes)} nodes")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out
