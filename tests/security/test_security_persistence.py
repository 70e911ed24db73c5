"""A restart, even a `kill -9` right after `verify` returned, never reopens the window;
a restarted signer never reuses a number."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any

from oos.msgs import ReplyCode
from oos.security import SecurityAssociationDB, Signer

NS = "oos/servicer1"
SignerFactory = Callable[[str], Signer]
Cmd = Callable[..., dict[str, Any]]

_VERIFY_THEN_HANG = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from oos.security import SecurityAssociationDB
    db = SecurityAssociationDB.from_files([Path(sys.argv[1])], Path(sys.argv[2]))
    verdict = db.verify(Path(sys.argv[3]).read_bytes(), sys.argv[4])
    print(verdict.code, flush=True)
    time.sleep(60)  # killed here: no close, no clean shutdown
    """
)


def test_a_new_database_over_the_same_files_refuses_old_numbers(
    key_dir: Path, state_path: Path, signer: SignerFactory, command: Cmd
) -> None:
    s = signer("operator")
    payloads = [s.sign_bytes(command("pause", f"c-{i}"), NS) for i in range(3)]
    crashed = SecurityAssociationDB.from_files([key_dir], state_path)
    assert crashed.verify(payloads[0], NS).ok and crashed.verify(payloads[2], NS).ok
    # No close: the new database reads only what the first one committed.
    with SecurityAssociationDB.from_files([key_dir], state_path) as again:
        assert again.verify(payloads[0], NS).code is ReplyCode.REPLAYED
        assert again.verify(payloads[2], NS).code is ReplyCode.REPLAYED
        assert again.verify(payloads[1], NS).ok  # reordered, never seen: still accepted once
        assert again.window(1).highest == 3
    assert crashed.verify(payloads[1], NS).code is ReplyCode.REPLAYED  # it sees the other's commit
    crashed.close()


def test_a_verify_survives_sigkill_right_after_it_returned(
    key_dir: Path, state_path: Path, signer: SignerFactory, command: Cmd, tmp_path: Path
) -> None:
    payload = signer("operator").sign_bytes(command("abort"), NS)
    (tmp_path / "payload.json").write_bytes(payload)
    args = [str(key_dir), str(state_path), str(tmp_path / "payload.json"), NS]
    proc = subprocess.Popen(
        [sys.executable, "-c", _VERIFY_THEN_HANG, *args],
        stdout=subprocess.PIPE,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )
    try:
        assert proc.stdout is not None
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready, "the verifying process printed nothing within 60 s"
        line = proc.stdout.readline().decode().strip()  # printed once verify has returned
        assert line == "OK"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        if proc.stdout is not None:
            proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    with SecurityAssociationDB.from_files([key_dir], state_path) as after:
        verdict = after.verify(payload, NS)
        assert verdict.code is ReplyCode.REPLAYED


def test_a_restarted_signer_continues_after_its_last_number(
    key_dir: Path, tmp_path: Path, command: Cmd
) -> None:
    state = tmp_path / "ground" / "op.seq.sqlite"
    first = Signer.from_key_file(key_dir / "operator.key.json", state, clock=None)
    assert [first.sign(command("pause"), NS)["auth"]["seq"] for _ in range(3)] == [1, 2, 3]
    with Signer.from_key_file(key_dir / "operator.key.json", state, clock=None) as again:
        assert again.sign(command("pause"), NS)["auth"]["seq"] == 4
        again.advance_to(2)  # never moves back
        assert again.last_seq == 4
        again.advance_to(10)
        assert again.sign(command("pause"), NS)["auth"]["seq"] == 11
    assert first.sign(command("pause"), NS)["auth"]["seq"] == 12  # two processes share one file
    first.close()


def test_a_signer_with_a_clock_starts_at_the_microsecond_and_stays_monotonic(
    key_dir: Path, tmp_path: Path, command: Cmd
) -> None:
    """A ground that lost its state file still moves ahead of every number it used."""
    now = [1767225600.0]
    key = key_dir / "operator.key.json"
    with Signer.from_key_file(key, tmp_path / "a.sqlite", clock=lambda: now[0]) as s:
        assert s.next_seq() == 1767225600_000000
        assert s.next_seq() == 1767225600_000001  # same clock reading: still +1
    now[0] += 1.0
    with Signer.from_key_file(key, tmp_path / "lost-and-new.sqlite", clock=lambda: now[0]) as s:
        assert s.next_seq() == 1767225601_000000


def test_the_default_signer_state_sits_next_to_the_key(key_dir: Path) -> None:
    with Signer.from_key_file(key_dir / "operator.key.json") as s:
        assert s.state_path == key_dir / "operator.key.json.seq.sqlite"
        assert s.state_path.exists()


def test_a_signer_reserving_blocks_skips_the_unused_rest_after_a_restart(
    key_dir: Path, tmp_path: Path, command: Cmd
) -> None:
    state, key = tmp_path / "onboard.sqlite", key_dir / "onboard.key.json"
    with Signer.from_key_file(key, state, clock=None, reserve=10) as s:
        assert [s.next_seq() for _ in range(12)] == list(range(1, 13))
        assert s.last_seq == 20  # two blocks reserved on disk
    with Signer.from_key_file(key, state, clock=None, reserve=10) as again:
        assert again.next_seq() == 21
