"""The exit codes of `oos`, in one table (httpie's pattern)."""

from enum import IntEnum


class ExitCode(IntEnum):
    """What `oos` returns to the shell."""

    OK = 0
    ERROR = 1  # an unexpected failure inside oos
    BAD_INPUT = 2  # a file or argument that cannot be used; the message says which
    NO_PLAN = 3  # the input is fine but no plan exists; the message says why
    CTRL_C = 130
