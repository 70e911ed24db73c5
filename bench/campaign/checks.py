"""How a campaign run is judged: each check adds a failure (its name and what was seen) to
the run's `Outcome`. The names, as the table counts them:

- outcome: the goal reached (`done`), or `holding_safe` with a stated reason, or `aborted`
  after the campaign's own abort; nothing else, and not stuck; the goal itself answered
  OK (or REPLAYED);
- truth: the arm's true world has no invariant violation (`check_invariants`, the stub's
  own check, on the world its state queryable gives) and the stub found none after a step;
- truth_goal: `done` means the true world has every placement of the goal, nothing held;
- telemetry: after delivery, no `seq` missing between the first and the last, no `seq`
  used for two different messages, nothing unreadable;
- operator_twice: no step applied twice in a row, no command id applied twice (from the
  stub's log of commands);
- tc_unanswered: every telecommand answered (each is resent until it is);
- tc_replay: a telecommand resent with its id answered REPLAYED;
- after_abort: nothing accepted by the arm after the executive acknowledged an abort.
"""

from __future__ import annotations

import itertools
import time
from typing import Any, Protocol

from campaign.station import Ground, Tc
from oos import msgs
from oos.executive.scenario.loader import Scenario
from oos.executive.world import check_invariants
from oos.executive.world.snapshot import state_from_snapshot

NAMES = (
    "outcome",
    "truth",
    "truth_goal",
    "telemetry",
    "operator_twice",
    "tc_unanswered",
    "tc_replay",
    "after_abort",
)


class Findings(Protocol):
    """Where checks put what they found (the run's Outcome has this shape)."""

    failures: list[dict[str, str]]
    notes: list[str]

    def fail(self, check: str, detail: str) -> None: ...


def outcome(out: Findings, final: msgs.Status | None, goal_id: str, aborted: bool) -> None:
    if final is None:
        out.fail("outcome", "no status at the end")
    elif final.goal_id != goal_id:
        out.fail("outcome", f"status is for goal {final.goal_id!r}: {final.state} {final.detail}")
    elif final.state == msgs.ExecState.HOLDING_SAFE:
        if not final.detail.strip():
            out.fail("outcome", "holding_safe without a reason")
    elif not (
        final.state == msgs.ExecState.DONE or (final.state == msgs.ExecState.ABORTED and aborted)
    ):
        out.fail("outcome", f"ended {final.state}: {final.detail}")


def truth(
    out: Findings,
    reply: msgs.StateReply | None,
    report: dict[str, Any],
    scenario: Scenario,
    kin: Any,
    final: msgs.Status | None,
) -> None:
    for v in report.get("violations", []):
        out.fail("truth", f"stub: {v}")
    if reply is None:
        out.fail("truth", "the arm did not answer a state query at the end")
        return
    state = state_from_snapshot(scenario.state, reply.world)
    for p in check_invariants(state, kin.servicer_fits):
        out.fail("truth", p)
    if final is not None and final.state == msgs.ExecState.DONE:
        for g in scenario.goals:
            if (state.cell_of.get(g.module), state.rot_of.get(g.module)) != (g.cell, g.rot):
                out.fail("truth_goal", f"done, but {g.describe()} is not so in the true world")
        if reply.world.grasped is not None:
            out.fail("truth_goal", f"done, but the gripper holds {list(reply.world.grasped)}")


def telemetry(out: Findings, ground: Ground) -> None:
    gaps = ground.gaps()
    if gaps:
        out.fail("telemetry", f"{len(gaps)} seq missing, first {gaps[:5]}")
    if ground.reused:
        out.fail(
            "telemetry", f"{len(ground.reused)} seq used twice, e.g. {sorted(ground.reused)[:5]}"
        )
    for b in ground.bad[:3]:
        out.fail("telemetry", f"unreadable: {b}")


def commands(out: Findings, report: dict[str, Any], abort: Tc | None) -> None:
    log = report.get("commands", [])
    applied = [c for c in log if c.get("applied")]
    ids = [c["id"] for c in applied]
    for cid in sorted({i for i in ids if ids.count(i) > 1}):
        out.fail("operator_twice", f"command {cid} applied {ids.count(cid)} times")
    for a, b in itertools.pairwise(applied):
        if a["step"] == b["step"]:
            what = f"{a['id']} and {b['id']}: the same {a['step']['op']} twice in a row"
            out.fail("operator_twice", what)
    if abort is not None and abort.code == "OK":
        t_abort = abort.answers[0][0] - time.monotonic() + time.time()  # on the wall clock
        late = [c["id"] for c in log if float(c.get("t", 0)) > t_abort + 0.05]
        if late:
            out.fail("after_abort", f"{len(late)} accepted after the abort: {late[:6]}")


def telecommands(out: Findings, tcs: list[Tc]) -> None:
    for tc in tcs:
        if not tc.answers:
            out.fail("tc_unanswered", f"{tc.label}: no answer after {tc.sends} send(s)")
        else:
            out.notes.append(f"{tc.label}: {tc.code} after {tc.sends} send(s)")
    goal = tcs[0]
    if goal.code is not None and goal.code not in ("OK", "REPLAYED"):
        out.fail("outcome", f"the goal was answered {goal.code}: {goal.answers[0][2]}")
    for r in tcs[1:]:
        if r.label == "resend goal" and r.code is not None and r.code != "REPLAYED":
            out.fail("tc_replay", f"the goal resent with its id: {r.code} {r.answers[0][2]}")
