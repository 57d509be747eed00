"""Distances between gait sequences and between their ARMA models (synthesis → **distances** → study).

* :mod:`~gaitlab.distances.arma`: ARMA (linear dynamical system) models identified by SVD.
* :mod:`~gaitlab.distances.dtw`: multivariate dynamic time warping with Sakoe–Chiba and
  Itakura constraints, normalised by path length, on a small compiled core.
* :mod:`~gaitlab.distances.subspace`: subspace angles between ARMA models (De Cock & De Moor)
  and the gap, Frobenius and Martin distances.
* :mod:`~gaitlab.distances.cdist`: pairwise distance matrices of sets, in parallel.

Sequences are (T, d) arrays, time first; a set is a list of them (:func:`as_sequence_set`).
"""

from gaitlab.distances.arma import ARMAError, LinearDynamicalSystem, NotFittedError
from gaitlab.distances.cdist import cdist_dtw, cdist_subspace, fit_bases
from gaitlab.distances.dtw import BANDS, DTWAlignment, DTWError, band_mask, dtw, dtw_path
from gaitlab.distances.sequences import SequenceError, as_sequence, as_sequence_set
from gaitlab.distances.subspace import (
    METRICS,
    SubspaceBasis,
    SubspaceError,
    as_basis,
    subspace_angles,
    subspace_distance,
)

__all__ = [
    "BANDS",
    "METRICS",
    "ARMAError",
    "DTWAlignment",
    "DTWError",
    "LinearDynamicalSystem",
    "NotFittedError",
    "SequenceError",
    "SubspaceBasis",
    "SubspaceError",
    "as_basis",
    "as_sequence",
    "as_sequence_set",
    "band_mask",
    "cdist_dtw",
    "cdist_subspace",
    "dtw",
    "dtw_path",
    "fit_bases",
    "subspace_angles",
    "subspace_distance",
]
