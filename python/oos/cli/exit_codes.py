"""The exit codes of `oos`, in one table, and the error that carries one to `oos.cli.main`.

A command returns `ExitCode.OK` or raises: a `ValueError` or `OSError` (bad input: the
message names the file, entry and field) becomes `BAD_INPUT`; a `CommandError` carries its
own code. `oos.cli.main` prints every error the same way, `oos <command>: error: <message>`
on standard error, and returns the code.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum


class ExitCode(IntEnum):
    """What `oos` returns to the shell."""

    OK = 0
    ERROR = 1
    """Something did not work out: no reply from the executive, a run that did not end as
    expected, a recording whose replay diverges, or an unexpected failure inside oos."""
    BAD_INPUT = 2
    """A file, argument or port that cannot be used; the message says which."""
    NO_PLAN = 3
    """The input is fine but no plan exists (or the executive refused the goal as
    infeasible); the message says why (`oos plan`: after `infeasible:` when it is proved)."""
    INJECTED_CRASH = 17
    """`oos sim --crash-at N`: the simulated arm node killed itself on purpose, right after
    accepting command N, to test the executive's recovery. A value no other failure gives, so
    a test tells the injected crash from a real one."""
    CTRL_C = 130
    """Interrupted (SIGINT), as a shell reports it (128 + 2)."""


class CommandError(Exception):
    """A command ends without success: `code` for the shell, `message` for the one error
    line, `detail` for lines that follow it (a failure path, say)."""

    def __init__(self, code: ExitCode, message: str, detail: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
        self.detail = tuple(detail)
