"""Figures that compare gaits (sits on top of the data flow; nothing below imports it).

* :func:`gait_cycle_angles`: the 11 public angles over a time-normalised gait cycle (0–100 %),
  several sequences overlaid (the study's Fig. 4);
* :func:`torques_with_stance`: torques over time with the stance phases shaded;
* :func:`overlay`: a measured and a synthesized sequence, angles or torques, on one set of axes;
* :func:`similarity_matrix`: a distance or similarity matrix with its classes marked.

A gait cycle runs from one right-foot contact (left → right stance switch) to the next.
Figures are drawn on their own Agg canvas (no pyplot, no global backend) and written
atomically: a temporary file beside the target, then a rename. Told which sequences are
measured and which synthesized (``sources``), a figure says so in its title.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.joints import JOINTS, N_JOINTS
from gaitlab.plots import FigureError, plot_series, save_figure

__all__ = [
    "CYCLE_POINTS",
    "SOURCES",
    "FigureError",
    "gait_cycle_angles",
    "gait_cycles",
    "overlay",
    "similarity_matrix",
    "torques_with_stance",
]

#: Samples of a time-normalised cycle: 0, 1, ..., 100 % of the cycle.
CYCLE_POINTS = 101
#: What a sequence can be told to be.
SOURCES = ("measured", "synthesized")
_SIGNALS: dict[str, tuple[str, Callable[[np.ndarray], np.ndarray], str]] = {
    "angles": ("angles_rad", np.degrees, "deg"),
    "torques": ("torques_nm", lambda x: x, "N·m"),
}


def _values(sequence: Any, attribute: str, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, stance, values) of anything with ``time_s``, ``stance`` and ``attribute``."""
    for name in ("time_s", "stance", attribute):
        if not hasattr(sequence, name):
            raise FigureError(f"{what} ({type(sequence).__name__}) has no {name}")
    time = np.asarray(sequence.time_s, dtype=float)
    if time.ndim != 1:
        raise ShapeError(f"{what} time", "(T,)", time.shape)
    stance = np.asarray(sequence.stance).astype(str)
    values = np.asarray(getattr(sequence, attribute), dtype=float)
    if stance.shape != time.shape:
        raise ShapeError(f"{what} stance", f"(T,) with T = {time.size}", stance.shape)
    if values.shape != (time.size, N_JOINTS):
        raise ShapeError(f"{what} {attribute}", f"(T, {N_JOINTS}) with T = {time.size}", values.shape)
    return time, stance, values


def gait_cycles(sequence: Any, attribute: str = "angles_rad", what: str = "sequence") -> np.ndarray:
    """(n, 101, 11) every complete gait cycle of ``sequence``, time-normalised.

    Cycles run between right-foot contacts, the frames where the stance switches from left to
    right. A synthesized walk (``metadata['synthetic']``) starts and ends at stance switches,
    so its first frame counts as a contact when it is in right stance, and its last frame
    when it is in left stance. The ``ground`` column is the stance foot's: from the right
    foot's at 0 % to the left foot's at 100 %.

    Args:
        sequence: a Trajectory, Synthesis or inverse-dynamics result.
        attribute: ``angles_rad`` or ``torques_nm``.

    Raises:
        TrajectoryError: fewer than two right-foot contacts.

    >>> import gaitlab
    >>> t = np.arange(201) / 100.0
    >>> stance = np.where(t % 1.0 < 0.5, "right", "left")
    >>> stance[-1] = "left"
    >>> walk = gaitlab.Trajectory(t, stance, np.zeros((201, 11)), {"synthetic": True})
    >>> gait_cycles(walk).shape
    (2, 101, 11)
    """
    time, stance, values = _values(sequence, attribute, what)
    contacts: list[int | np.integer] = list(
        np.flatnonzero((stance[1:] == "right") & (stance[:-1] == "left")) + 1
    )
    if bool(getattr(sequence, "metadata", {}).get("synthetic")):
        if stance[0] == "right":
            contacts.insert(0, 0)
        if stance[-1] == "left":
            contacts.append(time.size - 1)
    if len(contacts) < 2:
        raise TrajectoryError(
            f"{what} has {len(contacts)} right-foot contact(s) (left → right stance switches) "
            f"in frames 0-{time.size - 1}; a gait cycle needs two"
        )
    out = np.empty((len(contacts) - 1, CYCLE_POINTS, N_JOINTS))
    for i, (a, b) in enumerate(zip(contacts[:-1], contacts[1:])):
        grid = np.linspace(time[a], time[b], CYCLE_POINTS)
        out[i] = np.column_stack(
            [np.interp(grid, time[a : b + 1], values[a : b + 1, j]) for j in range(N_JOINTS)]
        )
        # ``ground`` belongs to the foot in stance: up to 100 % that is the left foot, so the
        # right foot's value at the closing contact stays out (it is the next cycle's 0 %)
        last = b if stance[b] == "left" else b - 1
        out[i, :, 0] = np.interp(grid, time[a : last + 1], values[a : last + 1, 0])
    return out


def _cycles(item: Any, attribute: str, what: str) -> np.ndarray:
    """(n, 101, 11) from a sequence, or from given cycles (m, 11) / (n, m, 11) resampled to 101."""
    if not isinstance(item, np.ndarray):
        return gait_cycles(item, attribute, what)
    arr = np.asarray(item, dtype=float)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1] < 2 or arr.shape[2] != N_JOINTS:
        raise ShapeError(
            f"{what} gait cycle", f"(m, {N_JOINTS}) or (n, m, {N_JOINTS}) with m >= 2", item.shape
        )
    src = np.linspace(0.0, 100.0, arr.shape[1])
    grid = np.linspace(0.0, 100.0, CYCLE_POINTS)
    return np.stack([np.column_stack([np.interp(grid, src, c[:, j]) for j in range(N_JOINTS)]) for c in arr])


def _source_note(names: Sequence[str], sources: Sequence[str | None] | None) -> str:
    """``measured: a, b; synthesized: c`` from per-item names and sources ('' when not told)."""
    if sources is None:
        return ""
    if len(sources) != len(names):
        raise ShapeError("sources", f"({len(names)},), one per sequence", (len(sources),))
    groups: dict[str, list[str]] = {s: [] for s in SOURCES}
    for name, source in zip(names, sources):
        if source is None:
            continue
        if source not in SOURCES:
            raise FigureError(f"source of {name!r} must be one of {SOURCES} or None, got {source!r}")
        if name not in groups[source]:
            groups[source].append(name)
    return "; ".join(f"{s}: {', '.join(groups[s])}" for s in SOURCES if groups[s])


def _titled(title: str, note: str) -> str:
    return f"{title}\n({note})" if note else title


def _figure(rows: int, cols: int, size: tuple[float, float]) -> tuple[Any, np.ndarray]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False))


def _joint_panels(
    curves: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray | None, dict]],
    *,
    xlabel: str,
    ylabel: str,
    title: str,
    path: str | os.PathLike[str],
) -> Path:
    """One panel per public joint; each curve is (x, y (n, 11), spread (n, 11) or None, style)."""
    fig, axes = _figure(4, 3, (12, 10))
    flat = list(axes.ravel())  # (indexing a numpy flatiter moves it)
    for k, ax in enumerate(flat):
        if k >= N_JOINTS:
            ax.axis("off")
            handles, labels = flat[0].get_legend_handles_labels()
            ax.legend(handles, labels, loc="center")
            continue
        for x, y, spread, style in curves:
            (line,) = ax.plot(x, y[:, k], lw=1.4, **style)
            if spread is not None:
                ax.fill_between(
                    x,
                    y[:, k] - spread[:, k],
                    y[:, k] + spread[:, k],
                    color=line.get_color(),
                    alpha=0.15,
                    lw=0,
                )
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_title(JOINTS[k], fontsize=10)
        ax.set_ylabel(ylabel)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    for ax in flat[N_JOINTS - axes.shape[1] : axes.size - axes.shape[1]]:  # above an empty panel
        ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_xlabel(xlabel)
    fig.suptitle(title)
    return save_figure(fig, path)


def _labels_for(items: Sequence[Any], labels: Sequence[str]) -> list[str]:
    if len(labels) != len(items):
        raise ShapeError("labels", f"({len(items)},), one per sequence", (len(labels),))
    if not items:
        raise FigureError("no sequences to plot")
    return [str(label) for label in labels]


def gait_cycle_angles(
    sequences: Sequence[Any],
    labels: Sequence[str],
    path: str | os.PathLike[str],
    *,
    sources: Sequence[str | None] | None = None,
    title: str = "Joint angles over the gait cycle",
) -> Path:
    """The 11 public angles [deg] over the gait cycle [%], one line per sequence (mean ± SD band).

    Args:
        sequences: Trajectories, Syntheses or inverse-dynamics results (their complete cycles,
            :func:`gait_cycles`, are averaged), or gait cycles as arrays (m, 11) or (n, m, 11)
            [rad] sampled evenly from 0 to 100 %.
        labels: one legend entry per sequence.
        path: the image file (its suffix picks the format).
        sources: per sequence ``measured``, ``synthesized`` or None; the title then says which
            is which.
    """
    names = _labels_for(sequences, labels)
    note = _source_note(names, sources)
    x = np.linspace(0.0, 100.0, CYCLE_POINTS)
    curves = []
    for name, item in zip(names, sequences):
        cycles = np.degrees(_cycles(item, "angles_rad", name))
        spread = cycles.std(axis=0) if len(cycles) > 1 else None
        curves.append((x, cycles.mean(axis=0), spread, {"label": name}))
    return _joint_panels(curves, xlabel="gait cycle [%]", ylabel="deg", title=_titled(title, note), path=path)


def torques_with_stance(
    result: Any,
    path: str | os.PathLike[str],
    *,
    source: str | None = None,
    name: str = "",
    title: str = "Joint torques",
) -> Path:
    """Torques [N·m] over time, one panel per joint, right (blue) and left (orange) stance shaded.

    Args:
        result: a Synthesis or an inverse-dynamics result (``time_s``, ``stance``, ``torques_nm``).
        source: ``measured`` or ``synthesized`` (said in the title); name: what it is, e.g. ``backpack``.
    """
    time, stance, torques = _values(result, "torques_nm", name or "result")
    note = _source_note([name or "this sequence"], None if source is None else [source])
    return plot_series(time, stance, torques, path, ylabel="N·m", title=_titled(title, note))


def overlay(
    measured: Any,
    synthesized: Any,
    path: str | os.PathLike[str],
    signal: str = "angles",
    *,
    axis: str = "time",
    title: str | None = None,
) -> Path:
    """A measured and a synthesized sequence on the same panels, labelled ``measured`` / ``synthesized``.

    Args:
        measured, synthesized: Trajectories, Syntheses or inverse-dynamics results.
        signal: ``angles`` [deg] or ``torques`` [N·m].
        axis: ``time`` (seconds from each sequence's first frame) or ``cycle`` (mean gait
            cycles, :func:`gait_cycles`).
    """
    if signal not in _SIGNALS:
        raise FigureError(f"signal must be one of {tuple(_SIGNALS)}, got {signal!r}")
    if axis not in ("time", "cycle"):
        raise FigureError(f"axis must be 'time' or 'cycle', got {axis!r}")
    attribute, convert, unit = _SIGNALS[signal]
    styles = {"measured": {"color": "k", "ls": "-"}, "synthesized": {"color": "tab:red", "ls": "--"}}
    curves = []
    for label, item in (("measured", measured), ("synthesized", synthesized)):
        if axis == "cycle":
            cycles = convert(gait_cycles(item, attribute, label))
            x, y = np.linspace(0.0, 100.0, CYCLE_POINTS), cycles.mean(axis=0)
        else:
            time, _, values = _values(item, attribute, label)
            x, y = time - time[0], convert(values)
        curves.append((x, y, None, {"label": label, **styles[label]}))
    if title is None:
        title = f"Joint {signal}: measured (solid black) vs synthesized (dashed red)"
    xlabel = "gait cycle [%]" if axis == "cycle" else "time [s]"
    return _joint_panels(curves, xlabel=xlabel, ylabel=unit, title=title, path=path)


def similarity_matrix(
    D: Any,
    labels: Sequence[str],
    path: str | os.PathLike[str],
    title: str,
    *,
    sources: Sequence[str | None] | None = None,
    colorbar_label: str = "distance",
    cmap: str = "viridis",
) -> Path:
    """A matrix image, rows and columns grouped by class, lines between the class blocks.

    Args:
        D: (n, n) distances or similarities between n sequences.
        labels: (n,) class of each sequence; rows are regrouped by class in order of first
            appearance (stable within a class), so every class is one block.
        sources: per sequence ``measured``, ``synthesized`` or None, summarised in the title.
    """
    matrix = np.asarray(D, dtype=float)
    names = [str(x) for x in labels]
    n = len(names)
    if matrix.shape != (n, n):
        raise ShapeError("similarity matrix", f"(n, n) with n = {n} labels", matrix.shape)
    if n == 0:
        raise FigureError("the similarity matrix is empty")
    note = _source_note(names, sources)
    classes = list(dict.fromkeys(names))
    order = np.array(sorted(range(n), key=lambda i: classes.index(names[i])))
    matrix = matrix[np.ix_(order, order)]
    counts = np.array([names.count(c) for c in classes])
    edges = np.r_[0, np.cumsum(counts)]
    centres = 0.5 * (edges[:-1] + edges[1:]) - 0.5
    fig, axes = _figure(1, 1, (7.5, 6.5))
    ax = axes.flat[0]
    image = ax.imshow(np.ma.masked_invalid(matrix), cmap=cmap, interpolation="nearest")
    for edge in edges[1:-1] - 0.5:
        ax.axhline(edge, color="w", lw=1.5)
        ax.axvline(edge, color="w", lw=1.5)
    ax.set_xticks(centres, classes, rotation=45, ha="right")
    ax.set_yticks(centres, classes)
    ax.tick_params(length=0)
    fig.colorbar(image, ax=ax, label=colorbar_label)
    ax.set_title(_titled(title, note))
    return save_figure(fig, path)
