"""Writing files so that nothing is half-written, and reading files with limits.

A write goes to a temporary file in the same directory, then an atomic rename
over the target: an error or Ctrl-C in the middle leaves the previous file
(or none), never a truncated one. Only a regular file is ever replaced, and
the result keeps its mode (or gets the umask's)."""

from __future__ import annotations

import os
import re
import stat
import tempfile
import threading
from pathlib import Path

from .errors import OutputError

__all__ = ["atomic_write", "atomic_write_text", "check_user_target", "open_regular", "read_limited",
           "target_mode", "safe_name"]


def safe_name(text: str, default: str = "scenario") -> str:
    """A name from a file made safe as one path component: letters, digits, '.', '_',
    '-' (others become '_'), no leading dot, at most 64 characters."""
    s = re.sub(r"[^A-Za-z0-9._-]", "_", str(text)).lstrip(".")[:64]
    return s or default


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


#: what every file twodof writes to a path the user names carries in its first or last
#: 64 KiB: the controller file's first line, the C export's header comment, the producer
#: field of a PNG, PDF, SVG or (E)PS figure. A file without one is the user's and is not
#: replaced (a file that merely mentions twodof, a script that imports it, is the user's)
SIGNATURES = (
    re.compile(rb"\A# twodof controller file\."),
    re.compile(rb"\A/\* [A-Za-z0-9_]+\.[ch]: .{0,300}?[Gg]enerated by twodof", re.S),
    re.compile(rb"tEXtSoftware\x00twodof \d"),
    re.compile(rb"/Creator \(twodof \d"),
    re.compile(rb"<dc:creator>\s*<cc:Agent>\s*<dc:title>twodof \d"),
    re.compile(rb"%%Creator: twodof \d"),
    # what twodof excite and twodof identify write: scenarios, robot files, URDF copies,
    # sweep files and the page
    re.compile(rb"\A# twodof (?:robot file|excitation scenario|identified scenario|identify "
               rb"sweep)\."),
    re.compile(rb"\A(?:<\?xml[^>]{0,100}\?>\s*)?<!-- twodof (?:robot file|identify page)"),
)
_EDGE = 65536


def written_by_twodof(path) -> bool:
    """Whether the regular file at `path` carries one of twodof's SIGNATURES (above)."""
    try:
        with open_regular(path, OutputError) as f:
            head = f.read(_EDGE)
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(size - _EDGE, 0))
            tail = f.read(_EDGE)
    except OSError:
        return False
    return any(sig.search(part) for sig in SIGNATURES for part in (head, tail))


def check_user_target(path: Path) -> None:
    """A path the user named on the command line: its directory must exist (a typo is
    not a tree of new directories), and a file already there is replaced only if twodof
    wrote it."""
    if not path.parent.is_dir():
        raise OutputError(f"{path}: no directory {path.parent}; create it first")
    if os.path.lexists(path):
        target_mode(path)                            # refuses devices, FIFOs, symlinks
        if not written_by_twodof(path):
            raise OutputError(f"{path} exists and twodof did not write it; refusing to "
                              "overwrite it (remove it or choose another name)")


def atomic_write(path, write, *, user_path: bool = False) -> Path:
    """Call ``write(tmp_path)`` and rename the result to `path`: a temporary file in the
    target's directory, renamed over a regular file only (a device, FIFO, directory or
    symlink at `path` is refused), with the mode of the file it replaces or, for a new
    file, the one the umask gives. With `user_path` (a file named by the user),
    :func:`check_user_target` applies; else missing directories are created."""
    path = Path(path)
    if user_path:
        check_user_target(path)
    else:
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


def atomic_write_text(path, text: str, *, user_path: bool = False) -> Path:
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"),
                        user_path=user_path)


def open_regular(path, error, *, follow_symlinks: bool = True):
    """`path` opened for binary reading if it is a regular file, else `error` naming it.

    Opened with O_NONBLOCK first: a plain open() of a FIFO waits for a writer forever,
    so the check has to come from fstat on a descriptor that did not block. Without
    `follow_symlinks`, a symbolic link at `path` is an OSError (ELOOP), not followed.
    """
    path = Path(path)
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC
    fd = os.open(path, flags if follow_symlinks else flags | os.O_NOFOLLOW)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise error(f"{path}: not a regular file")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_limited(path, max_bytes: int, error) -> str:
    """The UTF-8 text of a regular file of at most `max_bytes`, or `error` (a TwoDOFError
    class) naming the file: a device, FIFO or directory, a file too large, bytes that
    are not UTF-8, or an OSError."""
    path = Path(path)
    try:
        with open_regular(path, error) as f:
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise error(f"cannot read {path}: {e.strerror or e}") from None
    if len(data) > max_bytes:
        raise error(f"{path}: larger than {max_bytes} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start})") from None
