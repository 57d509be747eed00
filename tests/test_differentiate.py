"""Finite differences and smoothing: exact cases, filter response, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

import gaitlab
from gaitlab.dynamics.differentiate import Smoothing, central_differences, derivatives
from gaitlab.errors import TrajectoryError


def test_central_differences_exact_on_quadratics() -> None:
    t = np.linspace(0.0, 1.0, 21)
    x = (3 * t**2 - 2 * t + 1)[:, None]
    vel, acc = central_differences(x, t[1] - t[0])
    np.testing.assert_allclose(vel[:, 0], 6 * t - 2, atol=1e-10)
    np.testing.assert_allclose(acc[:, 0], 6.0, atol=1e-8)


def test_central_differences_converge_second_order() -> None:
    errors = []
    for n in (101, 201):
        t = np.linspace(0, 1, n)
        _, acc = central_differences(np.sin(2 * np.pi * t)[:, None], t[1] - t[0])
        errors.append(np.abs(acc[1:-1, 0] + (2 * np.pi) ** 2 * np.sin(2 * np.pi * t[1:-1])).max())
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize("fs", [60.0, 100.0, 600.0])
def test_two_pass_butterworth_is_minus_3db_at_cutoff(fs: float) -> None:
    cutoff = 6.0
    t = np.arange(0, 40, 1 / fs)
    x = np.sin(2 * np.pi * cutoff * t)[:, None]
    y, _, _ = derivatives(t, x, Smoothing("butterworth", cutoff_hz=cutoff))
    mid = slice(len(t) // 4, 3 * len(t) // 4)
    gain = np.sqrt(np.mean(y[mid, 0] ** 2) / np.mean(x[mid, 0] ** 2))
    assert gain == pytest.approx(1 / np.sqrt(2), abs=0.01)
    # without the correction a single design run twice would be about -6 dB
    b, a = signal.butter(2, cutoff / (fs / 2))
    naive = signal.filtfilt(b, a, x[:, 0])
    assert np.sqrt(np.mean(naive[mid] ** 2) / np.mean(x[mid, 0] ** 2)) < 0.55


def test_savgol_derivatives_of_a_cubic_are_exact() -> None:
    t = np.arange(50) / 100.0
    x = (t**3)[:, None]
    pos, vel, acc = derivatives(t, x, Smoothing("savgol", window=11, polyorder=3))
    np.testing.assert_allclose(vel[:, 0], 3 * t**2, atol=1e-9)
    np.testing.assert_allclose(acc[:, 0], 6 * t, atol=1e-7)


def test_smoothing_removes_noise_from_accelerations() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(0, 2, 0.01)
    truth = np.sin(2 * np.pi * t)
    x = (truth + rng.normal(0, 1e-3, t.size))[:, None]
    _, _, raw = derivatives(t, x, Smoothing("none"))
    _, _, filt = derivatives(t, x, Smoothing("butterworth", cutoff_hz=6.0))
    inner = slice(20, -20)
    true_acc = -((2 * np.pi) ** 2) * truth
    assert (
        np.abs(filt[inner, 0] - true_acc[inner]).max() < 0.2 * np.abs(raw[inner, 0] - true_acc[inner]).max()
    )


@pytest.mark.parametrize(
    ("time", "smoothing", "message"),
    [
        (np.arange(3) / 100, Smoothing("none"), "too few frames to differentiate: got 3, need at least 4"),
        (
            np.arange(9) / 100,
            Smoothing("butterworth"),
            "too few frames to filter: got 9, Butterworth needs more than 9",
        ),
        (np.arange(8) / 100, Smoothing("savgol"), "too few frames for a Savitzky-Golay window of 11: got 8"),
        (
            np.array([0, 0.01, 0.02, 0.04, 0.05, 0.06]),
            Smoothing("none"),
            "sampling is not uniform: step 0.02 s between frames 2 and 3",
        ),
        (
            np.arange(200) / 20,
            Smoothing("butterworth", cutoff_hz=9.5),
            "too close to the Nyquist frequency 10 Hz",
        ),
    ],
)
def test_bad_differentiation_input(time: np.ndarray, smoothing: Smoothing, message: str) -> None:
    with pytest.raises(TrajectoryError) as err:
        derivatives(time, np.zeros((time.size, 2)), smoothing)
    assert message in str(err.value)


def test_bad_smoothing_parameters() -> None:
    with pytest.raises(
        TrajectoryError, match="smoothing method must be 'butterworth', 'savgol' or 'none', got 'kalman'"
    ):
        Smoothing("kalman")  # type: ignore[arg-type]
    with pytest.raises(TrajectoryError, match="odd window"):
        Smoothing("savgol", window=10)
    assert issubclass(TrajectoryError, gaitlab.GaitlabError)
