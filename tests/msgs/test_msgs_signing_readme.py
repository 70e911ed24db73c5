"""msgs/README.md, "Signed commands": the worked example and the canonical examples
recompute from the README's own text, byte for byte, and the README's recipe run as
written prints the wire payload that verifies."""

from __future__ import annotations

import contextlib
import io
import json
import re
import shutil
import subprocess
from importlib.resources import files
from pathlib import Path

import pytest

from oos.msgs import ReplyCode
from oos.security import SecurityAssociation, SecurityAssociationDB, canonical_bytes, sign
from oos.security.canonical import mac_input
from oos.security.roles import Role

README = Path(str(files("oos.msgs") / "README.md"))
NS = "oos/servicer1"
_BLOCK = re.compile(r"<!-- (?P<name>[\w: -]+) -->\n```\w*\n(?P<text>.*?)```", re.DOTALL)
_WANTED = {"key", "command", "mac-input", "mac", "wire", "openssl", "python"}


@pytest.fixture(scope="module")
def blocks() -> dict[str, str]:
    found = {m["name"].strip(): m["text"] for m in _BLOCK.finditer(README.read_text("utf-8"))}
    assert {f"example: {w}" for w in _WANTED} <= set(found), sorted(found)
    return {k.removeprefix("example: "): v for k, v in found.items()}


def _sa(blocks: dict[str, str]) -> SecurityAssociation:
    return SecurityAssociation(spi=1, key=bytes.fromhex(blocks["key"].strip()), role=Role.OPERATOR)


def test_the_worked_example_recomputes_byte_for_byte(blocks: dict[str, str]) -> None:
    signed = sign(json.loads(blocks["command"]), _sa(blocks), NS, 42)
    assert mac_input(signed, NS) == blocks["mac-input"].strip().encode()
    assert signed["auth"]["mac"] == blocks["mac"].strip()
    assert canonical_bytes(signed) == blocks["wire"].strip().encode()


def test_the_byte_counts_the_text_gives_are_right(blocks: dict[str, str]) -> None:
    text = README.read_text("utf-8")
    for name, phrase in (("mac-input", "steps 2 to 4"), ("wire", "step 6")):
        stated = re.search(rf"\({phrase}\), (\d+) bytes:", text)
        assert stated is not None, phrase
        assert int(stated[1]) == len(blocks[name].strip().encode())


def test_the_wire_payload_of_the_example_verifies_once(
    blocks: dict[str, str], tmp_path: Path
) -> None:
    with SecurityAssociationDB({1: _sa(blocks)}, tmp_path / "sa.sqlite") as db:
        wire = blocks["wire"].strip().encode()
        verdict = db.verify(wire, NS)
        assert verdict.ok and (verdict.seq, verdict.action) == (42, "goal")
        assert db.verify(wire, NS).code is ReplyCode.REPLAYED
        assert db.verify(wire, "oos/servicer2").code is ReplyCode.UNAUTHENTICATED


def test_the_standard_library_recipe_prints_the_wire_payload(blocks: dict[str, str]) -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks["python"], str(README), "exec"), {})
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


def test_the_threat_table_names_what_is_and_is_not_protected() -> None:
    text = README.read_text("utf-8")
    table = text[text.index("### What is protected, and what is not") :]
    rows = [r for r in table.split("\n\n")[1].splitlines() if r.startswith("| ")][2:]
    verdicts = {r.split(" | ")[1] for r in rows}
    assert {"yes", "no", "only with TLS"} <= verdicts
    for word in ("authenticity", "integrity", "replay", "role", "confidentiality"):
        assert any(word in r for r in rows), word
