"""docs/security.md: its check table names real reply codes, and it points at the one copy
of the signing recipe (msgs/README.md, tested in tests/msgs) instead of holding another."""

from __future__ import annotations

from pathlib import Path

from oos.msgs import ReplyCode

DOC = Path(__file__).resolve().parents[2] / "docs" / "security.md"


def test_every_reply_code_of_the_check_table_exists() -> None:
    text = DOC.read_text("utf-8")
    for code in ("FORMAT_ERROR", "UNAUTHENTICATED", "REPLAYED", "FORBIDDEN"):
        assert f"| {code}" in text
        assert ReplyCode(code)


def test_the_recipe_and_threat_table_live_in_the_wire_contract_only() -> None:
    text = DOC.read_text("utf-8")
    assert "msgs/README.md#signed-commands-auth" in text
    assert "msgs/README.md#what-is-protected-and-what-is-not" in text
    assert "<!-- example:" not in text and "6f61d4b1c24ec95a" not in text
