"""The state machine's tables: every action they name exists, and docs/executive.md shows
exactly the tables the core runs."""

from __future__ import annotations

from pathlib import Path

from oos.executive.node.core import ExecutiveCore
from oos.executive.node.machine import ARM, TELECOMMANDS, Mode, On, Wait, markdown_tables

DOC = Path(__file__).resolve().parents[3] / "docs" / "executive.md"


def test_every_action_in_the_tables_is_a_method_of_the_core() -> None:
    for action in {*ARM.values(), *TELECOMMANDS.values(), "refuse"}:
        assert callable(getattr(ExecutiveCore, f"_on_{action}", None)), action


def test_the_tables_use_only_known_states_and_events() -> None:
    assert all(isinstance(w, Wait) and isinstance(o, On) for w, o in ARM)
    assert all(isinstance(m, Mode) and o in (On.GOAL, On.PAUSE, On.RESUME, On.ABORT)
               for m, o in TELECOMMANDS)  # fmt: skip
    assert all((w, On.START) in ARM for w in Wait)  # a restart is handled in every wait


def test_the_documentation_shows_the_tables_the_core_runs() -> None:
    text = DOC.read_text(encoding="utf-8")
    shown = text.split("<!-- tables: begin -->\n")[1].split("<!-- tables: end -->")[0]
    assert shown == markdown_tables()
