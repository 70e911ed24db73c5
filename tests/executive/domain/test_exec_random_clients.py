"""The random-task generator (tests/executive/random_clients.py) that the property tests and
bench/random_tasks.py share: the same seed gives the same task; clients are connected,
within their layers, with payloads only on free faces; goals come from legal moves."""

from __future__ import annotations

import pytest
import yaml
from random_clients import ClientSpec, SeededChooser, random_task, walk_steps

from oos.data import ARMS
from oos.executive.scenario import parse_scenario
from oos.sim.oracle import (
    FACES,
    World,
    add,
    invariant_errors,
    servicer_body_cells,
    validate_plan,
)

CASES = [(30, 3, "a"), (30, 9, "b"), (100, 6, "c"), (300, 9, "d")]


@pytest.mark.parametrize(("size", "k", "seed"), CASES)
def test_same_seed_same_task(size: int, k: int, seed: str) -> None:
    spec = ClientSpec(size, layers=5, spares=2)
    one = random_task(SeededChooser(seed), spec, k)
    two = random_task(SeededChooser(seed), spec, k)
    assert one.doc == two.doc
    assert one.walk == two.walk
    other = random_task(SeededChooser(seed + "x"), spec, k)
    assert other.doc["modules"] != one.doc["modules"]


@pytest.mark.parametrize(("size", "k", "seed"), CASES)
def test_clients_are_connected_within_their_layers(size: int, k: int, seed: str) -> None:
    doc = random_task(SeededChooser(seed), ClientSpec(size, layers=5, spares=2), k).doc
    assert len(doc["modules"]) == size + 2
    grown = [m for m in doc["modules"] if m["id"].startswith("M")]
    assert len(grown) == size and grown[0]["cell"] == [0, 0, 0]
    assert all(0 <= m["cell"][2] < 5 for m in grown)
    w = World({**doc, "goal": []})
    assert len(w.cells) == len(w.at), "two modules share a cell"
    assert w.floating() == []
    # Every module touches another one (the polycube and the docked spares).
    assert all(any(add(w.at[m], d) in w.cells for d in FACES.values()) for m in w.at)
    # Payload faces face empty cells, and the LWR 4+ servicer body starts clear of the client.
    body = yaml.safe_load((ARMS / "lwr4.yaml").read_text())["servicer_body"]
    cells = servicer_body_cells(tuple(body["center"]), tuple(body["size"]), 0.40)
    assert invariant_errors(w, cells(doc["servicer"])) == []
    parse_scenario(doc)  # the loader's own checks (invariants, goals) pass too


@pytest.mark.parametrize(("size", "k", "seed"), CASES)
def test_goals_come_from_legal_moves(size: int, k: int, seed: str) -> None:
    task = random_task(SeededChooser(seed), ClientSpec(size, layers=5, spares=2), k)
    doc = task.doc
    assert len(task.walk) == k
    # The walk, written as plan steps, is a valid symbolic plan to the goals.
    assert validate_plan(doc, walk_steps(doc, task.walk)) == []
    start = {m["id"]: m["cell"] for m in doc["modules"]}
    moved = {mv.module for mv in task.walk}
    goal_modules = [g["module"] for g in doc["goal"]]
    assert len(set(goal_modules)) == len(goal_modules)
    assert set(goal_modules) <= moved
    assert all(g["cell"] != start[g["module"]] for g in doc["goal"])


def test_an_illegal_walk_is_refused() -> None:
    """The check above can fail: the same walk with one move's target changed is no plan."""
    task = random_task(SeededChooser("a"), ClientSpec(30, layers=5), 3)
    m = task.walk[0]
    broken = [m._replace(cell=(40, 40, 40)), *task.walk[1:]]
    assert validate_plan(task.doc, walk_steps(task.doc, broken)) != []


BENCH_SIZES = [(1000, 6, "f"), (300, 9, "g")]
"""Two in CI: validating a plan on a 1000-module client takes seconds (the soak has more)."""


@pytest.mark.parametrize(("size", "k", "seed"), BENCH_SIZES)
def test_bench_sized_tasks_are_planned_and_validate(size: int, k: int, seed: str) -> None:
    """bench/random_tasks.py's largest kind of task (1000 modules in five layers, spares,
    payloads, 9 moves) with the fake kinematics: planned, valid, at most 1.2 picks per move."""
    from exec_helpers import assert_valid_plan, plan_doc

    from oos.executive.htn import Limits

    spec = ClientSpec(size, 5, spares=1 + size // 200, payload_one_in=12)
    task = random_task(SeededChooser(f"bench-{seed}"), spec, k)
    steps = assert_valid_plan(task.doc, plan_doc(task.doc, Limits(max_seconds=20.0)))
    assert sum(1 for s in steps if s["op"] == "pick") <= 1.2 * len(task.walk)


@pytest.mark.soak
@pytest.mark.parametrize("seed", range(40))
def test_bench_sized_tasks_soak(seed: int) -> None:
    """More of them (`make soak`): sizes 30 to 1000 and k 3 to 9 as bench/random_tasks.py
    goes round them."""
    size = (30, 100, 300, 1000)[seed % 4]
    test_bench_sized_tasks_are_planned_and_validate(size, 3 + (seed // 4) % 7, f"soak-{seed}")
