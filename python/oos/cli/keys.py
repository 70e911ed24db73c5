"""`oos keys new|list|certs`: telecommand keys and TLS certificates (docs/security.md).

    oos keys new --spi 1 --role operator --out keys/operator.key.json
    oos keys list keys/
    oos keys certs --out tls/ --node executive --node ground --node worker

A thin wrapper over `oos.security`: `new` writes a fresh key file (mode 0600, never
overwrites), `list` describes key files without showing a key, `certs` writes a CA and one
certificate per node for Zenoh mutual TLS.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from oos.cli.exit_codes import ExitCode
from oos.security import certs, keys
from oos.security.roles import Role


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("keys", help="make and list command keys and TLS certificates")
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")

    n = sub.add_parser("new", help="write a new key file (mode 0600)")
    n.add_argument("--spi", type=int, required=True, help=f"SPI 1..{keys.SPI_MAX}")
    n.add_argument("--role", required=True, choices=[str(r) for r in Role])
    n.add_argument("--out", type=Path, required=True, help="key file to create (*.key.json)")
    n.add_argument("--label", default="", help="who holds the key, e.g. ground-1")
    n.add_argument(
        "--valid-from", default=None, metavar="TIME", help="ISO 8601 UTC, e.g. 2026-01-01T00:00:00Z"
    )
    n.add_argument(
        "--retire-at", default=None, metavar="TIME", help="ISO 8601 UTC; refused from then on"
    )
    n.set_defaults(run=run_new)

    ls = sub.add_parser("list", help="describe key files (never shows a key)")
    ls.add_argument("paths", type=Path, nargs="+", help="key files or directories of *.key.json")
    ls.set_defaults(run=run_list)

    c = sub.add_parser("certs", help="write a CA and one TLS certificate per node")
    c.add_argument("--out", type=Path, required=True, help="TLS directory")
    c.add_argument("--node", action="append", required=True, help="node name (repeatable)")
    c.add_argument("--days", type=int, default=certs.DEFAULT_DAYS, help="validity in days")
    c.set_defaults(run=run_certs)


def _time(flag: str, text: str | None) -> float | None:
    if text is None:
        return None
    try:
        return keys.parse_time(text)
    except ValueError as e:
        raise ValueError(f"{flag}: {e}") from None


def run_new(args: argparse.Namespace) -> int:
    sa = keys.new_key_file(
        args.out,
        args.spi,
        args.role,
        label=args.label,
        valid_from=_time("--valid-from", args.valid_from),
        retire_at=_time("--retire-at", args.retire_at),
    )
    print(f"wrote {args.out}: spi={sa.spi} role={sa.role} check={sa.check_value} (mode 0600)")
    return ExitCode.OK


def run_list(args: argparse.Namespace) -> int:
    infos = keys.list_keys(args.paths)
    if not infos:
        raise ValueError(f"no key files (*.key.json) in {', '.join(map(str, args.paths))}")
    for info in infos:
        print(info.line())
    return ExitCode.OK


def run_certs(args: argparse.Namespace) -> int:
    written = certs.make_certs(args.out, args.node, days=args.days)
    for name, paths in written.items():
        print(f"{name}: {paths.certificate} {paths.private_key} (CA {paths.ca})")
    return ExitCode.OK
