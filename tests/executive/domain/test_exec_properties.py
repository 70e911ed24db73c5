"""Property tests: random connected clients (up to 40 modules, random payloads), goals made
by random legal moves from the start (so a plan exists); every plan must validate.
Infeasible goals by construction must give "no plan" with a specific reason."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from exec_helpers import assert_valid_plan, plan_doc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from plan_validator import FACES, TOOL, Replay, add

from oos.executive.domain import plan_goals
from oos.executive.htn import Limits
from oos.executive.scenario import Goal, parse_scenario

ROTS = [[0, 0, 0], [0, 0, 90], [0, 90, 0], [90, 0, 0], [0, 0, 180], [90, 90, 0]]
DIRS = list(FACES.values())
SETTINGS = settings(
    # Derandomized so the suite is deterministic; raise OOS_HYPOTHESIS_EXAMPLES and unset
    # OOS_HYPOTHESIS_DERANDOMIZE to explore.
    max_examples=int(os.environ.get("OOS_HYPOTHESIS_EXAMPLES", "60")),
    derandomize=os.environ.get("OOS_HYPOTHESIS_DERANDOMIZE", "1") == "1",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def _rpy_of_matrix(r: np.ndarray) -> list[int]:
    from plan_validator import rotation

    for y in (0, 90, 180, 270):
        for p in (0, 90, 180, 270):
            for ro in (0, 90, 180, 270):
                if np.array_equal(rotation([ro, p, y]), r):
                    return [ro, p, y]
    raise AssertionError("not a grid rotation")


@st.composite
def clients(draw: st.DrawFn, max_modules: int = 40) -> dict[str, Any]:
    n = draw(st.integers(3, max_modules))
    cells = [(0, 0, 0)]
    taken = {(0, 0, 0)}
    for _ in range(1, n):
        frontier = sorted({add(c, d) for c in cells for d in DIRS} - taken)
        c = draw(st.sampled_from(frontier))
        cells.append(c)
        taken.add(c)
    modules: list[dict[str, Any]] = []
    for i, c in enumerate(cells):
        m: dict[str, Any] = {
            "id": f"M{i}",
            "cell": list(c),
            "orientation": draw(st.sampled_from(ROTS)),
        }
        modules.append(m)
    doc: dict[str, Any] = {
        "name": "random",
        "modules": modules,
        "locks": "all",
        "anchor": "M0",
        "servicer": {"cell": [0, 0, 30], "offset": [0, 0, 0], "orientation": 0},
        "goal": [],
    }
    w = Replay(doc)
    for m in modules:
        if draw(st.integers(0, 3)) == 0:
            free = [f for f in FACES if add(w.at[m["id"]], w.world(m["id"], f)) not in w.cells]
            if free:
                m["payload"] = {draw(st.sampled_from(free)): "camera"}
    return doc


def _legal_moves(w: Replay) -> list[tuple[str, tuple[int, int, int], str]]:
    """(module, target cell, grasp face) for every legal single move, same orientation."""
    out = []
    for m in sorted(w.at):
        if m == w.anchor or w.empty_around(w.at[m], None) < 3:
            continue
        faces = [
            f for f in FACES if w.interface(m, f) and add(w.at[m], w.world(m, f)) not in w.cells
        ]
        if not faces:
            continue
        saved = set(w.locks)
        w.locks = {lk for lk in w.locks if not any(p[0] == m for p in lk)}
        w.locks.add(frozenset({TOOL, (m, faces[0])}))
        ok = not w.floating()
        w.locks = saved
        if not ok:
            continue
        src = w.at[m]
        del w.cells[src]
        targets = sorted({add(w.at[o], d) for o in w.cells.values() for d in DIRS} - set(w.cells))
        for t in targets:
            if t == src or w.empty_around(t, None) < 3:
                continue
            w.cells[t] = m
            w.at[m] = t
            good = not _payload_problem(w) and any(w.touching(m, f) for f in FACES)
            grasp = [f for f in faces if add(t, w.world(m, f)) not in w.cells]
            del w.cells[t]
            w.at[m] = src
            if good and grasp:
                out.append((m, t, grasp[0]))
        w.cells[src] = m
    return out


def _payload_problem(w: Replay) -> bool:
    return any(add(w.at[m], w.world(m, f)) in w.cells for m in w.at for f in w.payload[m])


def _apply_move(w: Replay, m: str, t: tuple[int, int, int]) -> None:
    w.locks = {lk for lk in w.locks if not any(p[0] == m for p in lk)}
    del w.cells[w.at[m]]
    w.at[m] = t
    w.cells[t] = m
    for f in FACES:
        other = w.touching(m, f)
        if other is not None and not any(other in lk for lk in w.locks):
            w.locks.add(frozenset({(m, f), other}))


LAST_WALK: list[tuple[str, tuple[int, int, int]]] = []
"""The random moves behind the last generated goal (to debug a planner failure)."""


@st.composite
def solvable(draw: st.DrawFn) -> dict[str, Any]:
    doc = draw(clients())
    w = Replay(doc)
    start = dict(w.at)
    LAST_WALK.clear()
    for _ in range(draw(st.integers(1, 6))):
        moves = _legal_moves(w)
        if not moves:
            break
        m, t, _ = draw(st.sampled_from(moves))
        _apply_move(w, m, t)
        LAST_WALK.append((m, t))
    moved = sorted(m for m in w.at if w.at[m] != start[m])
    order = draw(st.permutations(moved))
    doc["goal"] = [
        {"module": m, "cell": list(w.at[m]), "orientation": _rpy_of_matrix(w.rot[m])} for m in order
    ]
    return doc


@SETTINGS
@given(solvable())
def test_goals_reached_by_legal_moves_are_planned_and_validate(doc: dict[str, Any]) -> None:
    out = plan_doc(doc, Limits(max_expansions=20_000, max_seconds=5.0))
    assert_valid_plan(doc, out)


@SETTINGS
@given(clients(max_modules=25), st.data())
def test_moving_the_anchor_is_infeasible(doc: dict[str, Any], data: st.DataObject) -> None:
    sc = parse_scenario(doc)
    cell = data.draw(st.sampled_from([(0, 0, 5), (9, 9, 9), (-3, 0, 0)]))
    from fake_kinematics import FakeKinematics

    out = plan_goals(sc.state, (Goal("M0", cell, 0),), FakeKinematics())
    assert not out.ok and out.failure is not None and "anchor" in out.failure


@SETTINGS
@given(clients(max_modules=25), st.data())
def test_goal_in_front_of_a_payload_is_infeasible(doc: dict[str, Any], data: st.DataObject) -> None:
    from fake_kinematics import FakeKinematics

    w = Replay(doc)
    fronts = sorted((add(w.at[m], w.world(m, f)), m) for m in w.at for f in w.payload[m])
    movers = sorted(m for m in w.at if m != "M0")
    if not fronts or not movers:
        return
    cell, owner = data.draw(st.sampled_from(fronts))
    mover = data.draw(st.sampled_from([m for m in movers if m != owner] or movers))
    if mover == owner:
        return
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, (Goal(mover, cell, sc.state.rot_of[mover]),), FakeKinematics())
    assert not out.ok and out.failure is not None
    facing = {m for c, m in fronts if c == cell}
    assert "payload" in out.failure and any(f"of {m} " in out.failure for m in facing)
