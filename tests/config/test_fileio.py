"""Atomic outputs: a failed write leaves neither a partial file nor a damaged old one."""

from __future__ import annotations

import errno
import os

import pytest

from auvcover import fileio
from auvcover.errors import OutputError


def test_write_failure_is_an_output_error_and_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "mission.yaml"
    target.write_text("old\n")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(OutputError, match="cannot write: No space left on device") as info:
        with fileio.atomic_path(target, "-o") as tmp:
            tmp.write_text("new, half written")
            monkeypatch.setattr(fileio.os, "replace", full)
    assert info.value.where == f"-o {target}"
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.yaml"]  # no .part left


def test_folder_where_no_file_can_be_created(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(fileio.tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError, match="cannot create a file there: Read-only file system"):
        fileio.atomic_write_text(tmp_path / "x.yaml", "text", "--output")
    assert list(tmp_path.iterdir()) == []
