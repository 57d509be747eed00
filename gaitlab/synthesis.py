"""Gait synthesis: replay a normal torque sequence on a (possibly edited) body (reference → **synthesis**).

The driving torque is the reference's torque plus a tracking term ("neuromuscular
stiffness"), a PD law on the joint angles towards the reference:

    τ = τ_ref(t) + K_p (q_ref(t) − q) + K_d (q̇_ref(t) − q̇)

with the reference expressed for the current stance foot. Gains are per joint
(:class:`Tracking`); zero gains give pure open-loop replay. Single-support phases follow the
reference's stance schedule; each phase is integrated with fixed-step RK4 on that stance's
model, and the chain is re-rooted at the next foot between phases (:mod:`gaitlab.walker`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from gaitlab.body import Body
from gaitlab.errors import GaitlabError
from gaitlab.forward import SimulationDiverged
from gaitlab.joints import N_JOINTS, Stance
from gaitlab.loads import Condition, Normal
from gaitlab.model import GaitModel
from gaitlab.reference import ReferenceGait
from gaitlab.trajectory import Trajectory, from_trunk_pitch, to_trunk_pitch
from gaitlab.walker import foot_points, switch_stance

__all__ = ["DEFAULT_TRACKING", "Synthesis", "Tracking", "synthesize"]

NORMAL = Normal()

#: Limits beyond which a walk is called diverged.
TRUNK_LIMIT_RAD = np.radians(60.0)
HIP_HEIGHT_FRACTION = 0.5


@dataclass(frozen=True)
class Tracking:
    """PD tracking gains per public joint.

    Attributes:
        kp_nm_per_rad: (11,) stiffness [N·m/rad].
        kd_nms_per_rad: (11,) damping [N·m·s/rad].
    """

    kp_nm_per_rad: tuple[float, ...] = (0.0,) * N_JOINTS
    kd_nms_per_rad: tuple[float, ...] = (0.0,) * N_JOINTS
    frequency_hz: float | None = None
    damping_ratio: float = 1.0
    floor_nm_per_rad: float = 0.0

    def gains(self, sm: Any, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kd), each (11, 11), at pose ``q`` of stance model ``sm``.

        Fixed gains are diagonal. Modal gains (``frequency_hz`` set) are, at the phase's first
        reference pose, K_p = ω² M − ∂G/∂q and K_d = 2ζω M: the stiffness first cancels the
        toppling stiffness of gravity, then, linearised about the reference, every mode of the
        tracking error has the natural frequency ``frequency_hz`` and damping ratio
        ``damping_ratio``, however light (foot) or heavy (whole body) the joint's load.
        """
        kp, kd = np.diag(self.kp_nm_per_rad), np.diag(self.kd_nms_per_rad)
        if self.frequency_hz is None:
            return kp, kd
        qm = sm.to_model(q)
        mass = pin.crba(sm.model, sm.data, qm)
        mass = np.triu(mass) + np.triu(mass, 1).T
        mass = mass[np.ix_(sm.index, sm.index)]
        eps = 1e-6
        dgrav = np.empty((N_JOINTS, N_JOINTS))
        for j in range(N_JOINTS):
            step = np.zeros(N_JOINTS)
            step[sm.index[j]] = eps
            plus = pin.computeGeneralizedGravity(sm.model, sm.data, qm + step).copy()
            minus = pin.computeGeneralizedGravity(sm.model, sm.data, qm - step).copy()
            dgrav[:, j] = ((plus - minus) / (2 * eps))[sm.index]
        omega = 2 * np.pi * self.frequency_hz
        kp = kp + mass * omega**2 - 0.5 * (dgrav + dgrav.T)
        kd = kd + mass * 2 * self.damping_ratio * omega
        if self.floor_nm_per_rad > 0:
            # light links (feet, hands) get at least this stiffness, damped for the inertia the
            # joint sees with every other joint free (1 / (M^-1)_jj, the smallest it can see)
            diag = 1.0 / np.diag(np.linalg.inv(mass))
            kp = kp + np.diag(np.full(N_JOINTS, self.floor_nm_per_rad))
            kd = kd + np.diag(2 * self.damping_ratio * np.sqrt(self.floor_nm_per_rad * diag))
        return kp, kd

    @classmethod
    def modal(
        cls, frequency_hz: float, damping_ratio: float = 1.0, floor_nm_per_rad: float = 20.0
    ) -> Tracking:
        """Gains that give every joint the natural frequency ``frequency_hz`` [Hz].

        ``floor_nm_per_rad`` adds a minimum joint stiffness [N·m/rad] (with matching damping)
        so that light links — feet, hands — are not left nearly free by inertia-scaled gains
        when the replayed torques are interpolated from samples.
        """
        if not (frequency_hz > 0 and damping_ratio >= 0 and floor_nm_per_rad >= 0):
            raise GaitlabError(
                "need frequency_hz > 0, damping_ratio >= 0 and floor_nm_per_rad >= 0, got "
                f"{frequency_hz}, {damping_ratio}, {floor_nm_per_rad}"
            )
        return cls(
            frequency_hz=float(frequency_hz),
            damping_ratio=float(damping_ratio),
            floor_nm_per_rad=float(floor_nm_per_rad),
        )

    def __post_init__(self) -> None:
        for name in ("kp_nm_per_rad", "kd_nms_per_rad"):
            values = tuple(float(x) for x in np.broadcast_to(getattr(self, name), (N_JOINTS,)))
            if any(x < 0 or not np.isfinite(x) for x in values):
                raise GaitlabError(f"tracking gains must be finite and >= 0, got {name}={values}")
            object.__setattr__(self, name, values)

    @classmethod
    def zero(cls) -> Tracking:
        """Pure open-loop torque replay."""
        return cls((0.0,) * N_JOINTS, (0.0,) * N_JOINTS)

    @classmethod
    def uniform(cls, kp: float, kd: float, arm_scale: float = 0.1) -> Tracking:
        """Gain ``kp``/``kd`` on ground and leg joints, ``arm_scale`` times that on the arms."""
        scale = np.array([1.0] * 7 + [arm_scale] * 4)
        return cls(tuple(kp * scale), tuple(kd * scale))


#: Default "neuromuscular stiffness": modal tracking at 2 Hz, critically damped, with a
#: 20 N·m/rad floor.
DEFAULT_TRACKING = Tracking.modal(2.0, 1.0)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Synthesis:
    """A synthesized walk.

    Attributes:
        time_s, stance: per output frame.
        angles_rad, velocities_radps: (T, 11) public order.
        torques_nm: (T, 11) the torques that actually drove the model (feed-forward + tracking).
        pivot_m: (T, 2) world (x, z) of the stance pivot [m].
        metadata: ``synthetic: True``, the condition spec, tracking gains, reference source.
    """

    time_s: np.ndarray
    stance: np.ndarray
    angles_rad: np.ndarray
    velocities_radps: np.ndarray
    torques_nm: np.ndarray
    pivot_m: np.ndarray
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("time_s", "stance", "angles_rad", "velocities_radps", "torques_nm", "pivot_m"):
            object.__setattr__(self, name, _ro(getattr(self, name)))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    def trajectory(self) -> Trajectory:
        return Trajectory(self.time_s, self.stance, self.angles_rad, self.metadata)


def _schedule(reference: ReferenceGait, steps: int) -> list[tuple[float, float, Stance]]:
    """``steps`` single-support phases ``(t0, t1, stance)`` following the reference."""
    t, st = reference.time_s, reference.stance
    starts = np.flatnonzero(np.r_[True, st[1:] != st[:-1]])
    bounds = [(float(t[a]), str(st[a])) for a in starts]
    if reference.period_s is None:
        ends = [b[0] for b in bounds[1:]] + [float(t[-1])]
        phases = [(b[0], e, b[1]) for b, e in zip(bounds, ends)]
        if steps > len(phases):
            raise GaitlabError(f"the reference has {len(phases)} stance phases, {steps} steps were asked")
        return phases[:steps]  # type: ignore[return-value]
    period = reference.period_s
    out = []
    k = 0
    while len(out) < steps:
        base = (k // len(bounds)) * period
        t0, s = bounds[k % len(bounds)]
        t1 = bounds[(k + 1) % len(bounds)][0] + (period if (k + 1) % len(bounds) == 0 else 0.0)
        out.append((base + t0, base + t1, s))
        k += 1
    return out  # type: ignore[return-value]


def synthesize(
    body: Body,
    reference: ReferenceGait,
    condition: Condition = NORMAL,
    *,
    steps: int = 2,
    tracking: Tracking | None = None,
    step_s: float = 1e-3,
    rate_hz: float = 100.0,
    switching: str = "schedule",
    engine: str = "auto",
    metadata: Mapping[str, Any] | None = None,
) -> Synthesis:
    """Walk ``steps`` single-support phases under ``condition``, driven by ``reference``'s torques.

    Args:
        body: the unedited body the reference's torques belong to; ``condition.apply`` edits it.
        reference: normal angles, velocities and torques.
        condition: a :mod:`gaitlab.loads` condition (default normal walking).
        steps: number of single-support phases (a stride is two).
        tracking: PD gains towards the reference angles (default :data:`DEFAULT_TRACKING`;
            :meth:`Tracking.zero` for open-loop replay).
        step_s: RK4 step [s]; rate_hz: output rate [Hz].
        switching: ``schedule`` (default): heel strikes at the reference's times; ``event``:
            at the first step, after 60 % of the reference phase, where the swing heel, ahead
            of the stance toe, comes down to the floor (within 130 % of the phase, else at the
            schedule, counted in ``metadata['schedule_fallbacks']``); the reference's next
            phase then starts at that heel strike.
        engine: ``python`` steps RK4 in Python around ``pinocchio.aba``; ``compiled`` uses
            :mod:`gaitlab.fastloop` (C++ on Pinocchio's headers, built once at first use, about
            30 s; equal to the Python loop to 1e-9), falling back to Python when it cannot be
            built; ``auto`` (default): ``compiled`` when it is already built, else ``python``
            (never a build wait). ``metadata['engine']`` says which ran.

    Raises:
        SimulationDiverged: the trunk passes ±60° or the hips drop below half the leg length.
    """
    tracking = DEFAULT_TRACKING if tracking is None else tracking
    model = GaitModel.shared(condition.apply(body))
    scale = condition.stance_scale()
    phases = _schedule(reference, steps)
    stance: Stance = phases[0][2]
    q, v = reference.state_at(phases[0][0], stance)
    pivot = np.zeros(2)
    hip_floor = HIP_HEIGHT_FRACTION * model.body.leg_length_m
    pieces = []  # per phase: (stance, times, q, v, tau, pivot)
    t_sim = phases[0][0]
    if engine not in ("python", "compiled", "auto"):
        raise GaitlabError(f"engine must be 'python', 'compiled' or 'auto', got {engine!r}")
    if engine == "auto":
        from gaitlab import fastloop

        engine = "compiled" if fastloop.built() else "python"
    if switching not in ("schedule", "event"):
        raise GaitlabError(f"switching must be 'schedule' or 'event', got {switching!r}")
    floor_z = _sole_height(model, stance, q, pivot)
    fallbacks = 0
    # a periodic reference repeats its phases: prepare each distinct one once
    reuse = reference.period_s is not None and condition.time_invariant
    prepared: dict[tuple, tuple[np.ndarray, ...]] = {}
    ran: set[str] = set()  # the stepping loops that ran (compiled falls back when it can't)
    for k_phase, (r0, r1, scheduled) in enumerate(phases):
        if scheduled != stance:
            stance, q, v, pivot = switch_stance(model, stance, q, v, pivot)
        sm = model[stance]
        # a phase scaled by c plays the reference c times slower (shortened stance: c < 1)
        c = scale[stance]
        duration = (r1 - r0) * c
        event = switching == "event" and k_phase < len(phases) - 1
        planned = duration
        if event:
            duration *= 1.3  # room for a late heel strike
        n = max(1, int(np.ceil(duration / step_s - 1e-9)))
        h = duration / n  # land exactly on the switch
        stage = h * np.arange(2 * n + 1) / 2  # every RK4 stage time, from the phase start
        times = t_sim + stage
        key = (stance, _phase_of(r0, reference.period_s), n, c) if reuse else None
        inputs = prepared.get(key) if key else None
        if inputs is None:
            inputs = _phase_inputs(body, reference, condition, tracking, sm, times, r0 + stage / c, c)
            if key:
                prepared[key] = inputs
        tau_ff, q_ref, v_ref, kp, kd = inputs
        args = (sm, q, v, times, tau_ff, q_ref, v_ref, kp, kd, pivot, hip_floor)
        out = _compiled_phase(*args) if engine == "compiled" else None
        ran.add("python" if out is None else "compiled")
        qs, vs, taus = _integrate_phase(*args) if out is None else out
        if event:
            stop = _heel_strike(model, stance, qs, pivot, floor_z, int(np.ceil(0.6 * planned / h)))
            if stop is None:
                stop = int(round(planned / h))
                fallbacks += 1
            qs, vs, taus = qs[: stop + 1], vs[: stop + 1], taus[: stop + 1]
            duration = stop * h
        q, v = qs[-1].copy(), vs[-1].copy()
        pieces.append((stance, times[::2][: len(qs)], qs, vs, taus, pivot.copy()))
        t_sim += duration
    out = _resample(pieces, rate_hz)
    meta = {
        "synthetic": True,
        "reference": dict(reference.metadata),
        "tracking": {
            "kp_nm_per_rad": tracking.kp_nm_per_rad,
            "kd_nms_per_rad": tracking.kd_nms_per_rad,
            "frequency_hz": tracking.frequency_hz,
            "damping_ratio": tracking.damping_ratio,
            "floor_nm_per_rad": tracking.floor_nm_per_rad,
        },
        "steps": steps,
        "switching": switching,
        "engine": "+".join(sorted(ran)),
        "schedule_fallbacks": fallbacks,
        "spec": condition.to_metadata(),
        "step_s": h,
        **dict(metadata or {}),
    }
    meta["step_s"] = step_s
    return Synthesis(*out, metadata=meta)


def _phase_of(t: float, period: float) -> float:
    """``t`` modulo ``period``, rounded to 1 ns, a hair below a whole period counting as 0."""
    ph = round(float(np.mod(t, period)), 9)
    return 0.0 if ph >= round(period, 9) else ph


def _phase_inputs(
    body: Body,
    reference: ReferenceGait,
    condition: Condition,
    tracking: Tracking,
    sm: Any,
    times: np.ndarray,
    ref_times: np.ndarray,
    c: float,
) -> tuple[np.ndarray, ...]:
    """``(tau_ff, q_ref, v_ref, kp, kd)`` of a phase at stage ``times`` (public coordinates of
    ``sm``'s stance): the reference at ``ref_times``, played ``c`` times slower."""
    stance = sm.stance
    st = np.full(times.size, stance)
    tau_ff = condition.edit_torque(times, st, reference.torques_at(ref_times, stance))
    q_ref, v_ref = reference.states_at(ref_times, stance)
    q_ref, v_ref = condition.edit_reference(body, times, q_ref, v_ref / c)
    q_ref, v_ref = from_trunk_pitch(q_ref, st), from_trunk_pitch(v_ref, st)
    kp, kd = tracking.gains(sm, q_ref[0])
    return tau_ff, q_ref, v_ref, kp, kd


def _compiled_phase(*args: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`_integrate_phase` in :mod:`gaitlab.fastloop`'s C++ loop; None when it cannot run."""
    from gaitlab import fastloop

    return fastloop.integrate_phase(*args)


def _sole_height(model: GaitModel, stance: Stance, q: np.ndarray, pivot: np.ndarray) -> float:
    """World height of the stance foot's lowest sole point (heel or toe) [m]: the floor."""
    points = foot_points(model, stance, q)
    s = stance[0]
    return float(pivot[1] + min(points[f"heel_{s}"][1], points[f"toe_{s}"][1]))


def _heel_strike(
    model: GaitModel, stance: Stance, qs: np.ndarray, pivot: np.ndarray, floor_z: float, first: int
) -> int | None:
    """First step index ≥ ``first`` where the swing heel, ahead of the stance foot, comes down
    to ``floor_z`` (a toe scuffing the floor in mid-swing is not a heel strike)."""
    w = "l" if stance == "right" else "r"
    previous = None
    for k in range(first, len(qs)):
        points = foot_points(model, stance, qs[k])
        z = pivot[1] + points[f"heel_{w}"][1]
        ahead = points[f"heel_{w}"][0] > points[f"toe_{stance[0]}"][0]
        if ahead and z <= floor_z and (previous is None or z < previous):
            return k
        previous = z
    return None


def _integrate_phase(
    sm: Any,
    q: np.ndarray,
    v: np.ndarray,
    times: np.ndarray,
    tau_ff: np.ndarray,
    q_ref: np.ndarray,
    v_ref: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    pivot: np.ndarray,
    hip_floor: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Classic RK4 over one stance phase; ``times`` holds every stage time (2n + 1 of them)."""
    n = (times.size - 1) // 2
    h = times[2] - times[0]
    model, data, idx = sm.model, sm.data, sm.index
    hip_id = model.getJointId(f"hip_{sm.stance[0]}")
    # work in the model's own coordinate order: no reordering inside the loop
    perm = np.empty(N_JOINTS, dtype=np.intp)
    perm[idx] = np.arange(N_JOINTS)  # model index -> public index
    ff, qr, vr = tau_ff[:, perm], q_ref[:, perm], v_ref[:, perm]
    kpm, kdm = kp[np.ix_(perm, perm)], kd[np.ix_(perm, perm)]
    q, v = q[perm], v[perm]
    aba = pin.aba

    def acc(j: int, qq: np.ndarray, vv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau = ff[j] + kpm @ (qr[j] - qq) + kdm @ (vr[j] - vv)
        return aba(model, data, qq, vv, tau), tau

    qs, vs, taus = np.empty((n + 1, N_JOINTS)), np.empty((n + 1, N_JOINTS)), np.empty((n + 1, N_JOINTS))
    for k in range(n):
        j = 2 * k
        a1, taus[k] = acc(j, q, v)
        qs[k], vs[k] = q, v
        if k % 10 == 0:
            if not (np.isfinite(q).all() and np.isfinite(v).all()):
                raise SimulationDiverged(times[j], "state is no longer finite")
            _check(sm, hip_id, q[idx], pivot, hip_floor, times[j])
        q2, v2 = q + h / 2 * v, v + h / 2 * a1
        a2, _ = acc(j + 1, q2, v2)
        q3, v3 = q + h / 2 * v2, v + h / 2 * a2
        a3, _ = acc(j + 1, q3, v3)
        q4, v4 = q + h * v3, v + h * a3
        a4, _ = acc(j + 2, q4, v4)
        q = q + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    if not (np.isfinite(q).all() and np.isfinite(v).all()):
        raise SimulationDiverged(times[-1], "state is no longer finite")
    _, taus[n] = acc(2 * n, q, v)
    qs[n], vs[n] = q, v
    return qs[:, idx], vs[:, idx], taus[:, idx]


def _check(sm: Any, hip_id: int, q: np.ndarray, pivot: np.ndarray, hip_floor: float, t: float) -> None:
    """Raise :class:`SimulationDiverged` when the walker has fallen."""
    trunk = to_trunk_pitch(q[None], np.array([sm.stance]))[0, 0]
    if abs(trunk) > TRUNK_LIMIT_RAD:
        raise SimulationDiverged(t, f"trunk pitch {np.degrees(trunk):.0f} deg is past ±60 deg")
    pin.forwardKinematics(sm.model, sm.data, sm.to_model(q))
    hip_z = sm.data.oMi[hip_id].translation[2]  # above the stance pivot (the world floor may drift)
    if hip_z < hip_floor:
        raise SimulationDiverged(
            t, f"hips {hip_z:.2f} m above the stance pivot, below half the leg length ({2 * hip_floor:.2f} m)"
        )


def _resample(pieces: list, rate_hz: float) -> tuple[np.ndarray, ...]:
    """Uniform output at ``rate_hz``: cubic Hermite on (q, v) within each phase, v and torques linear.

    One pass over all phases' samples end to end: a grid instant on a switch belongs to the
    phase that starts there (the samples either side of an instant are always one phase's).
    """
    t = np.concatenate([p[1] for p in pieces])
    q, v, tau = (np.concatenate([p[k] for p in pieces]) for k in (2, 3, 4))
    first = np.cumsum([0] + [len(p[1]) for p in pieces])  # each phase's first sample
    grid = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1) / rate_hz
    phase = np.searchsorted([p[1][0] for p in pieces], grid, side="right") - 1
    # the sample at or before each instant, within its phase (its last interval at the end)
    i = np.searchsorted(t, grid, side="right") - 1
    i = np.clip(i, first[phase], first[phase + 1] - 2)
    dt = (t[i + 1] - t[i])[:, None]
    u = (grid - t[i])[:, None] / dt
    u2, u3 = u * u, u * u * u
    angles = (
        (2 * u3 - 3 * u2 + 1) * q[i]
        + (u3 - 2 * u2 + u) * dt * v[i]
        + (3 * u2 - 2 * u3) * q[i + 1]
        + (u3 - u2) * dt * v[i + 1]
    )
    stance = np.array([p[0] for p in pieces])[phase]
    pivot = np.array([p[5] for p in pieces])[phase]
    return grid, stance, angles, (1 - u) * v[i] + u * v[i + 1], (1 - u) * tau[i] + u * tau[i + 1], pivot
