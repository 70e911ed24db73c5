"""The oracle (oos.sim.oracle) against the executive: two implementations of one rule book.

They share no code, so agreement here is evidence that both read docs/domain.md the same
way: the same rotations and canonical spellings, the same wire snapshot bytes for the same
world, and the same verdict (applied or refused) on every candidate step along real plans.
The oracle's refusals name the rule, the module, the cell and the face.
"""

from __future__ import annotations

from itertools import product
from typing import Any

import msgspec
import pytest
import yaml

from oos import msgs
from oos.data import SCENARIOS
from oos.executive.domain.kinematics import SymbolicKinematics
from oos.executive.domain.operators import Operators
from oos.executive.domain.planner import plan_goals
from oos.executive.domain.steps import apply_step as exec_apply
from oos.executive.domain.steps import step_message
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.geometry import FACE_NAMES, ROTATIONS, rot_from_rpy, rpy_of, world_face
from oos.executive.world.snapshot import world_snapshot as exec_snapshot
from oos.executive.world.state import WorldState
from oos.sim import oracle
from oos.sim.oracle.geometry import DIRECTIONS, turn

SMALL = ["exchange-plate-3x3.yaml", "stack-10-move-3.yaml", "stack-10-move-3-reversed.yaml"]
ORIENTATIONS = ([0, 0, 0], [0, 0, 90], [90, 0, 0], [0, 90, 180])


def doc_of(name: str) -> dict[str, Any]:
    doc: dict[str, Any] = yaml.safe_load((SCENARIOS / name).read_text())
    return doc


def test_rotations_and_their_canonical_spelling_agree_with_the_executive() -> None:
    for rpy in product((0, 90, 180, 270, -90), repeat=3):
        rot = oracle.rotation(list(rpy))
        index = rot_from_rpy(list(rpy))
        for f, name in enumerate(FACE_NAMES):
            d = turn(rot, oracle.FACES[name])
            assert DIRECTIONS[world_face(index, f)] == d
        assert oracle.canonical_rpy(rot) == rpy_of(index)
    spellings = {oracle.canonical_rpy(oracle.rotation(list(rpy_of(i)))) for i in range(24)}
    assert len(ROTATIONS) == len(spellings) == 24


@pytest.mark.parametrize("name", sorted(p.name for p in SCENARIOS.glob("*.yaml")))
def test_the_start_snapshot_is_the_executive_s_byte_for_byte(name: str) -> None:
    world = oracle.World(doc_of(name), name)
    state = load_scenario(SCENARIOS / name).state
    assert msgs.encode(oracle.world_snapshot(world)) == msgs.encode(exec_snapshot(state))
    assert oracle.invariant_errors(world) == []


def plan_of(name: str) -> list[dict[str, Any]]:
    sc = load_scenario(SCENARIOS / name)
    out = plan_goals(sc.state, sc.goals, SymbolicKinematics())
    assert out.steps is not None, out.failure
    return out.steps


def candidates(w: oracle.World) -> list[dict[str, Any]]:
    """Steps to judge in `w`: every pick, every lock and unlock between neighbours' faces
    (and the gripper's), and while holding, places around the client in a few turns."""
    out: list[dict[str, Any]] = []
    mods = sorted(w.at)
    for m, f in product(mods, oracle.FACES):
        out.append({"op": "pick", "arm": "worker", "module": m, "face": f, "joints": [0.0] * 7})
    for m, n in product(mods, mods):
        if m < n and sum(abs(a - b) for a, b in zip(w.at[m], w.at[n], strict=True)) == 1:
            for f, g in product(oracle.FACES, oracle.FACES):
                for op in ("lock", "unlock"):
                    out.append({"op": op, "a": [m, f], "b": [n, g]})
    if w.grasp is not None:
        out.append({"op": "unlock", "a": list(oracle.TOOL), "b": list(w.grasp)})
        cells = {oracle.add(c, d) for c in w.cells for d in oracle.FACES.values()} | set(w.cells)
        for c, rpy in product(sorted(cells), ORIENTATIONS):
            step = {"op": "place", "arm": "worker", "module": w.grasp[0], "cell": list(c)}
            out.append({**step, "orientation": rpy, "joints": [0.0] * 7})
    return out


def exec_verdict(ops: Operators, state: WorldState, step: dict[str, Any]) -> bool:
    mark = state.mark()
    ok = bool(exec_apply(ops, state, step_message(step)))
    state.undo_to(mark)
    return ok


@pytest.mark.parametrize("name", SMALL)
def test_every_candidate_step_along_a_plan_gets_the_executive_s_verdict(name: str) -> None:
    doc, steps = doc_of(name), plan_of(name)
    world, state = oracle.World(doc, name), load_scenario(SCENARIOS / name).state
    ops = Operators(SymbolicKinematics())
    judged = 0
    for step in steps:
        for cand in candidates(world):
            mine = oracle.apply_step(world.copy(), cand).ok
            why = oracle.apply_step(world.copy(), cand).reason
            assert mine == exec_verdict(ops, state, cand), (step, cand, why)
            judged += 1
        assert oracle.apply_step(world, step).ok and exec_apply(ops, state, step_message(step))
        assert oracle.invariant_errors(world) == []
        assert msgs.encode(oracle.world_snapshot(world)) == msgs.encode(exec_snapshot(state))
    assert judged > 1000
    assert oracle.goal_errors(world, doc["goal"]) == []


def test_a_refusal_leaves_the_world_as_it_was_and_names_the_rule() -> None:
    doc = doc_of("exchange-plate-3x3.yaml")
    w = oracle.World(doc)
    before = msgs.encode(oracle.world_snapshot(w))
    cases = {
        ("pick", "M0", "+z"): "pick(worker, M0, +z): M0 is the anchor",
        ("pick", "M4", "+z"): "pick(worker, M4, +z): M4 at [1, 1, 0] is not accessible: "
        "2 empty neighbour cells, need 3",
        ("pick", "M1", "+x"): "pick(worker, M1, +x): M2 at [2, 0, 0] is in front of face +x of M1",
    }
    for (op, m, f), want in cases.items():
        got = oracle.apply_step(w, {"op": op, "arm": "worker", "module": m, "face": f})
        assert got.reason == want
    got = oracle.apply_step(w, {"op": "unlock", "a": ["S1", "-x"], "b": ["M5", "+x"]})
    assert got.reason == (
        "unlock(['S1', '-x'], ['M5', '+x']): modules would float: S1 (nothing holds them)"
    )
    got = oracle.apply_step(w, {"op": "lock", "a": ["M1", "-x"], "b": ["M4", "+x"]})
    assert got.reason is not None and "already locked to M0 +x" in got.reason
    got = oracle.apply_step(w, {"op": "place", "arm": "worker", "module": "M1", "cell": [5, 5, 5],
                                "orientation": [0, 0, 0]})  # fmt: skip
    assert got.reason == (
        "place(worker, M1, [5, 5, 5], [0, 0, 0]): the arm does not hold M1 (it holds nothing)"
    )
    assert oracle.apply_step(w, {"op": "fly"}).reason == "unknown op 'fly'"
    assert oracle.apply_step(w, {"op": "pick", "arm": "worker"}).reason == (
        "pick: malformed step: missing field 'module'"
    )
    assert msgs.encode(oracle.world_snapshot(w)) == before


def test_a_place_in_front_of_a_payload_and_a_payload_facing_a_module_are_refused() -> None:
    w = oracle.World(doc_of("exchange-plate-3x3.yaml"))
    assert oracle.apply_step(w, {"op": "pick", "arm": "worker", "module": "S1", "face": "+x"}).ok
    assert oracle.apply_step(w, {"op": "unlock", "a": ["S1", "-x"], "b": ["M5", "+x"]}).ok
    place = {"op": "place", "arm": "worker", "module": "S1", "orientation": [0, 0, 0]}
    got = oracle.apply_step(w.copy(), {**place, "cell": [2, 0, -1]})  # below M2's camera
    assert got.reason is not None and "payload 'camera' of M2 -z faces it" in got.reason
    w.payload["S1"] = {"-y": "antenna"}  # at [2, 3, 0] it would face M8
    got = oracle.apply_step(w.copy(), {**place, "cell": [2, 3, 0]})
    assert got.reason is not None
    assert got.reason.endswith(": payload 'antenna' of S1 -y would face M8 at [2, 2, 0]")


def test_snapshot_round_trip_and_the_grasp() -> None:
    w = oracle.World(doc_of("stack-10-move-1.yaml"))
    steps = plan_of("stack-10-move-1.yaml")
    for step in steps[:3]:
        assert oracle.apply_step(w, step).ok
    snap = oracle.world_snapshot(w, [msgs.JammedLock(a=("M1", "+x"), b=("M2", "-x"))])
    back = oracle.world_from_snapshot(oracle.World(doc_of("stack-10-move-1.yaml")), snap)
    assert msgs.encode(oracle.world_snapshot(back, snap.faults)) == msgs.encode(snap)
    assert back.grasp == w.grasp and back.locks == w.locks
    other = msgspec.structs.replace(snap, modules=snap.modules[1:])
    with pytest.raises(ValueError, match="snapshot modules differ"):
        oracle.world_from_snapshot(w, other)


def test_a_scenario_the_oracle_cannot_read_is_named_with_its_entry(tmp_path: Any) -> None:
    doc = doc_of("stack-10-move-1.yaml")
    doc["modules"][2] = {"id": "M2"}
    with pytest.raises(oracle.ScenarioDocError, match=r"^x.yaml: modules\[2\]: cell: missing$"):
        oracle.World(doc, "x.yaml")
    doc["modules"][2] = {"id": "M1", "cell": [2, 0, 0]}
    with pytest.raises(oracle.ScenarioDocError, match=r"^x.yaml: modules\[2\]: id: 'M1' is taken$"):
        oracle.World(doc, "x.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("modules: [")
    with pytest.raises(oracle.ScenarioDocError, match=r"bad\.yaml: not valid YAML"):
        oracle.read_scenario(bad)
