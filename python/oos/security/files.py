"""Secret files: created atomically with mode 0600, refused when others can read them.

Keys (telecommand keys, TLS private keys) are written once and never overwritten: a
second `new` with the same path is an error, so an operator cannot destroy a key that is
still in use by mistake. The file appears complete or not at all: the text goes to a
temporary file in the same directory (created with O_EXCL and mode 0600), is flushed to
disk, and is then hard-linked to its name, which fails if the name exists.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["SecretFileError", "check_private", "write_new_secret"]


class SecretFileError(ValueError):
    """A secret file that cannot be used; the message names the file and says why."""


def write_new_secret(path: Path, data: bytes) -> None:
    """Create `path` with `data`, mode 0600, atomically; refuse if `path` exists."""
    path = Path(path)
    if path.exists():
        raise SecretFileError(f"{path}: already exists; refusing to overwrite a key")
    directory = path.parent if str(path.parent) else Path(".")
    directory.mkdir(mode=0o700, parents=True, exist_ok=True)  # a new key directory is private
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        os.fchmod(fd, 0o600)  # mkstemp already uses 0600; state it against any umask
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise SecretFileError(f"{path}: already exists; refusing to overwrite a key") from None
        _fsync_dir(directory)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def check_private(path: Path) -> None:
    """Raise SecretFileError unless `path` is a regular file only its owner can access."""
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise SecretFileError(f"{path}: no such key file") from None
    if not stat.S_ISREG(st.st_mode):
        raise SecretFileError(f"{path}: not a regular file")
    mode = stat.S_IMODE(st.st_mode)
    if mode & 0o077:
        raise SecretFileError(
            f"{path}: key file is accessible by group or others (mode {mode:04o}); "
            f"a key must be private: chmod 600 {path}"
        )


def _fsync_dir(directory: Path) -> None:
    """Make the new directory entry durable (POSIX; a no-op where unsupported)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
