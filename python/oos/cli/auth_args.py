"""The authentication options every node command starts with: `--keys DIR`, repeatable.

`oos exec` (telecommands) and `oos sim` (arm requests) both verify signed commands
against key files; `auth_arguments` opens their option group and adds `--keys` the same
way, and each command adds the rest of its options (windows, `--insecure`) to the group.
Kept free of `oos.security` imports, so building the command line stays fast.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["auth_arguments"]


def auth_arguments(p: argparse.ArgumentParser, keys_help: str) -> argparse._ArgumentGroup:
    """The "authentication" group of `p` with `--keys DIR` (a list, empty without)."""
    group = p.add_argument_group("authentication (docs/security.md)")
    group.add_argument(
        "--keys", type=Path, action="append", default=[], metavar="DIR", help=keys_help
    )
    return group
