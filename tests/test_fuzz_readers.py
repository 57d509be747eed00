"""Fuzzing the text readers: a mutated or random file parses or raises a gaitlab error, never else.

Each reader gets a small valid file built here, then hypothesis mutates it (deletes, inserts,
replaces and duplicates bytes and lines, truncates it, plants odd numbers) or replaces it by
random bytes. The reader must return a value or raise a
:class:`~gaitlab.errors.GaitlabError`; any other exception, or a call running past
:data:`TIMEOUT_S`, fails the test. Derandomized, so every run tries the same examples.
"""

from __future__ import annotations

import signal
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import timedelta
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitlab.errors import GaitlabError
from gaitlab.io import (
    read_angles_csv,
    read_forces,
    read_grf_mot,
    read_opensim_table,
    read_positions_csv,
    read_trc,
    read_video_csv,
    write_table_csv,
)
from gaitlab.synthesis.normal_gait import normal_gait
from tests._bad_files import walker_points, write_trc

#: Longest a reader may take on one example [s]; far above the milliseconds a small file takes.
TIMEOUT_S = 10.0

FUZZ = settings(
    max_examples=100,
    derandomize=True,
    database=None,
    deadline=timedelta(seconds=5),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

#: Fragments worth planting: separators, signs, special and huge numbers, odd characters.
TOKENS = [
    "\t", ",", "\n", "\r\n", " ", "#", "=", "-", ".", "e", "0", "1", "-0", "nan", "NaN", "inf", "-inf",
    "1e308", "1e-320", "9" * 40, "", "endheader", "time", "Frame#", "stance", "right", "left", "mm", "m",
    "é", "\ufeff", "\x00", "\x7f", "PathFileType", "NumFrames", "[Force Data]", "_x", "_u", "FX1",
]  # fmt: skip


def _trc(path: Path) -> None:
    points, names = walker_points(12)
    write_trc(path, points, names, 100.0, "mm")


def _grf_mot(path: Path) -> None:
    cols = ["time"] + [
        f"{p}ground_{k}{a}" for p in ("", "1_") for k in ("force_v", "force_p", "torque_") for a in "xyz"
    ]
    rows = [f"{0.01 * i:.2f}\t" + "\t".join(f"{(i + j) % 7 * 10.0:.1f}" for j in range(18)) for i in range(6)]
    path.write_text("grf\nversion=1\nnRows=6\nnColumns=19\ninDegrees=yes\nendheader\n" + "\t".join(cols) + "\n" + "\n".join(rows) + "\n")  # fmt: skip


def _sto(path: Path) -> None:
    path.write_text(
        "Inverse Dynamics\nversion=1\nnRows=3\nnColumns=3\ninDegrees=no\nendheader\n"
        "time\thip_flexion_r_moment\tknee_angle_r_moment\n0\t1.5\t-2\n0.01\t1.6\t-2.1\n0.02\t1.7\t-2.2\n"
    )


def _forces(path: Path) -> None:
    head = "[Force Data]\nNumberOfForcePlates=1\nSampleRate=100.000000\nNumberOfSamples=4\n#Sample\tFX1\tFY1\tFZ1\tX1\tY1\tZ1\tMZ1\n"
    rows = "".join(f"{i + 1}\t{i}\t-{700 + i}\t5\t{500 + 10 * i}\t0\t300\t{100 * i}\n" for i in range(4))
    path.write_text(head + rows)


def _positions(path: Path) -> None:
    rows = [f"{0.01 * i:.2f},{100 + i},{-85},{912 + i},{131 + i},{-90},{480}" for i in range(6)]
    path.write_text(
        "# units: mm\ntime,hip_r_x,hip_r_y,hip_r_z,knee_r_x,knee_r_y,knee_r_z\n" + "\n".join(rows) + "\n"
    )


def _video(path: Path) -> None:
    rows = [f"{10 + i},{400 + 5 * i},300,{420 + 5 * i},700" for i in range(6)]
    path.write_text("frame,hip_u,hip_v,ankle_u,ankle_v\n" + "\n".join(rows) + "\n")


def _angles(path: Path) -> None:
    gait = normal_gait(strides=1, rate_hz=40.0)
    write_table_csv(path, gait.time_s, gait.stance, gait.angles_rad, comments={"units": "rad"})


#: name → (file suffix, writer of a valid file, reader call)
READERS: dict[str, tuple[str, Callable[[Path], None], Callable[[Path], Any]]] = {
    "trc": (".trc", _trc, read_trc),
    "grf_mot": (".mot", _grf_mot, read_grf_mot),
    "sto": (".sto", _sto, read_opensim_table),
    "forces": (".forces", _forces, read_forces),
    "positions_csv": (".csv", _positions, read_positions_csv),
    "video_csv": (".csv", _video, lambda p: read_video_csv(p, fps=25.0, metres_per_pixel=0.0025)),
    "angles_csv": (".csv", _angles, read_angles_csv),
}


class ReaderHang(BaseException):
    """A reader ran past TIMEOUT_S (a BaseException, so no reader can swallow it)."""


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    def fire(signum: int, frame: Any) -> None:
        raise ReaderHang(f"reader still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@st.composite
def mutations(draw: st.DrawFn, seed: bytes) -> bytes:
    """``seed`` after 1-6 random edits of bytes, lines and numbers."""
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 6))):
        op = draw(
            st.sampled_from(
                ["delete", "insert", "replace", "duplicate_line", "drop_line", "truncate", "swap"]
            )
        )
        at = draw(st.integers(0, max(0, len(data) - 1)))
        if op == "delete":
            del data[at : at + draw(st.integers(1, 40))]
        elif op in ("insert", "replace"):
            text = draw(st.one_of(st.sampled_from(TOKENS), st.text(max_size=12))).encode(
                "utf-8", "surrogatepass"
            )
            data[at : at + (draw(st.integers(1, 8)) if op == "replace" else 0)] = text
        elif op == "truncate":
            del data[at:]
        else:
            lines = bytes(data).split(b"\n")
            k = draw(st.integers(0, len(lines) - 1))
            if op == "duplicate_line":
                lines.insert(k, lines[k])
            elif op == "drop_line":
                del lines[k]
            else:
                j = draw(st.integers(0, len(lines) - 1))
                lines[k], lines[j] = lines[j], lines[k]
            data = bytearray(b"\n".join(lines))
    return bytes(data)


def _check(read: Callable[[Path], Any], path: Path, content: bytes) -> None:
    path.write_bytes(content)
    with time_limit(TIMEOUT_S):
        try:
            read(path)
        except GaitlabError:
            pass  # a clean, named refusal


@pytest.mark.parametrize("name", sorted(READERS))
def test_valid_seed_files_parse(tmp_path, name):
    suffix, write, read = READERS[name]
    write(tmp_path / f"seed{suffix}")
    read(tmp_path / f"seed{suffix}")


@pytest.mark.parametrize("name", sorted(READERS))
def test_reader_survives_mutations_and_random_bytes(name):
    suffix, write, read = READERS[name]
    with tempfile.TemporaryDirectory(prefix="gaitlab-fuzz-") as tmp:
        seed_path = Path(tmp) / f"seed{suffix}"
        write(seed_path)
        seed = seed_path.read_bytes()
        target = Path(tmp) / f"case{suffix}"

        @FUZZ
        @given(st.one_of(mutations(seed), st.binary(max_size=2048)))
        def run(content: bytes) -> None:
            _check(read, target, content)

        run()


# --- the C3D layout check: pure Python, so it may be fuzzed in process ------------------------------


@pytest.fixture(scope="module")
def c3d_bytes(data_dir: Path) -> bytes:
    from gaitlab.io.c3d_layout import check_layout

    raw = (data_dir / "kineticstoolkit" / "walk.c3d").read_bytes()
    check_layout(Path("walk.c3d"), raw)  # the unflipped file passes
    return raw


@FUZZ
@given(flips=st.lists(st.tuples(st.integers(0, 4607), st.integers(1, 255)), min_size=1, max_size=40))
def test_c3d_layout_check_passes_or_names_the_fault(c3d_bytes: bytes, flips: list[tuple[int, int]]) -> None:
    from gaitlab.errors import FormatError
    from gaitlab.io.c3d_layout import check_layout

    data = bytearray(c3d_bytes)
    for at, value in flips:
        data[at] ^= value
    try:
        check_layout(Path("fuzzed.c3d"), bytes(data))
    except FormatError as exc:
        assert str(exc).startswith("fuzzed.c3d: ")
