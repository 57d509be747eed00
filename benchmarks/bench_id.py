"""Inverse-dynamics throughput of gaitlab against a raw ``pinocchio.rnea`` loop.

Builds the default body (75 kg, 1.75 m, Winter), makes ``--frames`` frames of walking (the
built-in normal gait, repeated; seeded synthetic strides if it is unavailable) and times, best
of ``--repeats`` each:

  (a) baseline: a Python loop of ``pinocchio.rnea`` over preallocated model-order arrays
  (b) ``gaitlab.rnea_frames(..., method="loop")``
  (c) ``gaitlab.rnea_frames(..., method="batch")`` with all CPUs and with one thread
  (d) ``gaitlab.inverse_dynamics`` on the whole trajectory (both stances, no smoothing)

Targets: (d) takes at most 1.1x the baseline's time; (c) with all CPUs beats the baseline.

    python benchmarks/bench_id.py --frames 100000
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import pinocchio as pin
from _timing import best_of  # the scripts folder is on the path

import gaitlab
from gaitlab.dynamics.differentiate import derivatives
from gaitlab.joints import JOINTS
from gaitlab.trajectory import from_trunk_pitch, to_trunk_pitch


def walking(frames: int, rate_hz: float = 100.0) -> gaitlab.Trajectory:
    """``frames`` frames of walking at ``rate_hz``: the normal gait, else seeded synthetic strides."""
    try:
        strides = int(np.ceil(frames / (1.2 * rate_hz))) + 1  # strides last about a second
        tr = gaitlab.normal_gait(strides=strides, rate_hz=rate_hz)
        while tr.n_frames < frames:
            strides *= 2
            tr = gaitlab.normal_gait(strides=strides, rate_hz=rate_hz)
        source = "built-in normal gait"
        time_s, stance, angles = tr.time_s[:frames], tr.stance[:frames], tr.angles_rad[:frames]
    except gaitlab.GaitlabError as exc:
        source = f"seeded synthetic strides (normal_gait unavailable: {exc})"
        rng = np.random.default_rng(12345)
        time_s = np.arange(frames) / rate_hz
        phase = 2 * np.pi * time_s / 1.1  # 1.1 s strides
        amplitude = np.array([0.05, 0.45, 0.6, 0.25, 0.45, 0.6, 0.25, 0.3, 0.3, 0.3, 0.3])  # [rad]
        offset = rng.uniform(0, 2 * np.pi, (3, len(JOINTS)))
        trunk_coords = sum(amplitude / k * np.sin(k * phase[:, None] + offset[k - 1]) for k in (1, 2, 3))
        stance = np.where(np.mod(time_s / 1.1, 1.0) < 0.5, "right", "left")
        angles = from_trunk_pitch(trunk_coords, stance)
    print(f"states: {frames} frames at {rate_hz:g} Hz from {source}")
    return gaitlab.Trajectory(time_s, stance, angles, {"source": "bench_id"})


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000, help="frames per run (default 100000)")
    parser.add_argument("--repeats", type=int, default=3, help="best of this many runs (default 3)")
    args = parser.parse_args()

    gm = gaitlab.GaitModel.default()
    sm = gm["right"]
    tr = walking(args.frames)
    x, dx, ddx = derivatives(tr.time_s, to_trunk_pitch(tr.angles_rad, tr.stance), gaitlab.Smoothing("none"))
    q, v, a = (from_trunk_pitch(y, tr.stance) for y in (x, dx, ddx))
    qm, vm, am = (np.ascontiguousarray(sm.to_model(y)) for y in (q, v, a))
    tau = np.empty_like(qm)
    model, data, rnea = sm.model, sm.data, pin.rnea
    cpus = os.cpu_count() or 1

    def raw_loop() -> None:
        for k in range(qm.shape[0]):
            tau[k] = rnea(model, data, qm[k], vm[k], am[k])

    cases = {
        "(a) raw pinocchio.rnea loop": raw_loop,
        "(b) rnea_frames loop": lambda: gaitlab.rnea_frames(sm, q, v, a, method="loop"),
        f"(c) rnea_frames batch, {cpus} threads": lambda: gaitlab.rnea_frames(
            sm, q, v, a, method="batch", threads=cpus
        ),
        "(c) rnea_frames batch, 1 thread": lambda: gaitlab.rnea_frames(
            sm, q, v, a, method="batch", threads=1
        ),
        "(d) inverse_dynamics (batch)": lambda: gaitlab.inverse_dynamics(
            gm, tr, gaitlab.Smoothing(method="none")
        ),
    }
    # sanity: every path computes the same torques before anything is timed
    raw_loop()
    reference = sm.to_public(tau)
    for name in list(cases)[1:4]:
        np.testing.assert_allclose(cases[name](), reference, rtol=0, atol=1e-9, err_msg=name)
    result = gaitlab.inverse_dynamics(gm, tr, gaitlab.Smoothing(method="none"))
    np.testing.assert_allclose(result.angles_rad, q, rtol=0, atol=1e-12)

    print(f"{'path':40s} {'best [s]':>9s} {'frames/s':>12s} {'time / (a)':>10s}")
    times = {}
    for name, fn in cases.items():
        times[name] = t = best_of(args.repeats, fn)
        base = times["(a) raw pinocchio.rnea loop"]
        print(f"{name:40s} {t:9.4f} {args.frames / t:12,.0f} {t / base:10.3f}")

    base = times["(a) raw pinocchio.rnea loop"]
    id_ratio = times["(d) inverse_dynamics (batch)"] / base
    batch_ratio = times[f"(c) rnea_frames batch, {cpus} threads"] / base
    ok_id, ok_batch = id_ratio <= 1.1, batch_ratio < 1.0
    print(
        f"{'PASS' if ok_id else 'FAIL'}: inverse_dynamics takes {id_ratio:.3f}x the raw loop's time (target <= 1.1x)"
    )
    print(
        f"{'PASS' if ok_batch else 'FAIL'}: batch path takes {batch_ratio:.3f}x the raw loop's time (target < 1x)"
    )
    return 0 if ok_id and ok_batch else 1


if __name__ == "__main__":
    raise SystemExit(main())
