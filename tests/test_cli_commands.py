"""The synthesis-side subcommands end to end: synth, compare, play (offline HTML), angles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.cli import main
from gaitlab.io import read_angles_csv, read_table_csv


@pytest.fixture(scope="module")
def walks(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("walks")
    out = {}
    for name, extra in (("normal", []), ("backpack", ["--condition", "backpack", "--load", "15"])):
        out[name] = folder / f"{name}.csv"
        argv = [
            "synth",
            *extra,
            "--steps",
            "2",
            "--step",
            "0.005",
            "--engine",
            "python",
            "-o",
            str(out[name]),
        ]
        assert main(argv) == 0
    return out


def test_synth_writes_labelled_angles_and_torques(walks: dict[str, Path]) -> None:
    angles = read_angles_csv(walks["backpack"])
    assert angles.metadata["synthetic"] is True
    assert angles.metadata["spec"]["condition"] == "backpack" and angles.metadata["spec"]["mass_kg"] == 15.0
    time, _, torques = read_table_csv(walks["backpack"].with_name("backpack_torques.csv"))
    assert torques.shape == angles.angles_rad.shape and np.isfinite(torques).all()
    np.testing.assert_array_equal(time, angles.time_s)
    assert set(angles.stance) == {"right", "left"}


def test_synth_says_which_loop_ran(tmp_path: Path, capsys) -> None:
    assert (
        main(
            ["synth", "--steps", "1", "--step", "0.005", "--engine", "python", "-o", str(tmp_path / "w.csv")]
        )
        == 0
    )
    assert "(python loop)" in capsys.readouterr().out


def test_compare_writes_a_symmetric_matrix(walks: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "m.csv"
    assert (
        main(["compare", str(walks["normal"]), str(walks["backpack"]), "--method", "dtw", "-o", str(out)])
        == 0
    )
    rows = [line.split(",") for line in out.read_text().splitlines()]
    assert rows[0] == ["", "normal", "backpack"]
    matrix = np.array([[float(x) for x in row[1:]] for row in rows[1:]])
    assert matrix[0, 0] == matrix[1, 1] == 0.0 and matrix[0, 1] == matrix[1, 0] > 0.0


def test_play_exports_an_offline_page(walks: dict[str, Path], tmp_path: Path) -> None:
    page = tmp_path / "walk.html"
    assert main(["play", str(walks["backpack"]), "--compare", str(walks["normal"]), "--html", str(page)]) == 0
    text = page.read_text()
    assert "<html" in text.lower() and "meshcat" in text.lower() and page.stat().st_size > 100_000


def test_synth_names_a_missing_reference(tmp_path: Path, capsys) -> None:
    missing = tmp_path / "nowhere.csv"
    assert main(["synth", str(missing), "-o", str(tmp_path / "w.csv")]) == 2
    assert f"{missing}: no such file" in capsys.readouterr().err
    assert not (tmp_path / "w.csv").exists()


def test_angles_of_a_real_trial(data_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "angles.csv"
    assert main(["angles", str(data_dir / "bmc" / "walk1.trc"), "-o", str(out)]) == 0
    angles = read_angles_csv(out)
    knee = np.degrees(angles.angles_rad[:, 2])
    assert 45 < knee.max() < 80  # peak swing knee flexion of a normal walker
