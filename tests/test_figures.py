"""Figures: gait cycles cut and normalised right, files written atomically, bad input refused."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from PIL import Image

import gaitlab
from gaitlab import figures
from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.loads import Backpack
from gaitlab.synthesis.reference import ReferenceGait
from gaitlab.synthesis.walk import Synthesis, synthesize


@pytest.fixture(scope="module")
def normal(body: gaitlab.Body, reference: ReferenceGait) -> Synthesis:
    return synthesize(body, reference, steps=4)


@pytest.fixture(scope="module")
def backpack(body: gaitlab.Body, reference: ReferenceGait) -> Synthesis:
    return synthesize(body, reference, Backpack(mass_kg=15.0), steps=2)


def _sine_trajectory(synthetic: bool) -> gaitlab.Trajectory:
    """Two 1 s cycles of sin(2πt) in every column; right stance for the first half of each."""
    t = np.arange(201) / 100.0
    stance = np.where((t % 1.0) < 0.5, "right", "left")
    stance[-1] = "left"  # the walk ends as a synthesized one does, at the next right contact
    angles = np.tile(np.sin(2 * np.pi * t)[:, None], (1, 11))
    return gaitlab.Trajectory(t, stance, angles, {"synthetic": synthetic})


def _svg_text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _assert_image(path: Path, min_bytes: int = 20_000) -> None:
    assert path.is_file() and path.stat().st_size > min_bytes
    with Image.open(path) as image:
        pixels = np.asarray(image.convert("L"), dtype=float)
    assert pixels.std() > 10.0  # lines, not a blank canvas
    assert [p.name for p in path.parent.iterdir() if p.name.startswith(".")] == []  # no temp file left


def test_gait_cycles_cut_at_right_contacts_and_normalise_time() -> None:
    cycles = figures.gait_cycles(_sine_trajectory(synthetic=True))
    assert cycles.shape == (2, figures.CYCLE_POINTS, 11)
    expected = np.sin(2 * np.pi * np.linspace(0.0, 1.0, figures.CYCLE_POINTS))
    np.testing.assert_allclose(cycles[:, :, 4], np.stack([expected, expected]), atol=2e-3)
    # a measured trajectory's first frame is not known to be a contact: one contact, no cycle
    with pytest.raises(
        TrajectoryError, match=r"has 1 right-foot contact\(s\) .* in frames 0-200; a gait cycle needs two"
    ):
        figures.gait_cycles(_sine_trajectory(synthetic=False))


def test_synthesized_walk_has_a_cycle_per_stride(normal: Synthesis, backpack: Synthesis) -> None:
    assert figures.gait_cycles(normal).shape[0] == 2
    assert figures.gait_cycles(backpack.trajectory()).shape[0] == 1


def test_gait_cycle_angles_overlays_sequences(normal: Synthesis, backpack: Synthesis, tmp_path: Path) -> None:
    cycle = np.radians(np.linspace(0, 30, 51))[:, None] * np.ones(11)
    path = figures.gait_cycle_angles(
        [normal, backpack, cycle], ["normal", "backpack", "given"], tmp_path / "fig4.png"
    )
    _assert_image(path)


def test_titles_say_which_is_measured(normal: Synthesis, backpack: Synthesis, tmp_path: Path) -> None:
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # keep text as text in the SVG
        path = figures.gait_cycle_angles(
            [normal, backpack],
            ["trial 3", "backpack"],
            tmp_path / "fig4.svg",
            sources=["measured", "synthesized"],
        )
        text = _svg_text(path)
        assert "measured: trial 3; synthesized: backpack" in text
        assert "gait cycle [%]" in text and "knee_r" in text
        path = figures.overlay(normal, backpack, tmp_path / "overlay.svg", "angles")
        text = _svg_text(path)
        assert "measured (solid black) vs synthesized (dashed red)" in text
        assert ">measured<" in text and ">synthesized<" in text  # the legend


def test_torques_with_stance(backpack: Synthesis, tmp_path: Path) -> None:
    path = figures.torques_with_stance(
        backpack, tmp_path / "torques.png", source="synthesized", name="backpack"
    )
    _assert_image(path)
    with pytest.raises(figures.FigureError, match=r"result \(Trajectory\) has no torques_nm"):
        figures.torques_with_stance(backpack.trajectory(), tmp_path / "none.png")


@pytest.mark.parametrize("signal", ["angles", "torques"])
@pytest.mark.parametrize("axis", ["time", "cycle"])
def test_overlay(normal: Synthesis, backpack: Synthesis, tmp_path: Path, signal: str, axis: str) -> None:
    _assert_image(figures.overlay(normal, backpack, tmp_path / f"{signal}_{axis}.png", signal, axis=axis))


def test_overlay_refuses_unknown_signal_and_missing_torques(normal: Synthesis, tmp_path: Path) -> None:
    with pytest.raises(
        figures.FigureError, match=r"signal must be one of \('angles', 'torques'\), got 'power'"
    ):
        figures.overlay(normal, normal, tmp_path / "x.png", "power")
    with pytest.raises(figures.FigureError, match=r"measured \(Trajectory\) has no torques_nm"):
        figures.overlay(normal.trajectory(), normal, tmp_path / "x.png", "torques")
    assert not list(tmp_path.iterdir())


def test_similarity_matrix_groups_classes(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    labels = ["normal", "backpack", "normal", "limp", "backpack", "normal"]
    points = rng.normal(size=(6, 3))
    D = np.linalg.norm(points[:, None] - points[None], axis=2)
    _assert_image(figures.similarity_matrix(D, labels, tmp_path / "D.png", "DTW distances"), 10_000)
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        sources = ["measured", "synthesized", "measured", "synthesized", "synthesized", "measured"]
        path = figures.similarity_matrix(D, labels, tmp_path / "D.svg", "DTW distances", sources=sources)
        text = _svg_text(path)
    assert "measured: normal; synthesized: backpack, limp" in text
    ticks = re.findall(r">(normal|backpack|limp)<", text)
    assert ticks[:3] == ["normal", "backpack", "limp"]  # blocks in order of first appearance


def test_bad_shapes_raise_shape_errors(normal: Synthesis, tmp_path: Path) -> None:
    with pytest.raises(
        ShapeError,
        match=re.escape("expected similarity matrix of shape (n, n) with n = 3 labels, got (3, 4)"),
    ):
        figures.similarity_matrix(np.zeros((3, 4)), ["a", "b", "c"], tmp_path / "D.png", "x")
    with pytest.raises(
        ShapeError, match=re.escape("expected labels of shape (2,), one per sequence, got (1,)")
    ):
        figures.gait_cycle_angles([normal, normal], ["only one"], tmp_path / "x.png")
    with pytest.raises(
        ShapeError,
        match=re.escape("expected bad gait cycle of shape (m, 11) or (n, m, 11) with m >= 2, got (50, 9)"),
    ):
        figures.gait_cycle_angles([np.zeros((50, 9))], ["bad"], tmp_path / "x.png")
    with pytest.raises(
        ShapeError, match=re.escape("expected sources of shape (2,), one per sequence, got (3,)")
    ):
        figures.gait_cycle_angles([normal, normal], ["a", "b"], tmp_path / "x.png", sources=["measured"] * 3)
    with pytest.raises(figures.FigureError, match="source of 'a' must be one of"):
        figures.gait_cycle_angles([normal], ["a"], tmp_path / "x.png", sources=["simulated"])
    with pytest.raises(figures.FigureError, match="cannot write a figure as 'xyz'"):
        figures.similarity_matrix(np.zeros((1, 1)), ["a"], tmp_path / "D.xyz", "x")
    assert not list(tmp_path.iterdir())


def test_existing_file_is_replaced_whole(tmp_path: Path) -> None:
    target = tmp_path / "D.png"
    target.write_bytes(b"old")
    figures.similarity_matrix(np.eye(2), ["a", "b"], target, "identity")
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["D.png"]
