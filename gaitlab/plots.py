"""Matplotlib figures (sits on top of the data flow; nothing below imports it).

Uses the non-interactive Agg backend so it works headless and in CI.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from gaitlab.errors import FigureError
from gaitlab.joints import JOINTS

__all__ = ["FigureError", "plot_comparison", "plot_series", "save_figure"]

_STANCE_COLOUR = {"right": "#d8e6f5", "left": "#f7e3d0"}


def save_figure(fig: Any, path: str | os.PathLike[str]) -> Path:
    """Write a matplotlib figure atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    fmt = path.suffix[1:].lower()
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise FigureError(
            f"{path}: cannot write a figure as {fmt or 'a file without suffix'!r}; use one of {', '.join(sorted(supported))}"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format=fmt, dpi=100)
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _stance_spans(time: np.ndarray, stance: np.ndarray) -> list[tuple[float, float, str]]:
    spans, start = [], 0
    for k in range(1, len(stance) + 1):
        if k == len(stance) or stance[k] != stance[start]:
            spans.append((float(time[start]), float(time[min(k, len(time) - 1)]), str(stance[start])))
            start = k
    return spans


def _joint_figure(
    time_s: np.ndarray,
    stance: np.ndarray,
    series: list[tuple[np.ndarray, dict]],
    path: str | os.PathLike[str],
    *,
    ylabel: str,
    title: str,
    scale: float,
) -> Path:
    """One panel per public joint over time, stance shaded; ``series`` are (values (T, 11), style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(4, 3, figsize=(12, 10), sharex=True, constrained_layout=True)
    spans = _stance_spans(np.asarray(time_s), np.asarray(stance))
    flat = list(axes.flat)
    for k, ax in enumerate(flat):
        if k >= len(JOINTS):
            ax.axis("off")
            lines, names = flat[0].get_legend_handles_labels()
            patches = [Patch(color=c, label=f"{s} stance") for s, c in _STANCE_COLOUR.items()]
            ax.legend(handles=lines + patches, labels=names + [p.get_label() for p in patches], loc="center")
            continue
        for t0, t1, s in spans:
            ax.axvspan(t0, t1, color=_STANCE_COLOUR[s], lw=0)
        for values, style in series:
            ax.plot(time_s, np.asarray(values)[:, k] * scale, **style)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_title(JOINTS[k], fontsize=10)
        ax.set_ylabel(ylabel)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def plot_series(
    time_s: np.ndarray,
    stance: np.ndarray,
    values: np.ndarray,
    path: str | os.PathLike[str],
    *,
    ylabel: str,
    title: str,
    scale: float = 1.0,
) -> Path:
    """One panel per public joint over time, stance phases shaded (right blue, left orange).

    Args:
        values: (T, 11) in public order; multiplied by ``scale`` for display.
        ylabel: unit label of the panels, e.g. ``"N·m"`` or ``"deg"``.
    """
    style = {"color": "k", "lw": 1.2}
    return _joint_figure(time_s, stance, [(values, style)], path, ylabel=ylabel, title=title, scale=scale)


def plot_comparison(
    time_s: np.ndarray,
    stance: np.ndarray,
    values: np.ndarray,
    other: np.ndarray,
    path: str | os.PathLike[str],
    *,
    labels: tuple[str, str],
    title: str,
    ylabel: str,
    scale: float = 1.0,
) -> Path:
    """Two (T, 11) series on the same panels (first solid black, second dashed red)."""
    series = [
        (values, {"color": "k", "lw": 1.2, "label": labels[0]}),
        (other, {"color": "tab:red", "lw": 1.0, "ls": "--", "label": labels[1]}),
    ]
    return _joint_figure(time_s, stance, series, path, ylabel=ylabel, title=title, scale=scale)
