"""Output files: atomic replacement, special files written through, paths that name no file."""

from __future__ import annotations

import errno
import os
import stat
import threading
from pathlib import Path

import pytest

from lagbang._files import atomic_write
from lagbang.exceptions import InvalidInputError, LagbangError, OutputFileError


def leftovers(directory: Path) -> list[str]:
    """Temporary files of atomic_write left in ``directory``."""
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


def test_a_new_file_is_written(tmp_path):
    path = tmp_path / "plan.json"
    with atomic_write(path) as stream:
        stream.write("{}")
    assert path.read_text() == "{}"
    assert leftovers(tmp_path) == []


def test_a_regular_file_is_replaced_with_its_permissions(tmp_path):
    path = tmp_path / "plan.json"
    path.write_text("old")
    path.chmod(0o640)
    inode = path.stat().st_ino
    with atomic_write(path) as stream:
        stream.write("new")
    assert path.read_text() == "new"
    assert path.stat().st_ino != inode  # a new file renamed over the old one
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


def test_a_failing_block_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "plan.json"
    path.write_text("old")
    with pytest.raises(RuntimeError, match="boom"), atomic_write(path) as stream:
        stream.write("half")
        raise RuntimeError("boom")
    assert path.read_text() == "old"
    assert leftovers(tmp_path) == []


def test_an_interrupt_removes_the_temporary(tmp_path):
    path = tmp_path / "plan.csv"
    with pytest.raises(KeyboardInterrupt), atomic_write(path) as stream:
        stream.write("t,q\n")
        raise KeyboardInterrupt
    assert not path.exists()
    assert leftovers(tmp_path) == []


def test_a_symlink_keeps_the_link_and_its_target_is_replaced(tmp_path):
    real = tmp_path / "data" / "plan.json"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "latest.json"
    link.symlink_to(real)
    with atomic_write(link) as stream:
        stream.write("new")
    assert link.is_symlink() and link.resolve() == real
    assert real.read_text() == "new"
    assert leftovers(tmp_path) == [] and leftovers(real.parent) == []


def test_a_dangling_symlink_creates_its_target(tmp_path):
    real = tmp_path / "plan.json"
    link = tmp_path / "latest.json"
    link.symlink_to(real)
    with atomic_write(link) as stream:
        stream.write("new")
    assert link.is_symlink() and real.read_text() == "new"


def test_the_temporary_is_beside_the_real_target(tmp_path):
    """Beside the symlink's target (same file system, so the rename is atomic), named
    after it."""
    real = tmp_path / "data" / "plan.json"
    real.parent.mkdir()
    link = tmp_path / "latest.json"
    link.symlink_to(real)
    with atomic_write(link) as stream:
        seen = leftovers(real.parent), leftovers(tmp_path)
        stream.write("x")
    assert len(seen[0]) == 1 and seen[0][0].startswith(".plan.json.")
    assert seen[1] == []


def test_a_fifo_is_written_through(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    with atomic_write(fifo, binary=True) as stream:
        stream.write(b"frames")
    reader.join(timeout=10)
    assert received == [b"frames"]
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # still a FIFO, not replaced
    assert leftovers(tmp_path) == []


def test_dev_null_is_written_through_not_replaced():
    before = os.stat("/dev/null")
    with atomic_write("/dev/null") as stream:
        stream.write("discarded")
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_device_is_a_typed_error_and_stays_a_device():
    with pytest.raises(OutputFileError, match="cannot write /dev/full: No space left") as info:
        with atomic_write("/dev/full") as stream:
            stream.write("x" * 10_000)
    assert isinstance(info.value, LagbangError) and isinstance(info.value, OSError)
    assert info.value.errno == errno.ENOSPC
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_a_redirected_stdout_is_appended_to_not_replaced(tmp_path):
    """/dev/stdout of a process whose stdout is a file resolves to that regular file:
    it is written through /proc, so the file stays the one the shell opened."""
    path = tmp_path / "out.txt"
    with path.open("w") as redirected:
        redirected.write("printed\n")
        redirected.flush()
        inode = path.stat().st_ino
        with atomic_write(f"/proc/self/fd/{redirected.fileno()}") as stream:
            stream.write("written\n")
    assert path.read_text() == "printed\nwritten\n"
    assert path.stat().st_ino == inode


@pytest.mark.parametrize("name", ["", " ", ".", "..", "/", "plans/"])
def test_paths_that_name_no_file_are_refused(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plans").mkdir()
    with pytest.raises(InvalidInputError, match="path: .*(names no file|names a directory)"):
        with atomic_write(name):
            pass
    assert leftovers(tmp_path) == [] and leftovers(tmp_path.parent) == []


def test_a_directory_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="is a directory; give a file inside it"):
        with atomic_write(tmp_path):
            pass


def test_a_missing_directory_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist; create it first"):
        with atomic_write(tmp_path / "missing" / "plan.json"):
            pass


def test_an_unwritable_directory_is_a_typed_error(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes anywhere")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(OutputFileError, match="Permission denied"):
            with atomic_write(locked / "plan.json"):
                pass
    finally:
        locked.chmod(0o700)


@pytest.mark.skipif(not os.path.isdir("/dev/shm"), reason="needs /dev/shm")
def test_a_regular_file_under_dev_is_replaced_not_appended_to():
    path = Path("/dev/shm") / f"lagbang-test-{os.getpid()}.json"
    try:
        for text in ("first", "second"):
            with atomic_write(path) as stream:
                stream.write(text)
        assert path.read_text() == "second"
    finally:
        path.unlink(missing_ok=True)


@pytest.mark.parametrize("path", [None, 0, 1.5, ["plan.json"]])
def test_a_path_that_is_not_a_file_name_is_a_typed_error(path):
    with pytest.raises(InvalidInputError, match="must be a file name"):
        with atomic_write(path):
            pass
