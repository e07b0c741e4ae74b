"""Write failures name what was being written: a full disk, a folder where a file goes, a read-only folder (run as
root, permissions cannot be tested directly: the failures are simulated where the system would raise them). Nothing
half-written is left and the old file stays whole."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

import pytest

from jsb_npc import atomic
from jsb_npc.atomic import atomic_directory, write_text_atomic
from jsb_npc.cli import main


def _full_disk(*_args, **_kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # what a write to a full disk raises: no file named


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if atomic.is_temporary(p.name))


def test_a_full_disk_names_the_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    target = tmp_path / "table.csv"
    target.write_text("old")
    monkeypatch.setattr(atomic.os, "fsync", _full_disk)
    with pytest.raises(OSError) as caught:
        write_text_atomic(target, "new")
    assert caught.value.filename == str(target) and caught.value.errno == errno.ENOSPC
    assert target.read_text() == "old" and _leftovers(tmp_path) == []


def test_a_folder_where_the_file_goes_is_named_not_the_temporary_file(tmp_path):
    target = tmp_path / "export.csv"
    target.mkdir()
    with pytest.raises(OSError) as caught:
        write_text_atomic(target, "x")
    assert caught.value.filename == str(target) and _leftovers(tmp_path) == []


def test_a_read_only_folder_names_the_target(tmp_path, monkeypatch):
    """mkstemp and mkdtemp in a folder that cannot be written raise PermissionError naming their temporary name."""
    def denied(*_args, dir=None, prefix="", suffix="", **_kwargs):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.path.join(dir, f"{prefix}x{suffix}"))

    monkeypatch.setattr(tempfile, "mkstemp", denied)
    monkeypatch.setattr(tempfile, "mkdtemp", denied)
    with pytest.raises(PermissionError) as caught:
        write_text_atomic(tmp_path / "runs" / "metrics.json", "{}")
    assert caught.value.filename == str(tmp_path / "runs" / "metrics.json")
    with pytest.raises(PermissionError) as caught:
        with atomic_directory(tmp_path / "runs" / "A1.2-paper"):
            pass
    assert caught.value.filename == str(tmp_path / "runs" / "A1.2-paper")


def test_a_failure_inside_a_folder_being_written_names_its_place_in_the_target(tmp_path):
    target = tmp_path / "run"
    with pytest.raises(OSError) as caught:
        with atomic_directory(target) as tmp:
            (tmp / "history.csv").mkdir()
            (tmp / "history.csv").write_text("x")  # IsADirectoryError naming the temporary folder's file
    assert caught.value.filename == str(target / "history.csv")
    assert not target.exists() and _leftovers(tmp_path) == []
    with pytest.raises(OSError) as caught:
        with atomic_directory(target):
            _full_disk()
    assert caught.value.filename == str(target) and not target.exists()


def test_the_cli_says_the_target_in_one_line(tmp_path, monkeypatch, capsys):
    """`run` onto a full disk: exit 2, one line naming the run folder, no traceback, no folder left."""
    write_bytes = Path.write_bytes  # how the run folder's text files are written (write_utf8); the output folder's
    monkeypatch.setattr(Path, "write_bytes", lambda self, data: write_bytes(self, data)  # probe still works
                        if self.name.startswith(".jsb-npc-probe") else _full_disk())
    code = main(["run", "A1.2", "--set", "duration_s=0.05", "--out", str(tmp_path / "out"), "--no-figure"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(tmp_path / "out" / "A1.2-paper") in err and "No space left on device" in err
    assert not (tmp_path / "out" / "A1.2-paper").exists()
