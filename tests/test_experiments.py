"""The study end to end (small cohort), offline on the built-in gait, through the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.cli import main
from gaitlab.study.run import METHODS, SIGNALS, run_study


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory):
    return run_study(tmp_path_factory.mktemp("study"), None, per_class=3, seed=3)


def test_twelve_matrices_with_their_shapes(study) -> None:
    for signal in SIGNALS:
        for method in METHODS:
            d = study.matrices[f"{signal}_{method}"]
            v = study.matrices[f"validation_{signal}_{method}"]
            assert d.shape == (9, 9) and v.shape == (9, 5)
            np.testing.assert_allclose(d, d.T, atol=1e-9)
            assert np.all(np.diag(d) < 1e-6) and np.all(d >= -1e-12)
            for suffix in (".csv", ".png"):
                assert study.files[f"{signal}_{method}{suffix}"].stat().st_size > 0


def test_members_are_labelled_synthetic_with_their_spec(study) -> None:
    for member in study.cohort + study.validation:
        assert member.metadata["synthetic"] is True
        assert member.metadata["spec"]["condition"] in ("normal", "backpack", "limp", "stiff_knee")
    assert [m.label for m in study.cohort] == ["normal"] * 3 + ["backpack"] * 3 + ["limping"] * 3


def test_report_says_what_is_synthesized(study) -> None:
    text = study.files["report"].read_text()
    assert "all synthesized" in text and "not itself a measured trial" in text
    assert text.count("| angles |") == 3 and text.count("| torques |") == 3
    for row in study.numbers:
        assert 0.0 <= row["loo_1nn"] <= 1.0


def test_reproduce_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--offline", "--per-class", "2", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "[1/5] normal references" in out and "wrote" in out
    assert (tmp_path / "report.md").exists()
