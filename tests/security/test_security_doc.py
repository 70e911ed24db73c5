"""docs/security.md: the worked example and the canonical examples recompute from its text."""

from __future__ import annotations

import contextlib
import io
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from oos.msgs import ReplyCode
from oos.security import SecurityAssociation, SecurityAssociationDB, canonical_bytes, sign
from oos.security.canonical import mac_input
from oos.security.roles import Role

DOC = Path(__file__).resolve().parents[2] / "docs" / "security.md"
NS = "oos/servicer1"
_BLOCK = re.compile(r"<!-- (?P<name>[\w: -]+) -->\n```\w*\n(?P<text>.*?)```", re.DOTALL)


@pytest.fixture(scope="module")
def blocks() -> dict[str, str]:
    found = {m["name"].strip(): m["text"] for m in _BLOCK.finditer(DOC.read_text("utf-8"))}
    wanted = {"key", "command", "mac-input", "mac", "wire", "openssl", "python"}
    assert {f"example: {w}" for w in wanted} <= set(found), sorted(found)
    return {k.removeprefix("example: "): v for k, v in found.items()}


def test_the_worked_example_recomputes_byte_for_byte(blocks: dict[str, str]) -> None:
    key = bytes.fromhex(blocks["key"].strip())
    sa = SecurityAssociation(spi=1, key=key, role=Role.OPERATOR)
    signed = sign(json.loads(blocks["command"]), sa, NS, 42)
    assert mac_input(signed, NS) == blocks["mac-input"].strip().encode()
    assert signed["auth"]["mac"] == blocks["mac"].strip()
    assert canonical_bytes(signed) == blocks["wire"].strip().encode()


def test_the_wire_payload_of_the_example_verifies(blocks: dict[str, str], tmp_path: Path) -> None:
    sa = SecurityAssociation(spi=1, key=bytes.fromhex(blocks["key"].strip()), role=Role.OPERATOR)
    with SecurityAssociationDB({1: sa}, tmp_path / "sa.sqlite") as db:
        wire = blocks["wire"].strip().encode()
        verdict = db.verify(wire, NS)
        assert verdict.ok and (verdict.seq, verdict.action) == (42, "goal")
        assert db.verify(wire, NS).code is ReplyCode.REPLAYED


def test_the_standard_library_recipe_prints_the_wire_payload(blocks: dict[str, str]) -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks["python"], str(DOC), "exec"), {})
    assert out.getvalue().strip() == blocks["wire"].strip()


@pytest.mark.skipif(shutil.which("openssl") is None, reason="no openssl on this machine")
def test_the_openssl_line_prints_the_mac(blocks: dict[str, str]) -> None:
    result = subprocess.run(
        ["sh", "-c", blocks["openssl"]], capture_output=True, text=True, timeout=30, check=True
    )
    assert result.stdout.strip().endswith(blocks["mac"].strip())


def test_the_canonical_examples_hold(blocks: dict[str, str]) -> None:
    lines = [line for line in blocks["canonical-examples"].splitlines() if line.strip()]
    assert len(lines) >= 5
    for line in lines:
        given, expected = (part.strip() for part in line.split("->"))
        assert canonical_bytes(json.loads(given)).decode() == expected, line


def test_every_reply_code_of_the_check_table_exists() -> None:
    text = DOC.read_text("utf-8")
    for code in ("FORMAT_ERROR", "UNAUTHENTICATED", "REPLAYED", "FORBIDDEN"):
        assert f"| {code}" in text
        assert ReplyCode(code)
