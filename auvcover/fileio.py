"""Atomic output: write to a temporary file beside the target, then rename.

A failed or interrupted command never leaves a half-written output, and never destroys a
previous good one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

from .errors import OutputError

__all__ = [
    "check_output_path",
    "check_distinct_outputs",
    "same_file",
    "atomic_path",
    "atomic_write_text",
    "atomic_write_bytes",
]


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether two paths name the same file (the same inode when both exist, else the same
    resolved path: ``x.xyz``, ``./x.xyz`` and a symlink to it are one file)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        pass
    try:
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, RuntimeError):  # a symlink loop
        return False


def check_distinct_outputs(outputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse two outputs (flag → path) that are the same file: one would overwrite the other."""
    given = [(flag, p) for flag, p in outputs.items() if p is not None]
    for i, (flag_a, a) in enumerate(given):
        for flag_b, b in given[i + 1 :]:
            if same_file(a, b):
                raise OutputError(
                    f"is the same file as {flag_b} {b}; one output would replace the other",
                    where=f"{flag_a} {a}",
                    hint="give each output its own path",
                )


def check_output_path(
    path: str | os.PathLike[str],
    flag: str | None = None,
    *,
    inputs: Iterable[str | os.PathLike[str]] = (),
    special: bool = False,
) -> Path:
    """Fail early, before any work, when ``path`` cannot or must not be written.

    Refused: a missing or read-only folder, a folder as the path, a path that is one of
    ``inputs`` (writing it would destroy the input), and, unless ``special``, an existing
    path that is not a regular file (``/dev/null``, a pipe): the output is renamed into
    place, which would replace the device node. With ``special``, such a path is written in
    place by :func:`atomic_path`.
    """
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    where = f"{flag} {p}" if flag else str(p)
    for src in inputs:
        if not str(src).startswith("builtin:") and same_file(p, src):
            raise OutputError(
                f"is the input file {src}; writing it would destroy the input",
                where=where,
                hint="give another output path",
            )
    if not parent.is_dir():
        raise OutputError(f"folder {parent} does not exist", where=where, hint="create it first")
    if p.is_dir():
        raise OutputError("is a folder, expected a file path", where=where)
    if p.exists() and not p.is_file():
        if not special:
            raise OutputError(
                "is not a regular file (a device, pipe or socket)",
                where=where,
                hint="give a file path",
            )
        if not os.access(p, os.W_OK):
            raise OutputError("is not writable", where=where)
        return p
    if not os.access(parent, os.W_OK):
        raise OutputError(f"folder {parent} is not writable", where=where)
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], flag: str | None = None) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it over ``path`` on success.

    An existing target that is not a regular file (``/dev/null``, ``/dev/full``, a pipe) is
    yielded itself and written in place: renaming over it would replace the device node.
    """
    target = check_output_path(path, flag, special=True)
    where = f"{flag} {target}" if flag else str(target)
    if target.exists() and not target.is_file():
        try:
            yield target
        except OSError as exc:  # /dev/full: no space left on device
            raise OutputError(f"cannot write: {exc.strerror or exc}", where=where) from None
        return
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
