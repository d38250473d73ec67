"""Output folders and atomic files (dffsm.files): a path that is a file, a folder not writable."""

from __future__ import annotations

import errno
import tempfile
from pathlib import Path
from typing import Any

import pytest

from dffsm.files import OutputError, make_folder, write_atomic


def _files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*"))


def test_an_output_path_that_is_a_file_is_refused_with_the_path_and_the_cause(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("keep me")
    with pytest.raises(OutputError) as err:
        make_folder(blocker)
    assert err.value.path == str(blocker) and isinstance(err.value.cause, FileExistsError)
    assert str(err.value) == f"cannot use {blocker} as the output folder: File exists"
    assert blocker.read_text() == "keep me"


def test_a_read_only_folder_is_a_clean_error(tmp_path, monkeypatch):
    # as root a chmod does not stop a write: the refusal is what mkstemp would raise
    def refuse(*args: Any, **kwargs: Any) -> None:
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError, match=r"cannot write .*x\.txt: Permission denied"):
        write_atomic(tmp_path / "x.txt", lambda fh: fh.write("x"))
    assert _files(tmp_path) == []
