"""Reference gaits for synthesis: angles, velocities and the torques that produce them.

A :class:`ReferenceGait` is a normal walking sequence with its inverse-dynamics torques on the
unedited body, sampled densely and interpolated in time: angles in trunk-pitch coordinates
(continuous across switches, cubic splines), torques piecewise within each stance phase
(cubic splines per phase, so a switch never blends two models' torques).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from gaitlab.arrays import frozen_copy
from gaitlab.body.model import GaitModel
from gaitlab.dynamics.inverse import InverseDynamics, rnea_frames
from gaitlab.errors import GaitlabError
from gaitlab.joints import BODY_JOINTS, STANCES, Stance
from gaitlab.synthesis.normal_gait import load_normal_gait
from gaitlab.trajectory import from_trunk_pitch, to_trunk_pitch

__all__ = ["ReferenceGait"]


@dataclass(frozen=True, eq=False)
class ReferenceGait:
    """A walking sequence with its driving torques.

    Attributes:
        time_s: (T,) [s]; stance: (T,) labels.
        angles_rad, velocities_radps, torques_nm: (T, 11) public order.
        period_s: stride period when the sequence is one periodic stride (it then repeats
            forever), else None (the sequence ends at ``time_s[-1]``).
    """

    time_s: np.ndarray
    stance: np.ndarray
    angles_rad: np.ndarray
    velocities_radps: np.ndarray
    torques_nm: np.ndarray
    period_s: float | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)
    _splines: dict[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        for name in ("time_s", "stance", "angles_rad", "velocities_radps", "torques_nm"):
            object.__setattr__(self, name, frozen_copy(getattr(self, name)))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))
        t, st = self.time_s, self.stance
        bc = "periodic" if self.period_s is not None else "not-a-knot"
        continuous = to_trunk_pitch(self.angles_rad, st)
        cont_v = to_trunk_pitch(self.velocities_radps, st)
        if self.period_s is not None:
            # close the loop exactly for the periodic spline
            continuous = np.vstack([continuous, continuous[:1]])
            cont_v = np.vstack([cont_v, cont_v[:1]])
            t = np.append(t, t[0] + self.period_s)
        self._splines["q"] = CubicSpline(t, continuous, bc_type=bc, axis=0)
        self._splines["v"] = CubicSpline(t, cont_v, bc_type=bc, axis=0)
        phases = []
        starts = np.flatnonzero(np.r_[True, st[1:] != st[:-1]])
        ends = np.r_[starts[1:], len(st)]
        for a, b in zip(starts, ends):
            if b - a < 2:
                raise GaitlabError(
                    f"stance phase at frame {a} has {b - a} sample(s); need at least 2 to interpolate"
                )
            phases.append(
                (self.time_s[a], str(st[a]), CubicSpline(self.time_s[a:b], self.torques_nm[a:b], axis=0))
            )
        self._splines["phases"] = phases

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def _wrap(self, t: float) -> float:
        if self.period_s is None:
            return float(np.clip(t, self.time_s[0], self.time_s[-1]))
        return float(self.time_s[0] + np.mod(t - self.time_s[0], self.period_s))

    def stance_at(self, t: float) -> Stance:
        tw = self._wrap(t)
        k = int(np.searchsorted(self.time_s, tw, side="right")) - 1
        return str(self.stance[max(k, 0)])  # type: ignore[return-value]

    def _wrap_many(self, times: np.ndarray) -> np.ndarray:
        if self.period_s is None:
            return np.clip(times, self.time_s[0], self.time_s[-1])
        return self.time_s[0] + np.mod(times - self.time_s[0], self.period_s)

    def states_at(self, times: np.ndarray, stance: Stance) -> tuple[np.ndarray, np.ndarray]:
        """Reference (q, v), each (N, 11), at many times, in trunk-pitch coordinates."""
        tw = self._wrap_many(np.asarray(times, dtype=float))
        return self._splines["q"](tw), self._splines["v"](tw)

    def state_at(self, t: float, stance: Stance) -> tuple[np.ndarray, np.ndarray]:
        """Reference (q, v) at time t, expressed for the given stance foot."""
        tw = self._wrap(t)
        st = np.array([stance])
        q = from_trunk_pitch(self._splines["q"](tw)[None], st)[0]
        v = from_trunk_pitch(self._splines["v"](tw)[None], st)[0]
        return q, v

    def torques_at(self, times: np.ndarray, stance: Stance | None = None) -> np.ndarray:
        """Reference torques (N, 11) at many times.

        An analytic reference (:meth:`from_normal_gait`) computes them exactly, for the given
        ``stance`` model when one is named (so a switch that falls between samples is exact);
        a sampled one interpolates within the reference's own stance phases.
        """
        times = np.asarray(times, dtype=float)
        exact = self._splines.get("exact")
        if exact is not None:
            return exact(times, stance)
        tw = self._wrap_many(times)
        phases = self._splines["phases"]
        which = np.maximum(np.searchsorted([p[0] for p in phases], tw, side="right") - 1, 0)
        out = np.empty((times.size, self.torques_nm.shape[1]))
        for k in np.unique(which):
            rows = which == k
            out[rows] = phases[k][2](tw[rows])
        return out

    def torque_at(self, t: float) -> np.ndarray:
        """Reference torques at time t (the phase of the reference stance at t)."""
        tw = self._wrap(t)
        phases = self._splines["phases"]
        k = max(0, int(np.searchsorted([p[0] for p in phases], tw, side="right")) - 1)
        return phases[k][2](tw)

    @classmethod
    def from_normal_gait(
        cls, model: GaitModel, rate_hz: float = 1000.0, stride_time_s: float | None = None
    ) -> ReferenceGait:
        """The built-in normal gait with exact derivatives (from its Fourier series) and torques.

        ``stride_time_s`` replays the same angle curves faster or slower (default: as fitted).
        """
        gait = load_normal_gait()
        period = gait.stride_time_s if stride_time_s is None else float(stride_time_s)
        n = int(round(period * rate_hz))
        time = np.arange(n) * (period / n)
        phase = time / period
        names = ("trunk_pitch", *BODY_JOINTS)
        q = np.column_stack([gait.evaluate(phase, c) for c in names])
        v = np.column_stack([gait.evaluate(phase, c, 1) for c in names]) / period
        a = np.column_stack([gait.evaluate(phase, c, 2) for c in names]) / period**2
        stance = gait.stance_at(phase)
        q, v, a = (from_trunk_pitch(x, stance) for x in (q, v, a))
        tau = np.empty_like(q)
        for s in STANCES:
            rows = stance == s
            tau[rows] = rnea_frames(model[s], q[rows], v[rows], a[rows])
        meta = {"source": gait.name, "label": gait.label, "body": model.body.table}
        ref = cls(time, stance, q, v, tau, period, meta)

        def exact(times: np.ndarray, on: Stance | None) -> np.ndarray:
            # inverse dynamics of the Fourier series itself at any instant (no interpolation)
            ph = np.mod(times, period) / period
            st = gait.stance_at(ph) if on is None else np.full(ph.shape, on)
            terms = [x / period**d for d, x in enumerate(gait.evaluate_many(ph, names, (0, 1, 2)))]
            qq, vv, aa = (from_trunk_pitch(x, st) for x in terms)
            out = np.empty_like(qq)
            for s_ in STANCES:
                rows = st == s_
                if rows.any():
                    # one thread: a phase's stage times are too few to pay for a thread pool
                    out[rows] = rnea_frames(model[s_], qq[rows], vv[rows], aa[rows], threads=1)
            return out

        ref._splines["exact"] = exact
        return ref

    @classmethod
    def from_inverse_dynamics(cls, result: InverseDynamics, *, periodic: bool = False) -> ReferenceGait:
        """A measured (or any) sequence and its inverse-dynamics torques.

        A one-sample stance phase at either end (a recording that stops just after a heel
        strike, or starts just before one) holds no motion to interpolate and is left out;
        ``metadata['trimmed_frames']`` counts the frames left out at (start, end).
        """
        st = np.asarray(result.stance)
        keep = slice(0, len(st))
        if len(st) > 2 and st[0] != st[1]:
            keep = slice(1, keep.stop)
        if len(st) > 2 and st[-1] != st[-2]:
            keep = slice(keep.start, len(st) - 1)
        time = result.time_s[keep]
        period = float(time[-1] - time[0] + np.median(np.diff(time))) if periodic else None
        meta = dict(result.metadata)
        if keep != slice(0, len(st)):
            meta["trimmed_frames"] = (keep.start, len(st) - keep.stop)
        return cls(
            time,
            st[keep],
            result.angles_rad[keep],
            result.velocities_radps[keep],
            result.torques_nm[keep],
            period,
            meta,
        )
