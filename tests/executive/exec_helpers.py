"""Assertion helpers the executive tests share, so each check is written once."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from fake_kinematics import FakeKinematics, body_cells

from oos.executive.domain import PlanOutcome, plan_scenario
from oos.executive.htn import Limits
from oos.executive.scenario import parse_scenario
from oos.executive.world.geometry import Cell
from oos.executive.world.pose import ServicerPose
from oos.sim.oracle import FACES, ArmChecks, servicer_body_cells, validate_plan

_FACE_OF = {v: i for i, v in enumerate(FACES.values())}


def validator_kinematics(
    kin: Any, body: Callable[[ServicerPose], Sequence[Cell]] = body_cells
) -> dict[str, Any]:
    """The `reaches` / `body_cells` callables `validate_plan` wants, over a kinematics
    object (the fake's body cells by default)."""
    pose = ServicerPose.from_json
    return {
        "reaches": lambda p, cell, d: kin.reaches(pose(p), cell, _FACE_OF[d]),
        "body_cells": lambda p: body(pose(p)),
    }


def arm_validator_kinematics(kin: Any, arm: Any) -> dict[str, Any]:
    """`validate_plan`'s kinematics for the real arm, all the oracle's own: reach is the
    workspace model's lookup then IK + collision in the oracle's scene (kin_core directly,
    not the planner's adapter), and the servicer body's cells are worked out from the arm
    file's body box (so a fault in the planner's own body cells cannot pass unseen)."""
    body = arm.model.description.servicer_body
    cells = servicer_body_cells(tuple(body.center), tuple(body.size), kin.edge)
    return {"kinematics": ArmChecks(arm, kin.model, body=cells)}


def plan_doc(doc: dict[str, Any], limits: Limits | None = None) -> PlanOutcome:
    """Plan a scenario document with the fake kinematics."""
    return plan_scenario(parse_scenario(doc, f"<{doc['name']}>"), FakeKinematics(), limits)


def assert_valid_plan(doc: dict[str, Any], outcome: PlanOutcome) -> list[dict[str, Any]]:
    """The plan exists and the independent validator accepts it; returns the steps."""
    assert outcome.steps is not None, f"no plan: {outcome.failure} via {outcome.failure_path}"
    errors = validate_plan(doc, outcome.steps, **validator_kinematics(FakeKinematics()))
    assert errors == [], errors
    return outcome.steps


def ops(steps: list[dict[str, Any]], op: str) -> list[dict[str, Any]]:
    """The steps with operator `op`."""
    return [s for s in steps if s["op"] == op]
