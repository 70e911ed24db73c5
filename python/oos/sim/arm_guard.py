"""The arm's gate: every request is verified before the command desk reads a byte of it.

    guard = RequestGuard(SecurityAssociationDB.from_files([keys], windows), ns)
    refusal = guard.refusal(payload)      # None: verified, hand it to the desk
    if refusal is not None:
        reply refusal                      # an Ack: UNAUTHENTICATED, REPLAYED or FORBIDDEN

The arm accepts commands, stops and state requests only from the holder of an `onboard`
security association (docs/security.md): `SecurityAssociationDB.verify` checks, on the raw
payload, the canonical form, the SPI, the MAC over the command and the arm's namespace, the
sequence number against the SA's window (committed to disk before the request acts) and
the role. The windows are kept with block ceilings (`SecurityAssociationDB(block=BLOCK)`,
the executive's blocks of sequence numbers): one fsync per block of numbers, not per
request, and after a restart every number up to the end of the last block used is
refused. A refused request never acts and never reaches the desk, so its command id is
not remembered: only the REPLAYED of the window says "this signature was used", while a
repeated command id with a fresh signature still gets the desk's REPLAYED with the first
run's feedback.

Without keys the guard lets everything through: `oos sim --insecure` (lab only). With keys
and `insecure`, signed requests are verified all the same and unsigned ones pass.
"""

from __future__ import annotations

import argparse
import logging
import threading
from pathlib import Path
from typing import Any

from oos import msgs
from oos.cli.auth_args import auth_arguments
from oos.msgs.validate import MAX_ID_LENGTH
from oos.security.sadb import SecurityAssociationDB
from oos.security.verdict import MAX_PAYLOAD, Verdict
from oos.security.window import BLOCK

__all__ = ["RequestGuard", "add_guard_arguments", "guard_from_args"]

log = logging.getLogger("oos.sim.arm")

UNSIGNED = (
    "missing auth: the arm accepts only requests signed with an onboard key "
    "(oos exec --arm-key FILE; docs/security.md), or any with oos sim --insecure"
)


class RequestGuard:
    """Decides whether one request may reach the desk (see the module docstring)."""

    def __init__(self, sadb: SecurityAssociationDB | None, ns: str, insecure: bool = False):
        if sadb is None and not insecure:
            raise ValueError("an arm without keys must be started --insecure")
        self.sadb = sadb
        self.ns = ns
        self.insecure = insecure
        self._warned = threading.Event()

    def refusal(self, data: bytes) -> msgs.Ack | None:
        """None when the request may act; else the Ack that refuses it."""
        if self.sadb is None:
            self._warn_once()
            return None
        unsigned: dict[str, Any] = {}  # an empty payload: unsigned
        if len(data) > MAX_PAYLOAD or data.strip():  # parsed once, by `verify`: 10 us less
            verdict = self.sadb.verify(data, self.ns)
            if verdict.ok:
                return None
            if not _unsigned(verdict):
                log.warning("refused a request: %s %s", verdict.code, verdict.message)
                cid = _id(verdict.command or {})
                return msgs.Ack(id=cid, code=verdict.code, message=verdict.message)
            unsigned = verdict.command or {}
        if self.insecure:
            self._warn_once()
            return None
        log.warning("refused an unsigned request")
        return msgs.Ack(id=_id(unsigned), code=msgs.ReplyCode.UNAUTHENTICATED, message=UNSIGNED)

    def close(self) -> None:
        """Close the window database."""
        if self.sadb is not None:
            self.sadb.close()

    def _warn_once(self) -> None:
        if not self._warned.is_set():
            self._warned.set()
            log.warning("INSECURE: acted on a request it did not verify (--insecure, lab only)")


def _unsigned(verdict: Verdict) -> bool:
    """Whether a refused request carries no signature: a JSON object without `auth` or with
    `auth: null`. Else it is signed, or too broken to tell, and the verdict is the answer.
    A request without `auth` never reached the window: refusing it first moved nothing."""
    return verdict.command is not None and verdict.command.get("auth") is None


def _id(command: dict[str, Any]) -> str | None:
    """The command's `id` to echo in the refusal, when it is a usable id."""
    cid = command.get("id")
    if isinstance(cid, str) and cid and cid == cid.strip() and len(cid) <= MAX_ID_LENGTH:
        return cid
    return None


def add_guard_arguments(p: argparse.ArgumentParser) -> None:
    """`--keys`, `--sa-state`, `--insecure`: what the arm verifies requests with."""
    g = auth_arguments(
        p,
        "onboard key files (a file, or a directory of *.key.json; repeatable): the "
        "arm acts only on requests signed with one of them",
    )
    g.add_argument(
        "--sa-state",
        type=Path,
        default=None,
        metavar="FILE",
        help="SQLite file of the anti-replay windows, one arm per file (default: "
        "<--state-file>.sa.sqlite, "
        "else arm-windows-<servicer>.sqlite in the first --keys directory)",
    )
    g.add_argument(
        "--insecure",
        action="store_true",
        help="lab only: also accept unsigned requests (logged)",
    )


def guard_from_args(args: argparse.Namespace, ns: str) -> RequestGuard:
    """The guard of `--keys`/`--sa-state`/`--insecure`; raises ValueError for none."""
    if not args.keys:
        if not args.insecure:
            raise ValueError(
                "--keys DIR is needed: the arm acts only on requests signed with the onboard "
                "keys in DIR (oos keys new --role onboard); --insecure (lab only) accepts "
                "unsigned ones"
            )
        log.warning("INSECURE: no --keys, every request is accepted unverified (lab only)")
        return RequestGuard(None, ns, insecure=True)
    if args.insecure:
        log.warning("INSECURE: unsigned requests are accepted (lab only); signed ones verified")
    windows = args.sa_state or _default_windows(args)
    sadb = SecurityAssociationDB.from_files(args.keys, windows, block=BLOCK)
    if not sadb.associations:
        sadb.close()
        raise ValueError(f"--keys {' '.join(map(str, args.keys))}: no key files found")
    return RequestGuard(sadb, ns, insecure=args.insecure)


def _default_windows(args: argparse.Namespace) -> Path:
    """Where the windows live without `--sa-state` (see its help)."""
    if args.state_file is not None:
        state: Path = args.state_file
        return state.with_name(state.name + ".sa.sqlite")
    first: Path = args.keys[0]
    folder = first if first.is_dir() else first.parent
    return folder / f"arm-windows-{args.servicer}.sqlite"
