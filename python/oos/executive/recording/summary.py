"""`oos replay --summary`: a recording as a timeline (goals, plans, replans and their causes,
operators with durations, link windows), printed and drawn to a PNG."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from oos.executive.recording.mcap_log import read_all

STATE_COLOURS = {"idle": "lightgrey", "planning": "khaki", "executing": "tab:green",
                 "waiting_link": "tab:orange", "holding_safe": "tab:red", "paused": "tab:blue",
                 "done": "darkgreen", "aborted": "black"}  # fmt: skip


def summarise(path: Path, png: Path) -> list[str]:
    """The timeline as lines of text; also writes `png`."""
    records, truncated = read_all(path)
    if not records:
        return [f"{path}: no messages" + (f" ({truncated})" if truncated else "")]
    t0 = records[0].log_time / 1e9
    lines: list[str] = []
    states: list[tuple[float, str]] = []
    ops: dict[str, dict[str, Any]] = {}
    events: list[tuple[float, str, str]] = []
    for r in records:
        t = r.log_time / 1e9 - t0
        data: Any = json.loads(r.data)
        if r.topic.endswith("tm/status"):
            if not states or states[-1][1] != data["state"]:
                states.append((t, data["state"]))
        elif r.topic.endswith("tm/event"):
            events.append((t, data["kind"], data["message"]))
        elif r.topic.endswith("/cmd"):
            ops[data["id"]] = {"start": t, "op": data["step"]["op"], "end": None, "status": "sent"}
        elif r.topic == "exec/in/feedback" and data["id"] in ops and data["status"] != "running":
            ops[data["id"]].update(end=t, status=data["status"])
    lines.append(
        f"{path}: {len(records)} messages over {records[-1].log_time / 1e9 - t0:.1f} s"
        + (f"; {truncated}" if truncated else "")
    )
    for t, kind, message in events:
        if kind not in ("step_started", "step_succeeded"):
            lines.append(f"  {t:8.2f} s  {kind:<20} {message}")
    done = [o for o in ops.values() if o["end"] is not None]
    lines.append(
        f"  operators: {len(ops)} sent, {sum(o['status'] == 'succeeded' for o in done)} succeeded, "
        f"{sum(o['status'] == 'failed' for o in done)} failed"
    )
    for op in sorted({o["op"] for o in done}):
        d = [o["end"] - o["start"] for o in done if o["op"] == op]
        lines.append(f"    {op:<18} {len(d):>3} x, mean {sum(d) / len(d):.2f} s")
    _draw(png, states, ops, events, records[-1].log_time / 1e9 - t0)
    return lines


def _draw(
    png: Path,
    states: list[tuple[float, str]],
    ops: dict[str, dict[str, Any]],
    events: list[tuple[float, str, str]],
    end: float,
) -> None:
    fig, ax = plt.subplots(figsize=(12, 4))
    for i, (t, s) in enumerate(states):
        t1 = states[i + 1][0] if i + 1 < len(states) else end
        ax.barh(2, t1 - t, left=t, color=STATE_COLOURS.get(s, "grey"), edgecolor="k", linewidth=0.3)
        ax.text(t, 2.45, s, fontsize=7)
    for o in ops.values():
        t1 = o["end"] if o["end"] is not None else end
        colour = {"succeeded": "tab:green", "failed": "tab:red"}.get(o["status"], "grey")
        ax.barh(1, t1 - o["start"], left=o["start"], color=colour, edgecolor="k", linewidth=0.3)
    marks = {
        "link_lost": ("v", "tab:red"),
        "link_restored": ("^", "tab:green"),
        "replan": ("D", "tab:purple"),
        "step_failed": ("x", "tab:red"),
        "plan_ready": ("o", "tab:blue"),
    }
    for t, kind, _message in events:
        if kind in marks:
            m, c = marks[kind]
            ax.scatter(t, 0, marker=m, color=c, s=60, label=kind)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=False))
    ax.legend(unique.values(), unique.keys(), loc="upper right", fontsize=7)
    ax.set_yticks([0, 1, 2], ["events", "operators", "executive state"])
    ax.set_xlabel("time since the start of the recording (s)")
    ax.set_ylim(-0.6, 2.8)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
