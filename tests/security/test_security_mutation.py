"""Every single-byte change of a signed telecommand is refused, and moves no window.

The wire form is canonical, so a changed byte either breaks the canonical form (refused
before the MAC), changes a value (the MAC fails), or breaks the JSON (FORMAT_ERROR). The
property test draws positions and values over several commands; the sweep tries every
position and every byte value of one command.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oos.msgs import ReplyCode
from oos.security import SecurityAssociationDB, Signer, new_key_file

NS = "oos/servicer1"

COMMANDS: list[dict[str, Any]] = [
    {"schema": "oos.tc/2", "kind": "pause", "id": "c-1", "sender": None},
    {"schema": "oos.tc/2", "kind": "abort", "id": "c-2", "sender": "Zoë 地上局 🛰"},
    {
        "schema": "oos.tc/2",
        "kind": "goal",
        "id": "g-3",
        "sender": "ground-1",
        "placements": [
            {"module": "M9", "cell": [9, 0, 0], "orientation": [0, 0, 90]},
            {"module": "M10", "cell": [-3, 12, 0], "orientation": [90, 0, -180]},
        ],
    },
    {
        "schema": "oos.arm.cmd/1",
        "id": "exec-4",
        "deadline": 1767225600.1234567,
        "step": {"op": "pick", "module": "M9", "face": "+x", "speed": 0.1, "flag": True},
    },
]


@pytest.fixture(scope="module")
def signed(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[tuple[SecurityAssociationDB, list[bytes]]]:
    d = tmp_path_factory.mktemp("mutation")
    new_key_file(d / "op.key.json", 1, "operator")
    with (
        Signer.from_key_file(d / "op.key.json", d / "signer.sqlite", clock=None) as signer,
        SecurityAssociationDB.from_files([d / "op.key.json"], d / "sa.sqlite") as db,
    ):
        yield db, [signer.sign_bytes(c, NS) for c in COMMANDS]


def _mutated(payload: bytes, position: int, value: int) -> bytes:
    return payload[:position] + bytes([value]) + payload[position + 1 :]


@settings(max_examples=1500, deadline=None)
@given(st.integers(0, len(COMMANDS) - 1), st.floats(0, 1, exclude_max=True), st.integers(1, 255))
def test_any_single_byte_change_is_refused(
    signed: tuple[SecurityAssociationDB, list[bytes]], which: int, where: float, delta: int
) -> None:
    db, payloads = signed
    payload = payloads[which]
    position = int(where * len(payload))
    changed = _mutated(payload, position, (payload[position] + delta) % 256)
    verdict = db.verify(changed, NS)
    assert verdict.code in {ReplyCode.UNAUTHENTICATED, ReplyCode.FORMAT_ERROR}, (
        position,
        changed,
    )
    assert db.window(1).highest == 0


def test_every_byte_of_one_command_at_every_value(
    signed: tuple[SecurityAssociationDB, list[bytes]],
) -> None:
    db, payloads = signed
    payload = payloads[3]
    accepted = [
        (i, v)
        for i in range(len(payload))
        for v in range(256)
        if v != payload[i] and db.verify(_mutated(payload, i, v), NS).ok
    ]
    assert accepted == []
    assert db.window(1).highest == 0


def test_the_unchanged_commands_are_accepted(
    signed: tuple[SecurityAssociationDB, list[bytes]], tmp_path: Path
) -> None:
    """The control: without a change, each command verifies (in a fresh database)."""
    db, payloads = signed
    first = next(iter(db.associations.values()))
    with SecurityAssociationDB({1: first}, tmp_path / "fresh.sqlite") as fresh:
        assert [fresh.verify(p, NS).code for p in payloads] == [ReplyCode.OK] * 3 + [
            ReplyCode.FORBIDDEN  # an operator key does not command the arm
        ]
