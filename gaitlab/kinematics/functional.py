"""Functional joint centres and cluster axes for trials without anatomical landmarks.

Where a protocol has only rigid marker clusters (``Eb015pr.c3d``: pelvis, thigh, shank and foot
clusters), the joint centres come from the motion itself (clusters → **functional** → joint
centres → sagittal angles):

- **SCoRE** (symmetrical centre of rotation estimation; Ehrig, Taylor, Duda & Heller 2006,
  J Biomech 39:2798–2809): the joint centre is the point fixed in both adjacent cluster frames.
  With each cluster's pose ``R(t), d(t)`` (least-squares rigid fits,
  :func:`~gaitlab.kinematics.calibration.rigid_fit`, onto the cluster's mean shape), the local
  points ``a`` (proximal) and ``b`` (distal) minimise Σ_t |R_p a + d_p − R_d b − d_d|², a
  linear least-squares problem in six unknowns solved once over the trial. The world centre
  of each frame is the mean of the two carried points.
- A hinge-like joint (the knee in walking; the hip too, whose ab/adduction and rotation ranges
  are small) leaves the position **along** its axis undetermined: every point on the axis is
  fixed in both frames. The solution is a truncated singular value decomposition: components
  whose rotation content (normalised singular value, about the RMS rotation that reveals them)
  is below ``min_rotation_rad`` stay at the clusters' centroids, the others are the plain
  least-squares values, unbiased. Along a mediolateral axis this placement vanishes in the
  sagittal projection; an axis turned by α from the mediolateral direction moves the
  projected centre by about δ·sin α for a misplacement δ along the axis.
- **Cluster axes**: a direction fixed in a cluster (its median orientation of a world
  direction over the trial) and its pitch, for a pelvis or foot without landmarks.

>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> angle = np.linspace(0, 1.2, 60)
>>> rot = np.stack([[[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]] for a in angle])
>>> centre = np.array([0.2, 0.1, 0.9])
>>> upper = centre + rng.normal(scale=0.05, size=(4, 3)) + [0, 0, 0.2]   # still proximal cluster
>>> lower_ref = rng.normal(scale=0.05, size=(4, 3)) + [0, 0, -0.2]       # swinging, about centre
>>> lower = centre + np.einsum("tij,kj->tki", rot, lower_ref)
>>> fit = score_centre(cluster_motion(np.broadcast_to(upper, (60, 4, 3))), cluster_motion(lower))
>>> bool(np.allclose(fit.position_m[:, [0, 2]], centre[[0, 2]], atol=1e-9))
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitlab.arrays import frozen_copy
from gaitlab.errors import FunctionalError, ShapeError
from gaitlab.kinematics.calibration import rigid_fit
from gaitlab.kinematics.pitches import pitch_forward

__all__ = [
    "ClusterMotion",
    "FunctionalCentre",
    "FunctionalError",
    "cluster_direction",
    "cluster_motion",
    "cluster_pitch",
    "score_centre",
]

#: Default SCoRE truncation: solution components revealed by less than this RMS rotation stay
#: at the clusters' centroids (docs/kinematics.md, "Functional joint centres") [rad].
MIN_ROTATION_RAD = 0.02
_MIN_FRAMES = 10


@dataclass(frozen=True)
class ClusterMotion:
    """The poses of one rigid cluster over a trial.

    Attributes:
        reference_m: (k, 3) the cluster's mean shape, centred on its centroid [m].
        rotation: (T, 3, 3) rotation taking the reference onto each frame (NaN where fewer than
            three markers are seen).
        translation_m: (T, 3) the cluster's centroid in each frame [m].
    """

    reference_m: np.ndarray
    rotation: np.ndarray
    translation_m: np.ndarray

    def __post_init__(self) -> None:
        for name in ("reference_m", "rotation", "translation_m"):
            object.__setattr__(self, name, frozen_copy(getattr(self, name), float))

    @property
    def seen(self) -> np.ndarray:
        """(T,) frames with a pose."""
        return np.isfinite(self.rotation).all(axis=(1, 2))

    def to_world(self, local_m: np.ndarray) -> np.ndarray:
        """(T, 3) world path of a point fixed in the cluster at ``local_m`` (3,) [m]."""
        return np.einsum("tij,j->ti", self.rotation, np.asarray(local_m, dtype=float)) + self.translation_m

    def direction(self, local: np.ndarray) -> np.ndarray:
        """(T, 3) world direction of a unit vector fixed in the cluster."""
        return np.einsum("tij,j->ti", self.rotation, np.asarray(local, dtype=float))


def cluster_motion(markers: np.ndarray) -> ClusterMotion:
    """Fit a cluster's poses onto its mean shape.

    The mean shape is found by generalised Procrustes: fit every frame onto the first complete
    one, average the fitted local positions, and repeat once on that average.

    Args:
        markers: (T, k, 3) cluster markers, k >= 3, NaN where unseen [m].

    Raises:
        ShapeError: not (T, k, 3) with k >= 3.
        FunctionalError: no frame sees every marker of the cluster.
    """
    markers = np.asarray(markers, dtype=float)
    if markers.ndim != 3 or markers.shape[1] < 3 or markers.shape[2] != 3:
        raise ShapeError("cluster markers", "(T, k, 3) with k >= 3", markers.shape)
    complete = np.flatnonzero(np.isfinite(markers).all(axis=(1, 2)))
    if not complete.size:
        raise FunctionalError(f"no frame sees all {markers.shape[1]} markers of the cluster")
    ref = markers[complete[0]] - markers[complete[0]].mean(axis=0)
    for _ in range(2):
        rot, shift = rigid_fit(ref, markers)
        local = np.einsum("tji,tkj->tki", rot[complete], markers[complete] - shift[complete, None])
        ref = local.mean(axis=0)
        ref = ref - ref.mean(axis=0)
    rot, shift = rigid_fit(ref, markers)
    return ClusterMotion(ref, rot, shift)


@dataclass(frozen=True)
class FunctionalCentre:
    """A SCoRE joint centre.

    Attributes:
        position_m: (T, 3) world centre, mean of the two carried points [m].
        proximal_local_m, distal_local_m: (3,) the centre in each cluster's frame [m].
        rms_m: RMS distance between the two carried points over the fitted frames [m].
        rotation_content_rad: (3,) the smallest three normalised singular values of the
            problem, smallest first: about the RMS rotation about each axis; a small first one
            means a hinge (its position along the axis is then set by the truncation).
        frames: number of frames fitted.
    """

    position_m: np.ndarray
    proximal_local_m: np.ndarray
    distal_local_m: np.ndarray
    rms_m: float
    rotation_content_rad: np.ndarray
    frames: int

    def __post_init__(self) -> None:
        for name in ("position_m", "proximal_local_m", "distal_local_m", "rotation_content_rad"):
            object.__setattr__(self, name, frozen_copy(getattr(self, name), float))


def score_centre(
    proximal: ClusterMotion,
    distal: ClusterMotion,
    min_rotation_rad: float = MIN_ROTATION_RAD,
    name: str = "joint",
) -> FunctionalCentre:
    """The point fixed in both clusters' frames (SCoRE, Ehrig et al. 2006).

    Args:
        proximal, distal: the poses of the two adjacent clusters.
        min_rotation_rad: components of the solution whose normalised singular value is
            below this stay at the clusters' centroids (truncated SVD) [rad].
        name: the joint, for messages.

    Raises:
        FunctionalError: fewer than 10 frames see both clusters.
    """
    both = proximal.seen & distal.seen
    n = int(both.sum())
    if n < _MIN_FRAMES:
        raise FunctionalError(
            f"{name} functional centre: expected at least {_MIN_FRAMES} frames in which both clusters "
            f"are seen, got {n}"
        )
    a = np.concatenate([proximal.rotation[both], -distal.rotation[both]], axis=2).reshape(-1, 6)
    b = (distal.translation_m[both] - proximal.translation_m[both]).reshape(-1)
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    keep = s / np.sqrt(n) >= min_rotation_rad
    x = vt[keep].T @ ((u[:, keep].T @ b) / s[keep])
    p_local, d_local = x[:3], x[3:]
    p_world, d_world = proximal.to_world(p_local), distal.to_world(d_local)
    gap = np.linalg.norm(p_world[both] - d_world[both], axis=1)
    position = np.where(
        (proximal.seen & distal.seen)[:, None],
        (p_world + d_world) / 2.0,
        np.where(proximal.seen[:, None], p_world, d_world),
    )
    return FunctionalCentre(
        position_m=position,
        proximal_local_m=p_local,
        distal_local_m=d_local,
        rms_m=float(np.sqrt(np.mean(gap**2))),
        rotation_content_rad=np.sort(s / np.sqrt(n))[:3],
        frames=n,
    )


def cluster_direction(motion: ClusterMotion, world: np.ndarray, name: str = "cluster") -> np.ndarray:
    """(3,) unit vector fixed in the cluster that is closest to ``world`` over the trial.

    The median over the seen frames of the world direction expressed in the cluster frame,
    normalised: for a foot, which is flat on the floor for much of the trial, the world
    forward and up directions give its long axis and its sole normal.

    Raises:
        FunctionalError: the cluster is never seen.
    """
    seen = motion.seen
    if not seen.any():
        raise FunctionalError(f"{name}: no frame with a cluster pose to take a direction from")
    local = np.einsum("tji,j->ti", motion.rotation[seen], np.asarray(world, dtype=float))
    d = np.median(local, axis=0)
    return d / np.linalg.norm(d)


def cluster_pitch(motion: ClusterMotion, name: str = "cluster") -> np.ndarray:
    """(T,) pitch of the cluster's forward axis [rad], front down positive; NaN where unseen.

    The forward axis is :func:`cluster_direction` of world x; its pitch is not zeroed.
    """
    forward = motion.direction(cluster_direction(motion, np.array([1.0, 0.0, 0.0]), name))
    return pitch_forward(np.zeros_like(forward), forward)
