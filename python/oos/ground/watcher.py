"""The executive's telemetry as a ground station sees it: in `seq` order, without repeats.

`GroundWatcher` takes every `tm/*` sample and keeps the latest status, the events, plans and
world telemetry; `follow` feeds it from a subscription and draws the goal's progress. The
executive buffers telemetry while no `ground` liveliness token exists and delivers it when
one appears, so whoever follows must hold that token (and subscribe before declaring it):
`oos ground watch` and `oos demo` do.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection
from dataclasses import dataclass, field

import zenoh
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from oos import msgs
from oos.msgs.plan import describe_step

FINAL = {msgs.ExecState.DONE, msgs.ExecState.ABORTED, msgs.ExecState.HOLDING_SAFE}
_TYPES: dict[str, type] = {
    "status": msgs.Status,
    "plan": msgs.Plan,
    "event": msgs.Event,
    "world": msgs.WorldTelemetry,
}


@dataclass
class GroundWatcher:
    """Collects the executive's telemetry in `seq` order, without repeats."""

    seen: set[int] = field(default_factory=set)
    status: msgs.Status | None = None
    events: list[msgs.Event] = field(default_factory=list)
    plans: list[msgs.Plan] = field(default_factory=list)
    worlds: list[msgs.WorldTelemetry] = field(default_factory=list)
    repeats: int = 0
    received: int = 0

    def take(
        self, key: str, payload: bytes
    ) -> msgs.Status | msgs.Plan | msgs.Event | msgs.WorldTelemetry | None:
        """Decodes one sample; None for a repeat or something not ours."""
        kind = key.rsplit("/", 1)[-1]
        if kind not in _TYPES:
            return None
        msg: msgs.Status | msgs.Plan | msgs.Event | msgs.WorldTelemetry = msgs.decode(
            payload, _TYPES[kind]
        )
        seq = msg.seq if msg.seq is not None else -1
        self.received += 1
        if seq in self.seen:
            self.repeats += 1
            return None
        self.seen.add(seq)
        if isinstance(msg, msgs.Status):
            if self.status is None or msg.seq > self.status.seq:
                self.status = msg
        elif isinstance(msg, msgs.Event):
            self.events.append(msg)
        elif isinstance(msg, msgs.Plan):
            self.plans.append(msg)
        else:
            self.worlds.append(msg)
        return msg

    def gaps(self) -> list[int]:
        """Sequence numbers missing between the first and the last seen."""
        return missing_seqs(self.seen)

    def finished(self) -> bool:
        return (
            self.status is not None
            and self.status.state in FINAL
            and self.status.goal_id is not None
        )


QUIET_EVENTS = ("step_started", "step_succeeded")


def missing_seqs(seen: Collection[int]) -> list[int]:
    """The telemetry sequence numbers missing between the lowest and the highest of `seen`."""
    if not seen:
        return []
    return [s for s in range(min(seen), max(seen) + 1) if s not in seen]


def follow(
    sub: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]],
    watcher: GroundWatcher,
    console: Console,
    timeout: float,
    until_done: bool = True,
    quiet: tuple[str, ...] = (),
    on_sample: Callable[[str, bytes], None] | None = None,
) -> bool:
    """Feeds `watcher` from `sub`, printing events (but `quiet` kinds) above a progress bar of
    the goal's steps, until the goal ends (if `until_done`) or `timeout` seconds pass (0:
    never). A silence of more than 1.5 s shows as "no telemetry" (a blackout, say).
    Returns False on timeout."""
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
    )
    task = bar.add_task("waiting for the executive", total=None)
    end = time.monotonic() + timeout if timeout else float("inf")
    last_rx = time.monotonic()
    with bar:
        while not (until_done and watcher.finished()):
            if time.monotonic() > end:
                return False
            sample = sub.try_recv()
            if sample is None:
                if time.monotonic() - last_rx > 1.5:
                    bar.update(
                        task, description="[yellow]no telemetry (ground link down?)[/yellow]"
                    )
                time.sleep(0.02)
                continue
            last_rx = time.monotonic()
            if on_sample is not None:
                on_sample(str(sample.key_expr), sample.payload.to_bytes())
            msg = watcher.take(str(sample.key_expr), sample.payload.to_bytes())
            if isinstance(msg, msgs.Event) and msg.kind not in quiet:
                bar.console.print(f"  [dim]{msg.seq:>4}[/dim] {msg.kind:<18} {msg.message}")
            st = watcher.status
            if st is not None:
                op = ""
                if st.current_step is not None and st.state == msgs.ExecState.EXECUTING:
                    op = describe_step(st.current_step)
                bar.update(
                    task,
                    completed=st.step_index,
                    total=st.step_total or None,
                    description=f"[{st.state}] {op}",
                )
    return True
