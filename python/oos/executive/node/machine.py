"""The executive's state machine as data: its states, its inputs and the one table of
transitions the core runs (docs/executive.md renders the same tables).

The state has two parts. The goal's `Mode` says what the executive is trying to do (and
alone decides whether anything new may be dispatched); the arm side's `Wait` says what it is
waiting for from the arm, each wait but `LINK` with a deadline. Every input becomes one
`On` event, and `ARM[(wait, on)]` or `TELECOMMANDS[(mode, on)]` names the action the core
runs (a method `_<action>` of `ExecutiveCore`); a pair that is not in the table is ignored.
After every action the core calls `proceed`, the only place that plans and dispatches, and
only in `Mode.ACTIVE` with nothing awaited.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum, unique

from oos import msgs

__all__ = [
    "ARM",
    "TELECOMMANDS",
    "Mode",
    "Note",
    "On",
    "Timing",
    "Wait",
    "markdown_tables",
    "wire_state",
]


@unique
class Mode(StrEnum):
    """What the executive does about its goal (persisted)."""

    IDLE = "idle"
    """No goal yet."""
    ACTIVE = "active"
    """Working on the goal: the only mode that plans and dispatches."""
    PAUSED = "paused"
    """Paused by the ground: the step in flight finishes, nothing new goes out."""
    HOLDING = "holding"
    """Holding safe: no plan, a retry cap reached, or the executive cannot trust itself."""
    DONE = "done"
    """The goal is reached."""
    ABORTED = "aborted"
    """Aborted by the ground: the step in flight is stopped, nothing goes out."""


@unique
class Wait(StrEnum):
    """What the executive waits for from the arm (persisted; a restart reads the arm first)."""

    NONE = "none"
    """Nothing: `proceed` decides the next thing to do."""
    COMMAND = "command"
    """The reply and terminal feedback of the command in flight (resend by the reply
    timeout, read the arm by its deadline)."""
    READ = "read"
    """The arm's answer to a state query (by the read timeout)."""
    BACKOFF = "backoff"
    """Time to pass after an unsuccessful attempt, before the arm is read again."""
    STOP = "stop"
    """The terminal feedback of a command the executive asked the arm to stop."""
    LINK = "link"
    """The arm's liveliness, lost for longer than the debounce. The one wait without a
    deadline: nothing can be done about the arm until it is back."""


@unique
class On(StrEnum):
    """The events inputs become (`ExecutiveCore.on_*` makes them)."""

    GOAL = "goal"
    PAUSE = "pause"
    RESUME = "resume"
    ABORT = "abort"
    ACCEPTED = "accepted"
    """The arm took the command in flight: its Ack OK (or REPLAYED while it runs), or a
    running feedback."""
    REFUSED = "refused"
    """The arm refused the command in flight: any other Ack code. It never ran."""
    SUCCEEDED = "succeeded"
    """Terminal feedback (or a REPLAYED Ack carrying it): the command in flight succeeded."""
    FAILED = "failed"
    """Terminal feedback: the command in flight failed (or was stopped)."""
    STRAY = "stray"
    """Feedback or an Ack for a recent command of ours that is not the one in flight."""
    STOP_ANSWER = "stop_answer"
    """The arm's Ack to a stop."""
    STATE = "state"
    """The answer to the current state query."""
    STATE_ERROR = "state_error"
    """An error answer to the current state query, or one that cannot be taken in."""
    ARM_BACK = "arm_back"
    """The arm's liveliness token is there again (after any absence, however short)."""
    ARM_LOST = "arm_lost"
    """The arm's token has been gone for the debounce time."""
    TIMER = "timer"
    """The deadline of the current wait has passed."""
    START = "start"
    """The executive started (again) on its state file."""


@unique
class Note(StrEnum):
    """Event kinds of the executive besides `msgs.EventKind`."""

    ARM_HOLDS = "arm_holds"
    """After an abort: what the arm holds once it is at a standstill."""
    SAFE_HOLD = "safe_hold"
    """The executive holds safe, with the reason."""
    STOP_SENT = "stop_sent"
    COMMAND_RESENT = "command_resent"
    TC_REPLAYED = "tc_replayed"
    STORE_SET_ASIDE = "store_set_aside"
    """The state file was damaged, foreign or of an older version: renamed, not used."""


@dataclass(frozen=True)
class Timing:
    """Durations (seconds, on the executive's own clock) and caps of the state machine.

    Every duration is measured by the executive on its own monotonic clock, never compared
    with another node's clock. The one absolute time it sends, `ArmCommand.deadline`, gets
    `clock_tolerance` on top of the step timeout, so that an arm whose clock differs by up
    to that much still has the whole step timeout; an arm further off refuses commands as
    late (TIMEOUT), which the retry cap turns into a safe hold that says so.
    """

    step_timeout: float = 30.0
    reply_timeout: float = 3.0
    """No Ack by then: the command is resent with the same id (the arm answers REPLAYED if
    it has it). Equals the node's query timeout, so no two queries of one command overlap."""
    read_timeout: float = 3.0
    stop_timeout: float = 10.0
    link_debounce: float = 1.0
    """A liveliness loss counts only once it has lasted this long."""
    heartbeat: float = 1.0
    """A status at least this often while the ground is there (none while it is not)."""
    clock_tolerance: float = 5.0
    backoff_base: float = 0.5
    backoff_max: float = 8.0
    max_sends: int = 4
    """Sends of one command without any reply (the first and the resends) before the
    executive waits for its deadline instead."""
    max_attempts: int = 5
    """Unsuccessful attempts in a row (refusals, failures) before holding safe."""
    max_reads: int = 5
    """Failed state reads in a row before giving up on reading."""
    max_overruns: int = 2
    """Deadlines a step may overrun while the arm still runs it before it is stopped."""
    max_stops: int = 3
    max_replans: int = 50

    def backoff(self, attempt: int) -> float:
        """The wait after the `attempt`-th unsuccessful attempt in a row (1, 2, ...): none
        after the first (a failed step is read and replanned at once: the replanning
        latency), then `backoff_base` doubling up to `backoff_max` (a refusal that repeats
        is not hammered)."""
        if attempt <= 1:
            return 0.0
        return float(min(self.backoff_max, self.backoff_base * 2 ** (attempt - 2)))


_ANY_OUTCOME = {
    On.ACCEPTED: "accepted",
    On.REFUSED: "refused",
    On.SUCCEEDED: "step_succeeded",
    On.FAILED: "step_failed",
    On.STRAY: "stray",
    On.START: "restart",
}
"""What the command in flight's reply and feedback do while it may be in flight (BACKOFF
has none in flight; STOP has its own rows)."""

ARM: dict[tuple[Wait, On], str] = {
    **{
        (w, o): action
        for w in (Wait.NONE, Wait.COMMAND, Wait.READ, Wait.LINK)
        for o, action in _ANY_OUTCOME.items()
    },
    (Wait.BACKOFF, On.STRAY): "stray",
    (Wait.BACKOFF, On.START): "restart",
    (Wait.NONE, On.ARM_BACK): "proceed",
    (Wait.NONE, On.ARM_LOST): "wait_link",
    (Wait.COMMAND, On.TIMER): "command_overdue",
    (Wait.COMMAND, On.ARM_BACK): "read_state",
    (Wait.COMMAND, On.ARM_LOST): "wait_link",
    (Wait.READ, On.STATE): "reconcile",
    (Wait.READ, On.STATE_ERROR): "read_failed",
    (Wait.READ, On.TIMER): "read_failed",
    (Wait.READ, On.ARM_BACK): "read_state",
    (Wait.READ, On.ARM_LOST): "wait_link",
    (Wait.BACKOFF, On.TIMER): "read_state",
    (Wait.BACKOFF, On.ARM_BACK): "read_state",
    (Wait.BACKOFF, On.ARM_LOST): "wait_link",
    (Wait.STOP, On.ACCEPTED): "accepted",
    (Wait.STOP, On.REFUSED): "stop_ended",
    (Wait.STOP, On.SUCCEEDED): "stop_ended",
    (Wait.STOP, On.FAILED): "stop_ended",
    (Wait.STOP, On.STRAY): "stray",
    (Wait.STOP, On.STOP_ANSWER): "stop_answered",
    (Wait.STOP, On.TIMER): "read_state",
    (Wait.STOP, On.ARM_BACK): "read_state",
    (Wait.STOP, On.ARM_LOST): "wait_link",
    (Wait.STOP, On.START): "restart",
    (Wait.LINK, On.ARM_BACK): "arm_back",
}
"""(what the executive waits for, what happened) -> action."""

TELECOMMANDS: dict[tuple[Mode, On], str] = {
    **{(m, On.GOAL): "accept_goal" for m in (Mode.IDLE, Mode.HOLDING, Mode.DONE, Mode.ABORTED)},
    (Mode.ACTIVE, On.GOAL): "busy",
    (Mode.PAUSED, On.GOAL): "busy",
    (Mode.ACTIVE, On.PAUSE): "pause",
    (Mode.PAUSED, On.RESUME): "resume",
    **{(m, On.ABORT): "abort" for m in (Mode.ACTIVE, Mode.PAUSED, Mode.HOLDING)},
}
"""(mode, telecommand) -> action; any other pair is refused with INFEASIBLE. A resent id
gets REPLAYED before the table is looked at."""


def wire_state(mode: Mode, wait: Wait, arm_lost: bool) -> msgs.ExecState:
    """The `Status.state` the ground sees for a mode and wait."""
    S = msgs.ExecState
    if mode is not Mode.ACTIVE:
        return {
            Mode.IDLE: S.IDLE,
            Mode.PAUSED: S.PAUSED,
            Mode.HOLDING: S.HOLDING_SAFE,
            Mode.DONE: S.DONE,
            Mode.ABORTED: S.ABORTED,
        }[mode]
    if wait is Wait.LINK or arm_lost:
        return S.WAITING_LINK
    if wait in (Wait.READ, Wait.BACKOFF):
        return S.PLANNING
    return S.EXECUTING


def markdown_tables() -> str:
    """Both tables as Markdown, as docs/executive.md shows them (a test keeps them equal)."""
    waits = list(Wait)
    events = [o for o in On if o not in (On.GOAL, On.PAUSE, On.RESUME, On.ABORT)]
    lines = ["| on \\ waiting for | " + " | ".join(w.value for w in waits) + " |"]
    lines.append("| --- |" + " --- |" * len(waits))
    for o in events:
        cells = [ARM.get((w, o), "") for w in waits]
        lines.append(f"| {o.value} | " + " | ".join(cells) + " |")
    lines += ["", "| telecommand \\ mode | " + " | ".join(m.value for m in Mode) + " |"]
    lines.append("| --- |" + " --- |" * len(Mode))
    for tc in (On.GOAL, On.PAUSE, On.RESUME, On.ABORT):
        cells = [TELECOMMANDS.get((m, tc), "refuse") for m in Mode]
        lines.append(f"| {tc.value} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
