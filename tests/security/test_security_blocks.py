"""Block ceilings: the arm's windows commit one ceiling per block of sequence numbers, the
sender's blocks are aligned to the same boundaries, and the executive's arm link starts a
new block when the arm comes back or refuses a number as REPLAYED (docs/security.md)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from oos import msgs
from oos.executive.node.arm_link import RESERVE, ArmLink
from oos.executive.node.core import QueryArmState
from oos.msgs import ReplyCode
from oos.msgs.examples import examples
from oos.security import SecurityAssociationDB, Signer, store
from oos.security.window import BLOCK, SEQ_MAX, block_ceiling, block_start

NS = "oos/servicer1"
R = 10


@pytest.fixture
def onboard(key_dir: Path, tmp_path: Path) -> Iterator[Signer]:
    """A signer of the onboard key (SPI 3) counting from 1, in blocks of R."""
    state = tmp_path / "exec" / "arm-seq.sqlite"
    with Signer.from_key_file(key_dir / "onboard.key.json", state, clock=None, reserve=R) as s:
        yield s


def stop(cid: str) -> dict[str, Any]:
    """An unsigned ArmStop: a request the onboard role grants."""
    return {"schema": "oos.arm.stop/1", "id": cid}


def arm(key_dir: Path, state_path: Path) -> SecurityAssociationDB:
    return SecurityAssociationDB.from_files([key_dir], state_path, block=R)


def seq_of(payload: bytes) -> int:
    seq: int = json.loads(payload)["auth"]["seq"]
    return seq


def stored(db: SecurityAssociationDB) -> tuple[int, str, int]:
    """The stored row of SPI 3: (highest, bitmap, commits), read over the database's own
    connection (with block ceilings it holds the file alone)."""
    highest, bitmap, commits = db._conn.execute(
        "SELECT highest, bitmap, accepted FROM sa_window WHERE spi = 3"
    ).fetchone()
    return int(highest), bitmap, commits


def test_blocks_are_aligned_and_capped() -> None:
    assert [block_ceiling(s, 100) for s in (1, 99, 100, 101)] == [100, 100, 100, 200]
    assert [block_start(s, 100) for s in (1, 2, 100, 101, 102)] == [1, 101, 101, 101, 201]
    assert block_ceiling(SEQ_MAX - 3, 100) == SEQ_MAX
    assert block_start(1, 1) == 1 and block_start(7, 1) == 7  # reserve 1: every number
    assert RESERVE == BLOCK


def test_the_arm_commits_one_ceiling_per_block_before_the_command_acts(
    key_dir: Path, state_path: Path, onboard: Signer
) -> None:
    with arm(key_dir, state_path) as db:
        for i in range(1, 2 * R + 2):  # 1 .. 2R+1: three blocks
            assert db.verify(onboard.sign_bytes(stop(f"c{i}"), NS), NS).ok
            highest, bitmap, commits = stored(db)
            assert highest == block_ceiling(i, R) >= i  # on disk before verify returned
            assert bitmap == format((1 << min(64, highest)) - 1, "x")  # all up to it used
            assert commits == -(-i // R)  # one commit per block
        assert db.window(3).highest == 2 * R + 1  # the exact window, in memory


def test_a_restart_refuses_every_accepted_number_and_the_rest_of_its_block(
    key_dir: Path, state_path: Path, onboard: Signer
) -> None:
    payloads = [onboard.sign_bytes(stop(f"c{i}"), NS) for i in range(R + 3)]
    with arm(key_dir, state_path) as first:  # a kill -9 instead: test_security_arm_restart
        accepted = [payloads[i] for i in (0, 2, R + 1)]  # 1, 3, R+2: out of order, two blocks
        assert all(first.verify(p, NS).ok for p in accepted)
        assert first.verify(payloads[1], NS).ok  # 2: reordered, still fresh in memory
    with arm(key_dir, state_path) as again:
        start = again.window(3)  # what the first command is checked against: all up to 2R
        assert start.highest == 2 * R and not start.check(R + 3).fresh
        for p in payloads:  # accepted before, and the burnt rest up to 2R
            verdict = again.verify(p, NS)
            assert verdict.code is ReplyCode.REPLAYED, (seq_of(p), verdict.message)
        onboard.new_block()
        fresh = onboard.sign_bytes(stop("fresh"), NS)
        assert seq_of(fresh) == 2 * R + 1
        assert again.verify(fresh, NS).ok


def test_a_refused_mac_or_an_old_number_commits_nothing(
    key_dir: Path, state_path: Path, onboard: Signer, signer: Any
) -> None:
    with arm(key_dir, state_path) as db:
        wrong = signer("operator").sign(stop("c"), NS)  # SPI 1's MAC under SPI 3
        wrong["auth"]["spi"] = 3
        assert db.verify(wrong, NS).code is ReplyCode.UNAUTHENTICATED
        assert _rows(db) == 0
        first = onboard.sign_bytes(stop("c1"), NS)
        assert db.verify(first, NS).ok
        assert db.verify(first, NS).code is ReplyCode.REPLAYED
        assert stored(db)[2] == 1


def _rows(db: SecurityAssociationDB) -> int:
    count: int = db._conn.execute("SELECT count(*) FROM sa_window").fetchone()[0]
    return count


def test_an_exact_window_read_with_ceilings_counts_its_gaps_as_used(
    key_dir: Path, state_path: Path, onboard: Signer
) -> None:
    """An exact window has gaps it would still accept; a ceiling never reopens them."""
    payloads = [onboard.sign_bytes(stop(f"c{i}"), NS) for i in range(3)]
    with SecurityAssociationDB.from_files([key_dir], state_path) as exact:
        assert exact.verify(payloads[2], NS).ok  # 3 accepted, 1 and 2 not yet
    with arm(key_dir, state_path) as ceilings:
        assert ceilings.verify(payloads[0], NS).code is ReplyCode.REPLAYED
    with arm(key_dir, state_path) as ceilings:
        onboard.new_block()
        assert ceilings.verify(onboard.sign_bytes(stop("x"), NS), NS).ok
    with SecurityAssociationDB.from_files([key_dir], state_path) as exact_again:
        assert exact_again.verify(payloads[1], NS).code is ReplyCode.REPLAYED  # <= ceiling


def test_one_process_at_a_time_holds_a_file_with_ceilings(
    key_dir: Path, state_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two would each keep a window in memory and could both accept one number."""
    monkeypatch.setattr(store, "BUSY_TIMEOUT_MS", 100)
    with arm(key_dir, state_path):
        with pytest.raises(ValueError, match="another process holds it"):
            arm(key_dir, state_path)
        with pytest.raises(ValueError, match="locked"):
            SecurityAssociationDB.from_files([key_dir], state_path)
    with arm(key_dir, state_path):  # closed: free again
        pass


def test_a_signer_with_a_clock_starts_its_blocks_on_a_boundary(
    key_dir: Path, tmp_path: Path
) -> None:
    key = key_dir / "onboard.key.json"
    now = [1767225600.000123]  # 1767225600000123 us: the next block starts at ...0201
    with Signer.from_key_file(key, tmp_path / "a.sqlite", clock=lambda: now[0], reserve=100) as s:
        assert [s.next_seq() for _ in range(2)] == [1767225600000201, 1767225600000202]
        assert s.last_seq == 1767225600000300
        s.new_block()
        assert s.next_seq() == 1767225600000301  # the clock is behind: the next block


def test_the_arm_link_starts_a_new_block_when_the_arm_is_back_or_refuses_a_number(
    onboard: Signer,
) -> None:
    link = ArmLink(onboard, NS)
    request = QueryArmState(msgs.StateRequest(id="q"))

    def next_seq() -> int:
        return seq_of(link.payload(request, b""))

    assert next_seq() == 1
    link.arm_back()
    assert next_seq() == R + 1
    replayed = msgs.Ack(id="q", code=ReplyCode.REPLAYED, message="sequence number ...")
    link.on_reply(msgs.encode(replayed))
    assert next_seq() == 2 * R + 1
    feedback = next(m for m in examples()["arm_feedback"] if isinstance(m, msgs.ArmFeedback))
    for other in [
        msgs.Ack(id=feedback.id, code=ReplyCode.REPLAYED, message="already ran", feedback=feedback),
        msgs.Ack(id="c", code=ReplyCode.OK, message="accepted"),
        msgs.Ack(id="c", code=ReplyCode.BUSY, message="executing c0"),
    ]:
        link.on_reply(msgs.encode(other))
    link.on_reply(b"not an ack")
    assert next_seq() == 2 * R + 2  # the same block: the number was not refused
    ArmLink(None, NS).on_reply(msgs.encode(replayed))  # unsigned: nothing to move
