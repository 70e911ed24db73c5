"""Every refusal of `SecurityAssociationDB.verify`, each with its code, and the check order."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from oos.msgs import Pause, ReplyCode
from oos.security import (
    SEQ_MAX,
    SecurityAssociation,
    SecurityAssociationDB,
    SequenceExhausted,
    Signer,
    canonical_bytes,
    load_key_file,
    new_key_file,
    sign,
)
from oos.security.roles import Role

NS = "oos/servicer1"
Cmd = Callable[..., dict[str, Any]]
SignerFactory = Callable[[str], Signer]


def test_a_signed_command_is_accepted_once(
    sadb: SecurityAssociationDB, signer: SignerFactory, goal: dict[str, Any]
) -> None:
    payload = signer("operator").sign_bytes(goal, NS)
    first = sadb.verify(payload, NS)
    assert first.ok, first.message
    assert (first.spi, first.seq, first.role, first.action) == (1, 1, Role.OPERATOR, "goal")
    assert first.label == "ground-1"
    assert first.command is not None and first.command["id"] == "g-1"
    again = sadb.verify(payload, NS)
    assert again.code is ReplyCode.REPLAYED
    assert "already accepted" in again.message


def test_a_msgspec_message_signs_as_its_wire_object(
    sadb: SecurityAssociationDB, signer: SignerFactory
) -> None:
    verdict = sadb.verify(signer("operator").sign_bytes(Pause(id="c-9"), NS), NS)
    assert verdict.ok and verdict.action == "pause"


def test_a_command_for_another_namespace_is_unauthenticated(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd
) -> None:
    payload = signer("operator").sign_bytes(command("abort"), "oos/servicer2")
    verdict = sadb.verify(payload, NS)
    assert verdict.code is ReplyCode.UNAUTHENTICATED
    assert "bad MAC" in verdict.message and NS in verdict.message
    assert sadb.window(1).highest == 0  # a refused MAC never moves the window


@pytest.mark.parametrize(
    ("payload", "why"),
    [
        (canonical_bytes({"schema": "oos.tc/2", "kind": "abort", "id": "c"}), "missing auth"),
        (canonical_bytes({"auth": None, "id": "c", "kind": "abort"}), "missing auth"),
        (canonical_bytes({"auth": [1, 2, 3], "kind": "abort"}), "malformed auth"),
        (canonical_bytes({"auth": {"spi": 1, "seq": 1}, "kind": "abort"}), "exactly spi, seq, mac"),
        (canonical_bytes({"auth": {"spi": True, "seq": 1, "mac": "0" * 64}}), "auth.spi"),
        (canonical_bytes({"auth": {"spi": 1, "seq": 0, "mac": "0" * 64}}), "auth.seq"),
        (canonical_bytes({"auth": {"spi": 1, "seq": 2**64, "mac": "0" * 64}}), "auth.seq"),
        (canonical_bytes({"auth": {"spi": 1, "seq": 1.0, "mac": "0" * 64}}), "auth.seq"),
        (canonical_bytes({"auth": {"spi": 1, "seq": 1, "mac": "A" * 64}}), "auth.mac"),
        (canonical_bytes({"auth": {"spi": 1, "seq": 1, "mac": "0" * 63}}), "auth.mac"),
    ],
)
def test_missing_or_malformed_auth_is_unauthenticated(
    sadb: SecurityAssociationDB, payload: bytes, why: str
) -> None:
    verdict = sadb.verify(payload, NS)
    assert verdict.code is ReplyCode.UNAUTHENTICATED
    assert why in verdict.message


@pytest.mark.parametrize(
    "payload", [b"", b"not json", b"[1,2]", b'"abort"', b"\xff\xfe", b'{"x":NaN}', b"{" * 5000]
)
def test_a_payload_that_is_not_a_json_object_is_a_format_error(
    sadb: SecurityAssociationDB, payload: bytes
) -> None:
    assert sadb.verify(payload, NS).code is ReplyCode.FORMAT_ERROR


def test_a_payload_not_in_canonical_form_is_unauthenticated(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd
) -> None:
    signed = signer("operator").sign(command("abort"), NS)
    for spelling in (
        json.dumps(signed).encode(),  # spaces
        json.dumps(signed, separators=(",", ":")).encode(),  # keys not sorted
        canonical_bytes(signed)[:-1] + b',"id":"c-1"}',  # a duplicate key
    ):
        verdict = sadb.verify(spelling, NS)
        assert verdict.code is ReplyCode.UNAUTHENTICATED
        assert "canonical" in verdict.message
    assert sadb.verify(canonical_bytes(signed), NS).ok


def test_an_unknown_spi_is_unauthenticated(
    sadb: SecurityAssociationDB, tmp_path: Path, command: Cmd
) -> None:
    stranger = new_key_file(tmp_path / "other.key.json", 9, "operator")
    verdict = sadb.verify(canonical_bytes(sign(command("abort"), stranger, NS, 1)), NS)
    assert verdict.code is ReplyCode.UNAUTHENTICATED
    assert verdict.message == "unknown SPI 9"


def test_a_known_spi_with_another_key_is_a_bad_mac(
    sadb: SecurityAssociationDB, command: Cmd
) -> None:
    forged = SecurityAssociation(spi=1, key=bytes(32), role=Role.OPERATOR)
    verdict = sadb.verify(canonical_bytes(sign(command("abort"), forged, NS, 5)), NS)
    assert verdict.code is ReplyCode.UNAUTHENTICATED and "bad MAC" in verdict.message
    assert sadb.window(1).highest == 0


def test_commands_reordered_within_the_window_are_each_accepted_once(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd
) -> None:
    s = signer("operator")
    payloads = [s.sign_bytes(command("pause", f"c-{i}"), NS) for i in range(1, 11)]
    order = [9, 2, 0, 7, 5, 1, 3, 8, 4, 6]  # seq 10 first, then the rest out of order
    assert all(sadb.verify(payloads[i], NS).ok for i in order)
    assert all(sadb.verify(payloads[i], NS).code is ReplyCode.REPLAYED for i in order)


def test_a_sequence_number_below_the_window_is_replayed(
    sadb: SecurityAssociationDB, key_dir: Path, command: Cmd
) -> None:
    sa = load_key_file(key_dir / "operator.key.json")
    late = canonical_bytes(sign(command("pause", "late"), sa, NS, 100))
    assert sadb.verify(canonical_bytes(sign(command("pause", "new"), sa, NS, 164)), NS).ok
    verdict = sadb.verify(late, NS)  # never seen, but 164 - 100 >= 64
    assert verdict.code is ReplyCode.REPLAYED
    assert "below the window (101..164)" in verdict.message
    inside = canonical_bytes(sign(command("pause", "inside"), sa, NS, 101))
    assert sadb.verify(inside, NS).ok


def test_an_observers_abort_is_forbidden_and_uses_up_its_number(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd
) -> None:
    payload = signer("observer").sign_bytes(command("abort"), NS)
    verdict = sadb.verify(payload, NS)
    assert verdict.code is ReplyCode.FORBIDDEN
    assert verdict.message == "role observer (SPI 2) does not grant abort"
    assert sadb.verify(payload, NS).code is ReplyCode.REPLAYED


def test_a_huge_unknown_kind_is_forbidden_with_a_short_message(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd
) -> None:
    """The message goes back in an Ack (16 KiB at most): the sender's text is cut."""
    verdict = sadb.verify(signer("operator").sign_bytes(command("x" * 50_000), NS), NS)
    assert verdict.code is ReplyCode.FORBIDDEN
    assert len(verdict.message) < 200 and "(50000 characters)" in verdict.message


@pytest.mark.parametrize(
    ("role", "kind", "ok"),
    [
        ("operator", "goal", True),
        ("operator", "status", True),
        ("operator", "arm-command", False),
        ("observer", "status", True),
        ("observer", "fetch-log", True),
        ("observer", "pause", False),
        ("observer", "mystery", False),
        ("onboard", "abort", False),
    ],
)
def test_roles_grant_their_actions_only(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd, role: str, kind: str, ok: bool
) -> None:
    verdict = sadb.verify(signer(role).sign_bytes(command(kind), NS), NS)
    assert verdict.code is (ReplyCode.OK if ok else ReplyCode.FORBIDDEN)


def test_the_onboard_key_commands_the_arm_only(
    sadb: SecurityAssociationDB, signer: SignerFactory
) -> None:
    arm = signer("onboard")
    cmd = {"schema": "oos.arm.cmd/1", "id": "exec-1", "deadline": 1767225600.5, "step": {}}
    verdict = sadb.verify(arm.sign_bytes(cmd, NS), NS)
    assert verdict.ok and verdict.action == "arm-command"
    stop = {"schema": "oos.arm.stop/1", "id": "stop-1", "command": None}
    assert sadb.verify(arm.sign_bytes(stop, NS), NS).action == "arm-stop"
    by_ground = signer("operator").sign_bytes(cmd, NS)
    assert sadb.verify(by_ground, NS).code is ReplyCode.FORBIDDEN


def test_a_retired_spi_is_refused_while_its_successor_is_accepted(
    tmp_path: Path, command: Cmd
) -> None:
    """Rotation: SPI 5 valid from t=1000, SPI 4 retired at t=2000; both work in between."""
    keys = tmp_path / "keys"
    old = new_key_file(keys / "old.key.json", 4, "operator", retire_at=2000.0)
    new = new_key_file(keys / "new.key.json", 5, "operator", valid_from=1000.0)
    now = [500.0]
    with SecurityAssociationDB.from_files(
        [keys], tmp_path / "s.sqlite", clock=lambda: now[0]
    ) as db:
        assert db.verify(canonical_bytes(sign(command("pause"), old, NS, 1)), NS).ok
        early = db.verify(canonical_bytes(sign(command("pause"), new, NS, 1)), NS)
        assert early.code is ReplyCode.UNAUTHENTICATED
        assert "not valid before 1970-01-01T00:16:40Z" in early.message
        now[0] = 1500.0
        assert db.verify(canonical_bytes(sign(command("pause"), old, NS, 2)), NS).ok
        assert db.verify(canonical_bytes(sign(command("pause"), new, NS, 2)), NS).ok
        now[0] = 2000.0
        retired = db.verify(canonical_bytes(sign(command("pause"), old, NS, 3)), NS)
        assert retired.code is ReplyCode.UNAUTHENTICATED
        assert retired.message == "SPI 4 retired at 1970-01-01T00:33:20Z"
        assert db.verify(canonical_bytes(sign(command("pause"), new, NS, 3)), NS).ok


def test_rollover_is_refused_at_both_ends(
    sadb: SecurityAssociationDB, key_dir: Path, tmp_path: Path, command: Cmd
) -> None:
    sa = load_key_file(key_dir / "operator.key.json")
    assert sadb.verify(canonical_bytes(sign(command("pause", "a"), sa, NS, SEQ_MAX - 1)), NS).ok
    assert sadb.verify(canonical_bytes(sign(command("pause", "b"), sa, NS, SEQ_MAX)), NS).ok
    assert sadb.window(1).exhausted
    within = canonical_bytes(sign(command("pause", "c"), sa, NS, SEQ_MAX - 2))
    verdict = sadb.verify(within, NS)
    assert verdict.code is ReplyCode.UNAUTHENTICATED
    assert "a new key is needed" in verdict.message

    with Signer(sa, tmp_path / "exhausted.sqlite", clock=None) as s:
        s.advance_to(SEQ_MAX - 1)
        assert s.sign(command("pause"), NS)["auth"]["seq"] == SEQ_MAX
        with pytest.raises(SequenceExhausted, match="make a new key"):
            s.sign(command("pause"), NS)
        assert s.last_seq == SEQ_MAX


def test_the_mac_is_checked_before_the_window(
    sadb: SecurityAssociationDB, signer: SignerFactory, key_dir: Path, command: Cmd
) -> None:
    """A forged command with a far-ahead number must not push genuine ones below the window."""
    forged = SecurityAssociation(spi=1, key=bytes(32), role=Role.OPERATOR)
    far = canonical_bytes(sign(command("abort", "x"), forged, NS, 10**6))
    assert sadb.verify(far, NS).code is ReplyCode.UNAUTHENTICATED
    assert sadb.verify(far, NS).code is ReplyCode.UNAUTHENTICATED  # not REPLAYED either
    assert sadb.verify(signer("operator").sign_bytes(command("pause"), NS), NS).ok


def test_a_parsed_object_verifies_like_its_bytes(
    sadb: SecurityAssociationDB, signer: SignerFactory, command: Cmd
) -> None:
    signed = signer("operator").sign(command("resume"), NS)
    assert sadb.verify(signed, NS).ok
    assert sadb.verify(signed, NS).code is ReplyCode.REPLAYED


def test_sign_refuses_a_sequence_number_out_of_range(key_dir: Path, command: Cmd) -> None:
    sa = load_key_file(key_dir / "operator.key.json")
    for seq in (0, -1, 2**64, True):
        with pytest.raises(ValueError, match="seq must be"):
            sign(command("pause"), sa, NS, seq)


def test_a_parsed_object_that_is_not_plain_json_is_a_format_error(
    sadb: SecurityAssociationDB,
) -> None:
    bad = {"kind": "abort", "x": float("nan"), "auth": {"spi": 1, "seq": 1, "mac": "0" * 64}}
    assert sadb.verify(bad, NS).code is ReplyCode.FORMAT_ERROR
    assert sadb.verify({"kind": object()}, NS).code is ReplyCode.FORMAT_ERROR
