"""Atomic writes (issue 14): the kernel applies the umask, which is never changed."""

import os
import stat

from sbopt.store.atomic import write_bytes_atomic, write_text_atomic


def test_mode_follows_the_umask_without_changing_it(tmp_path):
    old = os.umask(0o027)
    try:
        p = write_bytes_atomic(tmp_path / "a" / "f.bin", b"x" * 10)
        assert stat.S_IMODE(p.stat().st_mode) == 0o640
        assert os.umask(0o027) == 0o027  # still what we set
    finally:
        os.umask(old)
    assert p.read_bytes() == b"x" * 10


def test_replace_leaves_no_temporary(tmp_path):
    p = tmp_path / "t.txt"
    write_text_atomic(p, "one")
    write_text_atomic(p, "two")
    assert p.read_text() == "two"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["t.txt"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    """Issue 35: removing the clean-up of a failed write survived the suite."""
    import os

    import pytest

    from sbopt.store.atomic import write_text_atomic

    target = tmp_path / "schedule.csv"
    write_text_atomic(target, "old\n")

    def full(*_a, **_k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OSError):
        write_text_atomic(target, "new\n")
    monkeypatch.undo()
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["schedule.csv"]


def test_nested_folders_utf8_name_collisions_and_stale_temporaries(tmp_path, monkeypatch):
    """The folders are made; text is UTF-8; a temporary name already taken (a writer killed
    with the same random name) is skipped, not overwritten; stale temporaries are removed and
    counted, and nothing else is; the file is synced and the folder too."""
    import secrets

    from sbopt.store import atomic
    from sbopt.store.atomic import remove_stale_temporaries

    p = write_text_atomic(tmp_path / "a" / "b" / "c.txt", "Ø 150 µε\n")
    assert p == tmp_path / "a" / "b" / "c.txt"
    assert p.read_bytes() == "Ø 150 µε\n".encode("utf-8")
    taken = tmp_path / ".d.txt.aaaaaaaaaaaa.tmp"
    taken.write_text("a killed writer's")
    names = iter(["aaaaaaaaaaaa", "bbbbbbbbbbbb"])
    monkeypatch.setattr(secrets, "token_hex", lambda n: next(names))
    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    write_text_atomic(tmp_path / "d.txt", "new")
    monkeypatch.undo()
    assert taken.read_text() == "a killed writer's" and (tmp_path / "d.txt").read_text() == "new"
    assert len(synced) == 2  # the file, then the folder
    (tmp_path / ".e.csv.123.tmp").write_text("x")
    (tmp_path / "keep.tmp").write_text("not ours")
    (tmp_path / ".hidden").write_text("not ours")
    assert remove_stale_temporaries(tmp_path) == 2
    assert sorted(x.name for x in tmp_path.iterdir()) == [".hidden", "a", "d.txt", "keep.tmp"]
    assert remove_stale_temporaries(tmp_path) == 0
    assert atomic._fsync_dir(tmp_path / "missing") is None  # nothing to sync: no error


def test_with_no_umask_the_file_is_read_write_for_all_and_never_executable(tmp_path):
    old = os.umask(0)
    try:
        p = write_bytes_atomic(tmp_path / "f.csv", b"x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666
