"""Figures: every one drawn off pyplot (the caller's backend and figures untouched), files written
atomically, bad input refused."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

import gaitlab
from gaitlab import figures
from gaitlab.errors import ShapeError
from gaitlab.kinematics.cycles import gait_cycles
from gaitlab.loads import Backpack
from gaitlab.synthesis.reference import ReferenceGait
from gaitlab.synthesis.walk import Synthesis, synthesize


@pytest.fixture(scope="module")
def normal(body: gaitlab.Body, reference: ReferenceGait) -> Synthesis:
    return synthesize(body, reference, steps=4)


@pytest.fixture(scope="module")
def backpack(body: gaitlab.Body, reference: ReferenceGait) -> Synthesis:
    return synthesize(body, reference, Backpack(mass_kg=15.0), steps=2)


def _svg_text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _assert_image(path: Path, min_bytes: int = 20_000) -> None:
    assert path.is_file() and path.stat().st_size > min_bytes
    with Image.open(path) as image:
        pixels = np.asarray(image.convert("L"), dtype=float)
    assert pixels.std() > 10.0  # lines, not a blank canvas
    assert [p.name for p in path.parent.iterdir() if p.name.startswith(".")] == []  # no temp file left


def test_gait_cycle_angles_overlays_sets_of_cycles(
    normal: Synthesis, backpack: Synthesis, tmp_path: Path
) -> None:
    cycle = np.radians(np.linspace(0, 30, 51))[:, None] * np.ones(11)
    path = figures.gait_cycle_angles(
        [gait_cycles(normal), gait_cycles(backpack), cycle],
        ["normal", "backpack", "given"],
        tmp_path / "fig4.png",
    )
    _assert_image(path)


def test_figures_over_the_cycle_take_cycles_not_sequences(normal: Synthesis, tmp_path: Path) -> None:
    hint = r"normal \(Synthesis\) is a sequence, not its gait cycles: cut them with gaitlab.kinematics.cycles"
    with pytest.raises(figures.FigureError, match=hint):
        figures.gait_cycle_angles([normal], ["normal"], tmp_path / "x.png")
    with pytest.raises(figures.FigureError, match=r"measured \(Synthesis\) is a sequence"):
        figures.overlay(normal, normal, tmp_path / "x.png", axis="cycle")
    assert not list(tmp_path.iterdir())


def test_titles_say_which_is_measured(normal: Synthesis, backpack: Synthesis, tmp_path: Path) -> None:
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # keep text as text in the SVG
        path = figures.gait_cycle_angles(
            [gait_cycles(normal), gait_cycles(backpack)],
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
    a: Any = normal
    b: Any = backpack
    if axis == "cycle":  # the figure takes cycles already cut
        attribute = {"angles": "angles_rad", "torques": "torques_nm"}[signal]
        a, b = gait_cycles(normal, attribute), gait_cycles(backpack, attribute)
    _assert_image(figures.overlay(a, b, tmp_path / f"{signal}_{axis}.png", signal, axis=axis))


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
        figures.gait_cycle_angles([gait_cycles(normal)] * 2, ["only one"], tmp_path / "x.png")
    with pytest.raises(
        ShapeError,
        match=re.escape("expected bad gait cycle of shape (m, 11) or (n, m, 11) with m >= 2, got (50, 9)"),
    ):
        figures.gait_cycle_angles([np.zeros((50, 9))], ["bad"], tmp_path / "x.png")
    with pytest.raises(
        ShapeError, match=re.escape("expected sources of shape (2,), one per sequence, got (3,)")
    ):
        figures.gait_cycle_angles(
            [gait_cycles(normal)] * 2, ["a", "b"], tmp_path / "x.png", sources=["measured"] * 3
        )
    with pytest.raises(figures.FigureError, match="source of 'a' must be one of"):
        figures.gait_cycle_angles([gait_cycles(normal)], ["a"], tmp_path / "x.png", sources=["simulated"])
    with pytest.raises(
        ShapeError,
        match=re.escape(
            "expected validation matrix of shape (n, k) with n = 3 labels >= 1, k = 2 columns, got (3, 3)"
        ),
    ):
        figures.validation_matrix(np.zeros((3, 3)), ["a", "b", "c"], ["x", "y"], tmp_path / "V.png", "x")
    with pytest.raises(figures.FigureError, match="cannot write a figure as 'xyz'"):
        figures.similarity_matrix(np.zeros((1, 1)), ["a"], tmp_path / "D.xyz", "x")
    assert not list(tmp_path.iterdir())


def test_existing_file_is_replaced_whole(tmp_path: Path) -> None:
    target = tmp_path / "D.png"
    target.write_bytes(b"old")
    figures.similarity_matrix(np.eye(2), ["a", "b"], target, "identity")
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["D.png"]


def test_validation_matrix_groups_rows_and_names_columns(tmp_path: Path) -> None:
    labels = ["normal", "limp", "normal", "backpack"]
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        path = figures.validation_matrix(
            np.arange(8.0).reshape(4, 2), labels, ["walk 1", "walk 2"], tmp_path / "V.svg", "validation"
        )
        text = _svg_text(path)
    assert re.findall(r">(normal|limp|backpack)<", text)[:3] == ["normal", "limp", "backpack"]
    assert ">walk 1<" in text and ">walk 2<" in text
    _assert_image(
        figures.validation_matrix(np.eye(4)[:, :2], labels, ["a", "b"], tmp_path / "V.png", "v"), 5_000
    )


@pytest.fixture
def svg_session() -> Any:
    """A pyplot session on the SVG backend with one open figure, restored afterwards."""
    before = matplotlib.get_backend()
    plt.switch_backend("svg")
    fig = plt.figure()
    try:
        yield fig
    finally:
        plt.close(fig)
        plt.switch_backend(before)


def test_making_a_figure_leaves_the_callers_matplotlib_alone(
    normal: Synthesis, backpack: Synthesis, tmp_path: Path, svg_session: Any
) -> None:
    cycles = gait_cycles(normal)
    D = np.array([[0.0, 1.0], [1.0, 0.0]])
    makers = {
        "plot_series": lambda p: figures.plot_series(
            normal.time_s, normal.stance, normal.torques_nm, p, ylabel="N·m", title="t"
        ),
        "plot_comparison": lambda p: figures.plot_comparison(
            normal.time_s,
            normal.stance,
            normal.angles_rad,
            normal.angles_rad,
            p,
            labels=("a", "b"),
            title="c",
            ylabel="rad",
        ),
        "gait_cycle_angles": lambda p: figures.gait_cycle_angles([cycles], ["normal"], p),
        "torques_with_stance": lambda p: figures.torques_with_stance(backpack, p),
        "overlay": lambda p: figures.overlay(normal, backpack, p),
        "overlay cycle": lambda p: figures.overlay(cycles, gait_cycles(backpack), p, axis="cycle"),
        "similarity_matrix": lambda p: figures.similarity_matrix(D, ["a", "b"], p, "D"),
        "validation_matrix": lambda p: figures.validation_matrix(D, ["a", "b"], ["x", "y"], p, "V"),
    }
    session = (matplotlib.get_backend(), plt.get_fignums(), plt.gcf())
    assert session[0] == "svg" and session[1] == [svg_session.number]
    for name, make in makers.items():
        _assert_image(make(tmp_path / f"{name}.png"), 5_000)
        assert (matplotlib.get_backend(), plt.get_fignums(), plt.gcf()) == session, name
