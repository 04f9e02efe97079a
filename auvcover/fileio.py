"""Atomic output: write to a temporary file beside the target, then rename.

A failed or interrupted command never leaves a half-written output, and never destroys a
previous good one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import OutputError

__all__ = ["check_output_path", "atomic_path", "atomic_write_text", "atomic_write_bytes"]


def check_output_path(path: str | os.PathLike[str], flag: str | None = None) -> Path:
    """Fail early, before any work, when ``path``'s folder does not exist or is not writable."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    where = f"{flag} {p}" if flag else str(p)
    if not parent.is_dir():
        raise OutputError(f"folder {parent} does not exist", where=where, hint="create it first")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"folder {parent} is not writable", where=where)
    if p.is_dir():
        raise OutputError("is a folder, expected a file path", where=where)
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], flag: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it over ``path`` on success."""
    target = check_output_path(path, flag)
    where = f"{flag} {target}" if flag else str(target)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=".part", dir=target.parent or "."
        )
    except OSError as exc:  # e.g. a read-only or pseudo file system that os.access allows
        raise OutputError(f"cannot create a file there: {exc.strerror}", where=where) from None
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp creates 0600; outputs get the usual permissions (0666 minus the umask)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    except OSError as exc:  # disk full, quota, the folder removed meanwhile: nothing is left
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise OutputError(f"cannot write: {exc.strerror or exc}", where=where) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str, flag: str | None = None) -> Path:
    with atomic_path(path, flag) as tmp:
        tmp.write_text(text)
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, flag: str | None = None) -> Path:
    with atomic_path(path, flag) as tmp:
        tmp.write_bytes(data)
    return Path(path)
