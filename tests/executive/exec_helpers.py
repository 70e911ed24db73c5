"""Shared assertion helpers for the executive tests (one place, per STYLE.md)."""

from __future__ import annotations

from typing import Any

from fake_kinematics import FakeKinematics, body_cells
from plan_validator import FACES, validate_plan

from executive.domain import PlanOutcome, plan_scenario
from executive.htn import Limits
from executive.scenario import parse_scenario
from executive.world.pose import ServicerPose

_FACE_OF = {v: i for i, v in enumerate(FACES.values())}


def _pose(p: dict[str, Any]) -> ServicerPose:
    return ServicerPose(tuple(p["cell"]), tuple(p.get("offset", [0, 0, 0])), p["orientation"])


def validator_kinematics(kin: FakeKinematics) -> dict[str, Any]:
    """The `reaches` / `body_cells` callables `validate_plan` wants, over the fake."""
    return {
        "reaches": lambda pose, cell, d: kin.reaches(_pose(pose), cell, _FACE_OF[d]),
        "body_cells": lambda pose: body_cells(_pose(pose)),
    }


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
