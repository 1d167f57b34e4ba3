"""Writing files so that nothing is half-written, and reading files with limits.

A write goes to a temporary file in the same directory, then an atomic rename
over the target: an error or Ctrl-C in the middle leaves the previous file
(or none), never a truncated one. Only a regular file is ever replaced, and
the result keeps its mode (or gets the umask's)."""

from __future__ import annotations

import os
import stat
import tempfile
import threading
from pathlib import Path

from .errors import OutputError

__all__ = ["atomic_write", "atomic_write_text", "read_limited", "target_mode"]


_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    with _UMASK_LOCK:                 # os.umask can only be read by setting it
        old = os.umask(0o077)
        os.umask(old)
    return old


def target_mode(path: Path) -> int:
    """The mode the written file gets: an existing file's own, else 0666 minus the umask
    (as open() would give). A target that exists and is not a regular file is refused."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return 0o666 & ~_umask()
    if not stat.S_ISREG(st.st_mode):
        what = ("a symbolic link" if stat.S_ISLNK(st.st_mode) else "a directory"
                if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "not a regular file")
        raise OutputError(f"{path}: {what}; refusing to replace it with a file")
    return stat.S_IMODE(st.st_mode)


def atomic_write(path, write) -> Path:
    """Call ``write(tmp_path)`` and rename the result to `path`: a temporary file in the
    target's directory, renamed over a regular file only (a device, FIFO, directory or
    symlink at `path` is refused), with the mode of the file it replaces or, for a new
    file, the one the umask gives."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = target_mode(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, mode)
        target_mode(path)             # still refused if something else appeared meanwhile
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def read_limited(path, max_bytes: int, error) -> str:
    """The UTF-8 text of a regular file of at most `max_bytes`, or `error` (a TwoDOFError
    class) naming the file: a device, FIFO or directory, a file too large, bytes that
    are not UTF-8, or an OSError."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise error(f"{path}: not a regular file")
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise error(f"cannot read {path}: {e.strerror or e}") from None
    if len(data) > max_bytes:
        raise error(f"{path}: larger than {max_bytes} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start})") from None
