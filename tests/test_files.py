"""Atomic writes (gaitlab.files): whole or nothing, unique temporary names, the target kept on error."""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest

from gaitlab.files import atomic_open, atomic_path, is_temporary, write_atomic


def test_an_error_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "angles.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError, match="half way"), atomic_open(target) as f:
        f.write("new, but only ")
        raise RuntimeError("half way")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["angles.csv"]


def test_parallel_writers_of_one_target_never_share_a_temporary_name(tmp_path: Path) -> None:
    target = tmp_path / "summary.csv"
    names: list[str] = []
    barrier = threading.Barrier(8)

    def write(k: int) -> None:
        with atomic_path(target) as temp:
            names.append(temp.name)
            barrier.wait()  # all eight temporaries exist at once
            temp.write_text(f"writer {k}\n" * 1000)

    threads = [threading.Thread(target=write, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(names)) == 8 and all(is_temporary(n) for n in names)
    lines = set(target.read_text().splitlines())
    assert len(lines) == 1 and lines.pop().startswith("writer "), "one writer's whole file, not a mix"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.csv"]


def test_new_files_get_the_permissions_of_open(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    os.umask(umask)
    path = write_atomic(tmp_path / "sub" / "report.md", "# report\n")
    assert path.read_text(encoding="utf-8") == "# report\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask  # not mkstemp's private 0o600


def test_bytes_and_durable_writes(tmp_path: Path) -> None:
    path = write_atomic(tmp_path / "m.bin", b"\x00\x01", durable=True)
    assert path.read_bytes() == b"\x00\x01"
    with pytest.raises(ValueError, match="mode 'w' or 'wb', got 'a'"), atomic_open(tmp_path / "x", "a"):
        pass
