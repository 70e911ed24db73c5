"""Verification cost of a signed telecommand: the pure check and the real, durable path.

1. check: what `verify` does before it touches the database: parse the payload, check it is
   canonical, read `auth`, recompute the HMAC-SHA-256 and compare it in constant time.
2. verify: `SecurityAssociationDB.verify` as a node calls it: the check, then the window
   read and update in one SQLite transaction committed with `synchronous=FULL` (an fsync),
   then the role. This is the cost per accepted command. For comparison only, the same
   with `synchronous=OFF` (not durable): the SQLite work without the fsync; and with the
   arm's block ceilings (`block=BLOCK`: the window in memory, one committed ceiling per
   block of numbers).
3. sign: `Signer.sign_bytes`, which commits the sender's counter first (also an fsync),
   and with `reserve=64`, which commits once per block of 64 numbers.

Median and p99 in microseconds per telecommand, for a goal with two placements. The
commit cost is the disk's fsync latency: run with `--dir` on the disk the node will use.

Run: .venv/bin/python bench/verify.py [--dir DIR] [--json]
"""

from __future__ import annotations

import argparse
import hmac
import json
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from oos.security import (
    SecurityAssociationDB,
    Signer,
    canonical_bytes,
    compute_mac,
    new_key_file,
    sign,
)
from oos.security.keys import load_key_file
from oos.security.verdict import AuthFields, parse_signed, read_auth
from oos.security.window import BLOCK

NS = "oos/servicer1"
GOAL = {
    "schema": "oos.tc/2",
    "kind": "goal",
    "id": "g-1",
    "sender": "ground-1",
    "placements": [
        {"module": "M9", "cell": [9, 0, 0], "orientation": [0, 0, 90]},
        {"module": "M3", "cell": [-1, 2, 0], "orientation": [0, 0, 0]},
    ],
}


def timed(fn: Callable[[int], object], n: int) -> list[float]:
    """Microseconds of each of `n` calls fn(0), fn(1), ..."""
    out = []
    for i in range(n):
        t = time.perf_counter()
        fn(i)
        out.append((time.perf_counter() - t) * 1e6)
    return out


def summary(name: str, samples: list[float]) -> dict[str, float | str | int]:
    ordered = sorted(samples)
    return {
        "name": name,
        "n": len(samples),
        "median_us": round(statistics.median(ordered), 1),
        "p99_us": round(ordered[int(0.99 * (len(ordered) - 1))], 1),
    }


def verification(
    d: Path, command: dict[str, Any], n: int, checks: int = 20_000
) -> tuple[dict[str, dict[str, float | str | int]], int]:
    """Microseconds per telecommand of the verification of `command` (signed afresh with
    numbers 1, 2, ... by a new operator key in `d`): `check` (parse, canonical form, auth,
    HMAC, constant-time compare: no database), `verify` (the real path, the window committed
    with synchronous=FULL), `verify_no_fsync` (the same with synchronous=OFF: the window's
    SQLite work without its fsync) and `verify_blocks` (the arm's block ceilings); and the
    size of the signed payload in bytes."""
    new_key_file(d / "op.key.json", 1, "operator")
    sa = load_key_file(d / "op.key.json")
    count = max(n, checks)
    payloads = [
        canonical_bytes(sign(dict(command, id=f"g-{i}"), sa, NS, i + 1)) for i in range(count)
    ]

    def check(i: int) -> bool:
        parsed = parse_signed(payloads[i])
        assert isinstance(parsed, dict)
        auth = read_auth(parsed)
        assert isinstance(auth, AuthFields)
        return hmac.compare_digest(compute_mac(sa.key, parsed, NS), auth.mac)

    def verify_with(db: SecurityAssociationDB) -> Callable[[int], None]:
        def verify(i: int) -> None:
            assert db.verify(payloads[i], NS).ok

        return verify

    out = {"check": summary("check (parse, canonical, HMAC; no database)", timed(check, checks))}
    with SecurityAssociationDB.from_files([d / "op.key.json"], d / "sa.sqlite") as db:
        durable = timed(verify_with(db), n)
    out["verify"] = summary("verify (check + window commit, synchronous=FULL)", durable)
    with SecurityAssociationDB.from_files([d / "op.key.json"], d / "off.sqlite") as db:
        db._conn.execute("PRAGMA synchronous=OFF")  # comparison only: not durable
        no_fsync = timed(verify_with(db), n)
    out["verify_no_fsync"] = summary("verify, synchronous=OFF (SQLite without fsync)", no_fsync)
    with SecurityAssociationDB.from_files(
        [d / "op.key.json"], d / "blocks.sqlite", block=BLOCK
    ) as db:
        blocks = timed(verify_with(db), n)
    out["verify_blocks"] = summary(f"verify, block ceilings (a commit per {BLOCK})", blocks)
    return out, len(payloads[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, default=None, help="where the state files go")
    ap.add_argument("--n", type=int, default=2000, help="commands per durable measurement")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        d = Path(tmp)
        rows, payload_bytes = verification(d, GOAL, args.n)
        results = list(rows.values())
        sa = load_key_file(d / "op.key.json")
        with Signer(sa, d / "signer.sqlite") as signer:
            signing = timed(lambda i: signer.sign_bytes(GOAL, NS), args.n)
        results.append(summary("sign (counter commit + HMAC)", signing))
        with Signer(sa, d / "blocks.sqlite", reserve=64) as signer:
            blocks = timed(lambda i: signer.sign_bytes(GOAL, NS), args.n)
        results.append(summary("sign, reserve=64 (one commit per 64 numbers)", blocks))
    if args.json:
        print(json.dumps({"payload_bytes": payload_bytes, "results": results}))
        return
    print(f"goal telecommand, {payload_bytes} bytes signed")
    for r in results:
        print(
            f"{r['name']:<52} median {r['median_us']:>8} us   p99 {r['p99_us']:>8} us   n={r['n']}"
        )


if __name__ == "__main__":
    main()
