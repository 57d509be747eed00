"""A corpus of malformed trials, generated here: each must give a named gaitlab error and no output.

Every case writes one trial (and what goes with it: force file, ``subject.json``) into its own
folder. It is checked twice: :func:`gaitlab.batch.compute_trial` raises the expected
:class:`~gaitlab.errors.GaitlabError` subclass with a message naming the problem, and one
:func:`gaitlab.batch.run_batch` over the whole corpus reports the trial failed with the same
class while leaving no file in its output folder. Cases built from real recordings need
``GAITLAB_DATA`` and skip without it.
"""

from __future__ import annotations

import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

from gaitlab.batch import TrialParameters, compute_trial, discover_trials, run_batch
from gaitlab.errors import (
    AnthropometryError,
    FormatError,
    GapError,
    LandmarksNotFound,
    MarkerNotFound,
    TrimError,
    UnitsError,
)
from gaitlab.io import write_table_csv
from gaitlab.synthesis.normal_gait import normal_gait
from tests._bad_files import corrupted_copy, drop_trc_column, inverted_copy, set_trc_units, truncated_copy
from tests._c3d_files import N_FRAMES, write_walk_c3d

WALK_TRC = "bmc/walk1.trc"
WALK_C3D = "kineticstoolkit/walk.c3d"


# --- helpers that edit real files ---------------------------------------------------------------


def _trc_parts(source: Path) -> tuple[list[str], list[str], list[list[str]]]:
    """Header lines 1-3, marker names and data rows (fields) of a TRC file."""
    lines = source.read_text().splitlines()
    names = [n.strip() for n in lines[3].split("\t")[2:] if n.strip()]
    rows = [ln.split("\t") for ln in lines[5:] if ln.strip()]
    return lines[:3], names, [r[: 2 + 3 * len(names)] for r in rows]


def _write_trc(target: Path, head: list[str], names: list[str], rows: list[list[str]]) -> None:
    fields = head[1].split("\t")
    values = head[2].split("\t")
    values[fields.index("NumFrames")] = str(len(rows))
    values[fields.index("NumMarkers")] = str(len(names))
    coords = "\t".join(f"{c}{i + 1}" for i in range(len(names)) for c in "XYZ")
    lines = [
        head[0],
        head[1],
        "\t".join(values),
        "Frame#\tTime\t" + "\t\t\t".join(names),
        "\t\t" + coords,
        "",
    ]
    lines += ["\t".join(r) for r in rows]
    target.write_text("\n".join(lines) + "\n")


def _edit_trc(
    data: Path, target: Path, edit: Callable[[list[str], list[list[str]]], None], head_edit=None
) -> None:
    head, names, rows = _trc_parts(data / WALK_TRC)
    edit(names, rows)
    if head_edit is not None:
        head_edit(head)
    _write_trc(target, head, names, rows)


def _drop_marker(name: str) -> Callable[[list[str], list[list[str]]], None]:
    def edit(names: list[str], rows: list[list[str]]) -> None:
        k = names.index(name)
        names.pop(k)
        for r in rows:
            del r[2 + 3 * k : 5 + 3 * k]

    return edit


#: every heel and forefoot marker of the BMC trial
_FOOT_MARKERS = tuple(f"{s}.{m}" for s in "RL" for m in ("Heel", "MT1", "MT2", "MT5"))


def _drop_markers(*names: str) -> Callable[[list[str], list[list[str]]], None]:
    def edit(marker_names: list[str], rows: list[list[str]]) -> None:
        for name in names:
            _drop_marker(name)(marker_names, rows)

    return edit


def _blank_marker(name: str, first: int, last: int) -> Callable[[list[str], list[list[str]]], None]:
    def edit(names: list[str], rows: list[list[str]]) -> None:
        k = names.index(name)
        for r in rows[first : last + 1]:
            r[2 + 3 * k : 5 + 3 * k] = ["", "", ""]

    return edit


def _scale_markers(factor: float) -> Callable[[list[str], list[list[str]]], None]:
    def edit(names: list[str], rows: list[list[str]]) -> None:
        for r in rows:
            r[2:] = [f"{float(v) * factor:.6f}" if v.strip() else "" for v in r[2:]]

    return edit


def _rows(
    select: Callable[[list[list[str]]], list[list[str]]],
) -> Callable[[list[str], list[list[str]]], None]:
    def edit(names: list[str], rows: list[list[str]]) -> None:
        rows[:] = select(rows)

    return edit


def _set_cell(row: int, column: int, text: str) -> Callable[[list[str], list[list[str]]], None]:
    def edit(names: list[str], rows: list[list[str]]) -> None:
        rows[row][column] = text

    return edit


def _header_value(key: str, value: str) -> Callable[[list[str]], None]:
    def edit(head: list[str]) -> None:
        fields, values = head[1].split("\t"), head[2].split("\t")
        values[fields.index(key)] = value
        head[2] = "\t".join(values)

    return edit


def _angles(folder: Path, name: str = "walk.csv", edit: Callable[[str], str] = lambda text: text) -> Path:
    gait = normal_gait(strides=2, rate_hz=100.0)
    path = write_table_csv(folder / name, gait.time_s, gait.stance, gait.angles_rad)
    path.write_text(edit(path.read_text()))
    return path


def _angles_cell(row: int, column: int, text: str) -> Callable[[str], str]:
    """An edit of an angles table: data row ``row``, field ``column`` becomes ``text``."""

    def edit(table: str) -> str:
        lines = table.splitlines()
        first = next(k for k, ln in enumerate(lines) if ln.startswith("time,")) + 1
        fields = lines[first + row].split(",")
        fields[column] = text
        lines[first + row] = ",".join(fields)
        return "\n".join(lines) + "\n"

    return edit


def _synthetic_c3d(folder: Path, edit: Callable[[bytes], bytes]) -> None:
    """The synthetic walk of :mod:`tests._c3d_files` as ``walk.c3d``, its bytes passed through ``edit``."""
    path = write_walk_c3d(folder / "walk.c3d").path
    path.write_bytes(edit(path.read_bytes()))


def _subject(folder: Path, text: str) -> None:
    (folder / "subject.json").write_text(text)


# --- the corpus ------------------------------------------------------------------------------------


class Case(NamedTuple):
    make: Callable[[Path, Path | None], None]  # (folder, data dir or None)
    error: type
    message: str  # regex searched in the message
    needs_data: bool = True


def _swap_rows(rows: list[list[str]]) -> list[list[str]]:
    rows[10][1], rows[11][1] = rows[11][1], rows[10][1]
    return rows


CASES: dict[str, Case] = {
    # C3D, cut and flipped: from the real walk.c3d, or written here (no shared data needed)
    "c3d_truncated_header": Case(
        lambda f, d: _synthetic_c3d(f, lambda raw: raw[:300]),
        FormatError, r"walk\.c3d: truncated C3D header: 300 bytes, a header block has 512", False,
    ),
    "c3d_truncated_half": Case(
        lambda f, d: truncated_copy(d / WALK_C3D, f / "walk.c3d", 0.5),
        FormatError, r"walk\.c3d: truncated: the header declares 221 frames but the file holds 109",
    ),
    "c3d_cut_in_parameters": Case(
        lambda f, d: (f / "walk.c3d").write_bytes((d / WALK_C3D).read_bytes()[:600]),
        FormatError, r"walk\.c3d: byte 515: the parameter section declares 109 blocks \(512-56320\), the file has 600 bytes",
    ),
    "c3d_corrupted_parameters": Case(
        lambda f, d: corrupted_copy(d / WALK_C3D, f / "walk.c3d", start=512, length=2048),
        FormatError, r"walk\.c3d: byte 516: processor type 217, expected 84, 85 or 86",
    ),
    "c3d_wrong_magic_byte": Case(
        lambda f, d: _synthetic_c3d(f, lambda raw: bytes([2, 0]) + raw[2:]),
        FormatError, r"walk\.c3d: not a C3D file: header byte 2 is 0, expected 80", False,
    ),
    "c3d_flipped_marker_labels": Case(
        lambda f, d: inverted_copy(d / WALK_C3D, f / "walk.c3d", 1024, 2),
        LandmarksNotFound, r"walk\.c3d: no known marker set matches .*missing roles RASI",
    ),
    "c3d_flipped_units": Case(
        lambda f, d: inverted_copy(d / WALK_C3D, f / "walk.c3d", 512, 73),
        FormatError, r"walk\.c3d: no units declared and no frame has two markers seen",
    ),
    # more C3D written here
    "c3d_synthetic_truncated": Case(
        lambda f, d: _synthetic_c3d(f, lambda raw: raw[: int(0.6 * len(raw))]),
        FormatError, rf"walk\.c3d: truncated: the header declares {N_FRAMES} frames but the file holds \d+", False,
    ),
    "c3d_synthetic_duplicate_labels": Case(
        lambda f, d: write_walk_c3d(f / "walk.c3d", rename={"RPSI": "LPSI"}),
        FormatError, r"walk\.c3d: duplicate point labels LPSI in POINT:LABELS", False,
    ),
    "c3d_synthetic_declared_metres_holds_mm": Case(
        lambda f, d: write_walk_c3d(f / "walk.c3d", units="mm", declared_units="m"),
        UnitsError, r"walk\.c3d: declared units 'm' but markers span \d+\.\d m; the data look like millimetres", False,
    ),
    "c3d_empty": Case(lambda f, d: (f / "walk.c3d").write_bytes(b""), FormatError, r"walk\.c3d: empty file", False),
    "c3d_random_bytes": Case(
        lambda f, d: (f / "walk.c3d").write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes()),
        FormatError, r"walk\.c3d: not a C3D file", False,
    ),
    # TRC, text
    "trc_binary_garbage": Case(
        lambda f, d: (f / "walk.trc").write_bytes(np.random.default_rng(1).integers(0, 256, 3000, dtype=np.uint8).tobytes()),
        FormatError, r"walk\.trc: binary content \(NUL bytes\) in a text format", False,
    ),
    "trc_text_garbage": Case(
        lambda f, d: (f / "walk.trc").write_text("lorem ipsum\n" * 40),
        FormatError, r"walk\.trc: line 1: expected 'PathFileType \.\.\.', got 'lorem ipsum'", False,
    ),
    "trc_empty": Case(lambda f, d: (f / "walk.trc").write_text(""), FormatError, r"walk\.trc: empty file", False),
    "trc_header_only": Case(
        lambda f, d: (f / "walk.trc").write_text("\n".join((d / WALK_TRC).read_text().splitlines()[:5]) + "\n"),
        FormatError, r"walk\.trc: header only, no data rows",
    ),
    "trc_missing_coordinate_column": Case(
        lambda f, d: drop_trc_column(d / WALK_TRC, f / "walk.trc", 5),
        FormatError, r"line 5 has 83 coordinate labels for the 28 marker names of line 4",
    ),
    "trc_non_numeric_cell": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _set_cell(3, 4, "n/a")),
        FormatError, r"line 10, column 'R\.ASIS\.Z': expected a number, got 'n/a'",
    ),
    "trc_time_backwards": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _rows(_swap_rows)),
        FormatError, r"walk\.trc: the Time column is not finite and strictly increasing",
    ),
    "trc_time_nan": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _set_cell(20, 1, "nan")),
        FormatError, r"walk\.trc: the Time column is not finite and strictly increasing",
    ),
    "trc_zero_rate": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", lambda n, r: None, _header_value("DataRate", "0")),
        FormatError, r"walk\.trc: header DataRate must be a positive rate \[Hz\], got '0'",
    ),
    "trc_declared_metres_holds_mm": Case(
        lambda f, d: set_trc_units(d / WALK_TRC, f / "walk.trc", "m"),
        UnitsError, r"walk\.trc: declared units 'm' but markers span \d+\.\d m; the data look like millimetres",
    ),
    "trc_declared_mm_holds_metres": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _scale_markers(0.001)),
        UnitsError, r"walk\.trc: declared units 'mm' but markers span 0\.00\d+ m; the data look like metres",
    ),
    "trc_unknown_unit": Case(
        lambda f, d: set_trc_units(d / WALK_TRC, f / "walk.trc", "furlongs"),
        UnitsError, r"walk\.trc: unknown length unit 'furlongs'; expected one of m, cm, mm",
    ),
    "trc_no_foot_markers": Case(  # a missing heel alone is replaced by the ankle (a substitute)
        lambda f, d: _edit_trc(d, f / "walk.trc", _drop_markers(*_FOOT_MARKERS)),
        LandmarksNotFound, r"walk\.trc: no known marker set matches .*missing roles .*R_heel",
    ),
    "trc_marker_never_seen": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _blank_marker("L.Ankle", 0, 363)),
        MarkerNotFound, r"walk\.trc \(ankle_l centre.*\): missing markers L\.Ankle",
    ),
    "trc_long_nan_gap": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _blank_marker("R.Knee", 100, 139)),
        GapError, r"walk\.trc: marker 'R\.Knee' is missing in frames 100-139 \(40 frames\), longer than the 10-frame gaps",
    ),
    "trc_one_frame": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", _rows(lambda rows: rows[:1])),
        TrimError, r"walk\.trc: no stretch of at least 2 of the 1 frames has every required marker seen",
    ),
    "trc_duplicate_marker": Case(
        lambda f, d: _edit_trc(d, f / "walk.trc", lambda n, r: n.__setitem__(1, "R.ASIS")),
        FormatError, r"walk\.trc: duplicate marker names R\.ASIS in line 4",
    ),
    # force files paired with a good TRC
    "forces_not_a_forces_file": Case(
        lambda f, d: (shutil.copy(d / WALK_TRC, f / "walk.trc"), (f / "walk.forces").write_text("hello\n")),
        FormatError, r"walk\.forces: line 1: expected 'key=value' or the '#Sample \.\.\.' column line",
    ),
    "grf_mot_without_ground_columns": Case(
        lambda f, d: (
            shutil.copy(d / WALK_TRC, f / "walk.trc"),
            shutil.copy(d / "opensim-gait2354/subject01_walk1_ik.mot", f / "walk_grf.mot"),
        ),
        FormatError, r"walk_grf\.mot: no ground_force_v\[xyz\] or ground_force_<side>_v\[xyz\] columns: not a ground-reaction file",
    ),
    # positions and video CSVs
    "positions_csv_wrong_first_column": Case(
        lambda f, d: (f / "joints.csv").write_text("t,hip_x,hip_y,hip_z\n0,1,2,3\n"),
        FormatError, r"joints\.csv: a points CSV starts with a 'time' \(3D\) or 'frame' \(2D video\) column, got 't'", False,
    ),
    "positions_csv_missing_z": Case(
        lambda f, d: (f / "joints.csv").write_text("time,hip_x,hip_y\n0,1,2\n"),
        FormatError, r"joints\.csv: points without all of _x, _y, _z: hip \(missing z\)", False,
    ),
    "video_csv_without_scale": Case(
        lambda f, d: (f / "clip.csv").write_text("frame,hip_u,hip_v\n1,400,300\n2,410,301\n"),
        FormatError, r"clip\.csv: a 2D video-points CSV needs fps= and metres_per_pixel=", False,
    ),
    # angles tables
    "angles_unknown_joint": Case(
        lambda f, d: _angles(f, edit=lambda t: t.replace("hip_r,", "hip_right,", 1)),
        FormatError, r"walk\.csv: missing columns hip_r; unknown columns hip_right", False,
    ),
    "angles_time_not_increasing": Case(
        lambda f, d: _angles(f, edit=_angles_cell(5, 0, "-1.0")),
        FormatError, r"walk\.csv: time must be strictly increasing: frame 5 has t = -1 s after t = 0\.04\d+ s", False,
    ),
    "angles_bad_stance": Case(
        lambda f, d: _angles(f, edit=lambda t: t.replace(",right,", ",middle,", 1)),
        FormatError, r"walk\.csv: stance must be 'right' or 'left', got 'middle' at frame 0", False,
    ),
    "angles_header_only": Case(
        lambda f, d: _angles(f, edit=lambda t: t.splitlines()[0] + "\n"),
        FormatError, r"walk\.csv: header only, no data rows", False,
    ),
    "angles_non_numeric": Case(
        lambda f, d: _angles(f, edit=_angles_cell(7, 4, "abc")),
        FormatError, r"walk\.csv: non-numeric value: could not convert string to float: 'abc'", False,
    ),
    # anthropometry
    "subject_negative_mass": Case(
        lambda f, d: (_angles(f), _subject(f, '{"mass_kg": -3, "height_m": 1.7}')),
        AnthropometryError, r"walk\.csv: body mass must be in \(0, 500\] kg, got -3\.0 \(mass_kg -3 from .*subject\.json", False,
    ),
    "subject_four_metres_tall": Case(
        lambda f, d: (_angles(f), _subject(f, '{"mass_kg": 70, "height_m": 4}')),
        AnthropometryError, r"walk\.csv: body height must be in \[0\.5, 2\.5\] m, got 4\.0 \(.*height_m 4 from .*subject\.json", False,
    ),
    "subject_mass_not_a_number": Case(
        lambda f, d: (_angles(f), _subject(f, '{"mass_kg": "heavy", "height_m": 1.7}')),
        AnthropometryError, r"subject\.json: mass_kg must be a number, got 'heavy'", False,
    ),
    "subject_json_broken": Case(
        lambda f, d: (_angles(f), _subject(f, '{"mass_kg": 70,')),
        FormatError, r"subject\.json: expected a JSON object", False,
    ),
    "angles_without_any_mass": Case(
        lambda f, d: _angles(f),
        AnthropometryError, r"walk\.csv: no body mass: the file has none, there is no subject\.json", False,
    ),
    "trc_file_mass_absurd_via_subject": Case(
        lambda f, d: (shutil.copy(d / WALK_TRC, f / "walk.trc"), _subject(f, '{"mass_kg": 900}')),
        AnthropometryError, r"walk\.trc: body mass must be in \(0, 500\] kg, got 900\.0",
    ),
}  # fmt: skip


# --- the checks ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def corpus(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """Every case that can be built here, in ``<root>/<case>/``, and one batch run over all."""
    root = tmp_path_factory.mktemp("bad_inputs")
    try:
        data = request.getfixturevalue("data_dir")
    except pytest.skip.Exception:
        data = None
    built = {}
    for name, case in CASES.items():
        if case.needs_data and data is None:
            continue
        folder = root / "cases" / name
        folder.mkdir(parents=True)
        case.make(folder, data)
        built[name] = folder
    good = root / "cases" / "zz_good"
    good.mkdir()
    _angles(good)
    _subject(good, '{"mass_kg": 70, "height_m": 1.75}')
    summary = run_batch(root / "cases", root / "out", workers=2, progress=False)
    return root, built, {r.trial: r for r in summary.results}, summary


def test_the_batch_reports_each_case_once_and_only_the_good_trial_passes(corpus):
    root, built, _, summary = corpus
    folders = sorted(r.trial.split("/")[0] for r in summary.results)
    assert folders == sorted([*built, "zz_good"]), "a case was lost or reported twice"
    assert summary.count("failed") == len(built) and summary.count("ok") == 1
    assert summary.exit_code == 1


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_raises_named_error(corpus, name):
    root, built, _, _ = corpus
    if name not in built:
        pytest.skip("needs the real recordings (GAITLAB_DATA)")
    case = CASES[name]
    (inputs,) = discover_trials(built[name])
    with pytest.raises(case.error, match=case.message) as err:
        compute_trial(built[name], inputs, TrialParameters())
    assert type(err.value) is case.error


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_fails_alone_in_a_batch(corpus, name):
    root, built, results, _ = corpus
    if name not in built:
        pytest.skip("needs the real recordings (GAITLAB_DATA)")
    case = CASES[name]
    (trial,) = [t for t in results if t.startswith(f"{name}/")]
    row = results[trial]
    assert (row.status, row.error) == ("failed", case.error.__name__)
    assert row.message and re.search(case.message, row.message)
    folder = root / "out" / trial
    assert not folder.exists() or not any(folder.iterdir()), "a failed trial left files"
    assert results["zz_good/walk"].status == "ok"


def test_batch_parameters_are_checked_before_any_work(tmp_path):
    _angles(tmp_path)
    with pytest.raises(
        AnthropometryError, match=r"run_batch parameters: body mass must be in \(0, 500\] kg, got -3"
    ):
        run_batch(tmp_path, tmp_path / "out", mass_kg=-3.0, progress=False)
    with pytest.raises(AnthropometryError, match=r"body height must be in \[0\.5, 2\.5\] m, got 4"):
        run_batch(tmp_path, tmp_path / "out", mass_kg=70.0, height_m=4.0, progress=False)
    assert not (tmp_path / "out").exists()
