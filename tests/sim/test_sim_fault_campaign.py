"""The fault campaign (bench/faults.py): its mixes are reproducible and valid, its checks
find what they look for, and its 10-run smoke runs the real processes to the end."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import pytest

from oos.sim.arm_node import build_parser
from oos.sim.faults import faults_from_args
from oos.sim.schedule import parse_schedule

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench"
SMOKE_TIMEOUT = 240


def _campaign(module: str) -> Any:
    if str(BENCH) not in sys.path:
        sys.path.insert(0, str(BENCH))
    return importlib.import_module(f"campaign.{module}")


def _plans(plan_steps: Any) -> dict[str, list[dict[str, Any]]]:
    from oos.executive.domain.steps import step_dict

    steps = [step_dict(s) for s in plan_steps]
    return {"stack-10-move-1.yaml": steps, "other.yaml": steps[:5]}


def test_mixes_are_reproducible_and_every_one_is_valid(plan_steps: Any) -> None:
    mix = _campaign("mix")
    plans = _plans(plan_steps)
    first = [mix.draw(i, 7, plans) for i in range(200)]
    again = [mix.draw(i, 7, plans) for i in range(200)]
    assert [m.faults for m in first] == [m.faults for m in again]
    assert [m.faults for m in first] != [
        m.faults for m in (mix.draw(i, 8, plans) for i in range(200))
    ]
    seen = {k for m in first[:9] for k in m.kinds}  # the smoke's 10 runs see every kind
    assert seen == set(mix.KINDS), set(mix.KINDS) - seen
    for m in first:
        assert 2 <= len(m.faults) <= 3 and len(set(m.kinds)) == len(m.kinds)
        args = build_parser().parse_args(["--scenario", "s.yaml", *m.sim_flags()])
        faults_from_args(args)  # raises on a flag the stub would refuse
        for kind in ("ground_blackout", "arm_link_fade"):
            parse_schedule(m.link_schedule(kind, 1.0) or None)
    for name in mix.MALFORMED:
        assert isinstance(mix.malformed(name), bytes)
    assert len(mix.oversized(100_000, "big")) > 4_000_000


class _Found:
    def __init__(self) -> None:
        self.failures: list[dict[str, str]] = []
        self.notes: list[str] = []

    def fail(self, check: str, detail: str) -> None:
        self.failures.append({"check": check, "detail": detail})

    def checks(self) -> list[str]:
        return [f["check"] for f in self.failures]


def test_checks_find_what_they_look_for() -> None:
    checks = _campaign("checks")
    station = _campaign("station")
    pick = {"op": "pick", "arm": "worker", "module": "M9", "face": "+y"}
    report = {
        "commands": [
            {"n": 1, "id": "g/1", "step": pick, "applied": True, "t": 1.0},
            {"n": 2, "id": "g/2", "step": pick, "applied": True, "t": 2.0},
            {"n": 3, "id": "g/2", "step": {"op": "lock"}, "applied": True, "t": 3.0},
        ]
    }
    found = _Found()
    checks.commands(found, report, None)
    assert found.checks() == ["operator_twice", "operator_twice"]

    ground = types.SimpleNamespace(gaps=lambda: [4, 5], reused={9}, bad=[])
    found = _Found()
    checks.telemetry(found, ground)
    assert found.checks() == ["telemetry", "telemetry"]

    goal = station.Tc("goal", b"{}", "g")
    goal.answers = [(0.0, "OK", "plan of 7 steps")]
    resend = station.Tc("resend goal", b"{}", "g")
    resend.answers = [(1.0, "BUSY", "goal g is running")]
    lost = station.Tc("malformed binary", b"\x00", None)
    found = _Found()
    checks.telecommands(found, [goal, resend, lost])
    assert found.checks() == ["tc_unanswered", "tc_replay"]

    from oos import msgs

    stuck = msgs.Status(seq=3, time=1.0, state=msgs.ExecState.EXECUTING, goal_id="g")
    quiet = msgs.Status(seq=4, time=1.0, state=msgs.ExecState.HOLDING_SAFE, goal_id="g")
    found = _Found()
    checks.outcome(found, stuck, "g", aborted=False)
    checks.outcome(found, quiet, "g", aborted=False)
    checks.outcome(found, None, "g", aborted=False)
    assert found.checks() == ["outcome"] * 3


def test_smoke_campaign_of_10_runs(sim_env: dict[str, str], tmp_path: Path) -> None:
    """The smoke CI runs: 10 runs of the real processes, 2 at a time. The harness must come
    through clean (every run started, ran and was judged; table, results and figure
    written); what the runs find about the executive is listed, and fails the test."""
    out = tmp_path / "faults"
    cmd = [sys.executable, str(BENCH / "faults.py"), "--runs", "10", "--seed", "1",
           "--jobs", "2", "--timeout", "15", "--out", str(out)]  # fmt: skip
    proc = subprocess.run(
        cmd, env=sim_env, cwd=ROOT, capture_output=True, text=True, timeout=SMOKE_TIMEOUT
    )
    assert proc.returncode in (0, 1), proc.stderr[-3000:]
    doc = json.loads((out / "results.json").read_text())
    assert doc["runs"] == 10 and (out / "faults.png").stat().st_size > 10_000
    assert "fault kind" in (out / "table.txt").read_text()
    harness = [(r["index"], r["harness"]) for r in doc["results"] if r["harness"]]
    assert not harness, f"the campaign itself broke: {harness}"
    found = [
        f"run {r['index']} {[f['kind'] for f in r['faults']]}: {r['failures'][:2]}"
        for r in doc["results"]
        if r["failures"]
    ]
    if found:
        pytest.fail("the fault campaign found:\n" + "\n".join(found) + "\n" + proc.stdout[-2500:])
