"""Security associations and their key files.

A security association (SA, as in CCSDS SDLS) is what a sender and a receiver share for
one link: an SPI that names it on the wire, a 32-byte secret key, the MAC algorithm, a role
(what it may command, `roles.py`) and a validity period. The sequence-number state is not
here: the receiver keeps its window in `SecurityAssociationDB`, the sender its next number
in `Signer`, each in its own SQLite file.

A key file holds one SA as JSON, mode 0600:

    {"format": "oos.key/1", "spi": 1, "role": "operator", "algorithm": "HMAC-SHA-256",
     "key": "<64 hex digits>", "label": "ground-1",
     "valid_from": "2026-01-01T00:00:00Z", "retire_at": null}

`valid_from` / `retire_at` (ISO 8601, UTC; null = always / never) make rotation possible:
a new SPI valid from T0 is accepted next to the old one until the old one retires at T1.
The same file goes to the sender and to the receiver (it is a shared secret). Loading
refuses a file that group or others can read or write, and names the file and field of
any mistake. `list_keys` describes key files without ever showing a key.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import json
import re
import secrets
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oos.security.files import SecretFileError, check_private, write_new_secret
from oos.security.roles import Role

__all__ = [
    "ALGORITHM",
    "KEY_FILE_FORMAT",
    "SPI_MAX",
    "KeyInfo",
    "SecurityAssociation",
    "key_files_in",
    "list_keys",
    "load_key_file",
    "load_key_files",
    "new_key_file",
]

KEY_FILE_FORMAT = "oos.key/1"
ALGORITHM = "HMAC-SHA-256"
KEY_BYTES = 32
SPI_MAX = 0xFFFF
"""SPIs are 1..65535 (16 bits, as in SDLS; 0 is reserved)."""

_HEX_KEY = re.compile(r"^[0-9a-f]{64}$")
_FIELDS = {"format", "spi", "role", "algorithm", "key", "label", "valid_from", "retire_at"}


@dataclass(frozen=True)
class SecurityAssociation:
    """One SA: SPI, key, algorithm, role and validity (seconds since the UNIX epoch)."""

    spi: int
    key: bytes = field(repr=False)
    role: Role
    algorithm: str = ALGORITHM
    label: str = ""
    valid_from: float | None = None
    retire_at: float | None = None

    def __post_init__(self) -> None:
        check_spi(self.spi)
        if len(self.key) != KEY_BYTES:
            raise ValueError(f"SPI {self.spi}: key must be {KEY_BYTES} bytes, got {len(self.key)}")
        if self.algorithm != ALGORITHM:
            raise ValueError(f"SPI {self.spi}: algorithm must be {ALGORITHM}, got {self.algorithm}")
        if (
            self.valid_from is not None
            and self.retire_at is not None
            and self.retire_at <= self.valid_from
        ):
            raise ValueError(f"SPI {self.spi}: retire_at must be after valid_from")

    def usable_at(self, now: float) -> str | None:
        """None when the SA may be used at `now`, else why not (for the refusal)."""
        if self.valid_from is not None and now < self.valid_from:
            return f"SPI {self.spi} is not valid before {format_time(self.valid_from)}"
        if self.retire_at is not None and now >= self.retire_at:
            return f"SPI {self.spi} retired at {format_time(self.retire_at)}"
        return None

    @property
    def check_value(self) -> str:
        """8 hex digits that identify the key without revealing it (compare two copies)."""
        return hmac.digest(self.key, b"oos.key-check/1", hashlib.sha256)[:4].hex()


@dataclass(frozen=True)
class KeyInfo:
    """What `list_keys` shows of a key file: everything but the key."""

    path: Path
    spi: int
    role: Role
    algorithm: str
    label: str
    valid_from: float | None
    retire_at: float | None
    check_value: str

    def line(self) -> str:
        """One line for a listing."""
        frm = format_time(self.valid_from) if self.valid_from is not None else "always"
        until = format_time(self.retire_at) if self.retire_at is not None else "never"
        label = f" label={self.label}" if self.label else ""
        return (
            f"spi={self.spi} role={self.role} {self.algorithm} check={self.check_value} "
            f"valid_from={frm} retire_at={until}{label}  {self.path}"
        )


def check_spi(spi: object) -> int:
    """An SPI is an integer 1..65535."""
    if type(spi) is not int or not 1 <= spi <= SPI_MAX:
        raise ValueError(f"spi must be an integer 1..{SPI_MAX}, got {spi!r}")
    return spi


def format_time(t: float) -> str:
    """ISO 8601 UTC with a Z, to the second (the key-file form)."""
    return dt.datetime.fromtimestamp(t, dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def parse_time(text: str) -> float:
    """Seconds since the epoch from ISO 8601; a time without a zone is refused."""
    stamp = dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    if stamp.tzinfo is None:
        raise ValueError(f"time {text!r} has no time zone; write it in UTC with a Z")
    return stamp.timestamp()


def new_key_file(
    path: Path,
    spi: int,
    role: Role | str,
    label: str = "",
    valid_from: float | None = None,
    retire_at: float | None = None,
) -> SecurityAssociation:
    """Make a fresh random key and write it to a new key file (mode 0600, never overwrites).

    Returns the SA written, so a caller can print its check value.
    """
    sa = SecurityAssociation(
        spi=check_spi(spi),
        key=secrets.token_bytes(KEY_BYTES),
        role=Role(role),
        label=label,
        valid_from=valid_from,
        retire_at=retire_at,
    )
    write_new_secret(Path(path), _key_file_text(sa).encode("utf-8"))
    return sa


def _key_file_text(sa: SecurityAssociation) -> str:
    doc = {
        "format": KEY_FILE_FORMAT,
        "spi": sa.spi,
        "role": str(sa.role),
        "algorithm": sa.algorithm,
        "key": sa.key.hex(),
        "label": sa.label,
        "valid_from": None if sa.valid_from is None else format_time(sa.valid_from),
        "retire_at": None if sa.retire_at is None else format_time(sa.retire_at),
    }
    return json.dumps(doc, indent=2) + "\n"


def load_key_file(path: Path) -> SecurityAssociation:
    """Read one key file; refuse it when others can access it or a field is wrong."""
    path = Path(path)
    check_private(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SecretFileError(f"{path}: not a JSON key file: {e}") from None
    if not isinstance(doc, dict):
        raise SecretFileError(f"{path}: a key file is a JSON object")
    return _parse(path, doc)


def _parse(path: Path, doc: dict[str, Any]) -> SecurityAssociation:
    def bad(name: str, why: str) -> SecretFileError:
        return SecretFileError(f"{path}: field `{name}`: {why}")

    unknown = set(doc) - _FIELDS
    if unknown:
        raise bad(sorted(unknown)[0], "unknown field")
    if doc.get("format") != KEY_FILE_FORMAT:
        raise bad("format", f"expected {KEY_FILE_FORMAT!r}, got {doc.get('format')!r}")
    for name in ("spi", "role", "key"):
        if name not in doc:
            raise bad(name, "missing")
    try:
        spi = check_spi(doc["spi"])
    except ValueError as e:
        raise bad("spi", str(e)) from None
    try:
        role = Role(doc["role"])
    except ValueError:
        raise bad(
            "role", f"expected one of {[str(r) for r in Role]}, got {doc['role']!r}"
        ) from None
    algorithm = doc.get("algorithm", ALGORITHM)
    if algorithm != ALGORITHM:
        raise bad("algorithm", f"only {ALGORITHM} is supported, got {algorithm!r}")
    key = doc["key"]
    if not isinstance(key, str) or not _HEX_KEY.match(key):
        raise bad("key", "expected 64 lower-case hex digits (32 bytes)")
    label = doc.get("label", "")
    if not isinstance(label, str):
        raise bad("label", "expected a string")
    times: dict[str, float | None] = {}
    for name in ("valid_from", "retire_at"):
        value = doc.get(name)
        if value is None:
            times[name] = None
        elif isinstance(value, str):
            try:
                times[name] = parse_time(value)
            except ValueError as e:
                raise bad(name, f"not an ISO 8601 UTC time: {e}") from None
        else:
            raise bad(name, "expected an ISO 8601 time or null")
    try:
        return SecurityAssociation(
            spi=spi,
            key=bytes.fromhex(key),
            role=role,
            algorithm=algorithm,
            label=label,
            valid_from=times["valid_from"],
            retire_at=times["retire_at"],
        )
    except ValueError as e:
        raise SecretFileError(f"{path}: {e}") from None


def key_files_in(source: Path) -> list[Path]:
    """The key files a path names: the file itself, or every `*.key.json` in a directory."""
    source = Path(source)
    if source.is_dir():
        return sorted(source.glob("*.key.json"))
    return [source]


def load_key_files(sources: Iterable[Path]) -> dict[int, SecurityAssociation]:
    """SAs by SPI from files and directories; two files with one SPI is an error."""
    out: dict[int, SecurityAssociation] = {}
    where: dict[int, Path] = {}
    for source in sources:
        for path in key_files_in(source):
            sa = load_key_file(path)
            if sa.spi in out:
                raise SecretFileError(f"{path}: SPI {sa.spi} is also in {where[sa.spi]}")
            out[sa.spi], where[sa.spi] = sa, path
    return out


def list_keys(sources: Iterable[Path]) -> list[KeyInfo]:
    """Describe key files (SPI, role, validity, check value); never returns a key."""
    infos: list[KeyInfo] = []
    for source in sources:
        for path in key_files_in(source):
            sa = load_key_file(path)
            infos.append(
                KeyInfo(
                    path=path,
                    spi=sa.spi,
                    role=sa.role,
                    algorithm=sa.algorithm,
                    label=sa.label,
                    valid_from=sa.valid_from,
                    retire_at=sa.retire_at,
                    check_value=sa.check_value,
                )
            )
    return sorted(infos, key=lambda i: (i.spi, str(i.path)))
