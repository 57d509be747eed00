"""The compiled DTW core and its NumPy fallback (dtw.py and cdist.py call this; nothing else does).

``dtw_core.c`` is built by ``pip install`` as the extension ``gaitlab.distances._dtw_core``, or
compiled once at run time into the cache when the install could not (see
:mod:`gaitlab.compiled`), and called with ctypes, which releases the GIL during calls; threads
then run pairs in parallel. Without a compiled core the same recursion runs in NumPy along
anti-diagonals, with the same tie-breaking, much more slowly: a
:class:`~gaitlab.compiled.CompiledCodeWarning` says so, unless ``GAITLAB_DTW_BACKEND=numpy``
asked for it.
"""

from __future__ import annotations

import ctypes
import os
import threading

import numpy as np

from gaitlab import compiled

__all__ = ["backend_name", "c_library", "numpy_dtw"]

_LOCK = threading.Lock()
_STATE: dict[str, object] = {}

_DOUBLE_P = np.ctypeslib.ndpointer(np.float64, flags="C_CONTIGUOUS")
_LONG_P = np.ctypeslib.ndpointer(np.int64, flags="C_CONTIGUOUS")
_BYTE_P = np.ctypeslib.ndpointer(np.uint8, flags="C_CONTIGUOUS")
_LONG = ctypes.c_int64


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    lib.gl_dtw.restype = ctypes.c_int
    lib.gl_dtw.argtypes = [_DOUBLE_P, _LONG, _DOUBLE_P, _LONG, _LONG, _LONG_P, _LONG_P, ctypes.c_int, _DOUBLE_P,
                           ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]  # fmt: skip
    lib.gl_backtrack.restype = _LONG
    lib.gl_backtrack.argtypes = [_BYTE_P, _LONG, _LONG, _LONG_P, _LONG_P]
    lib.gl_dtw_pairs.restype = None
    lib.gl_dtw_pairs.argtypes = [_DOUBLE_P, _LONG_P, _LONG_P, _LONG, _LONG_P, _LONG_P, _LONG_P, _LONG, _LONG_P,
                                 _LONG_P, ctypes.c_int, _DOUBLE_P, ctypes.c_void_p]  # fmt: skip
    return lib


def c_library() -> ctypes.CDLL | None:
    """The loaded core (building it into the cache if the install did not); None when the
    NumPy fallback is in use, which warns once with why."""
    with _LOCK:
        if "lib" not in _STATE:
            if os.environ.get("GAITLAB_DTW_BACKEND", "").lower() == "numpy":
                _STATE["lib"], _STATE["reason"] = None, "GAITLAB_DTW_BACKEND=numpy"
            else:
                try:
                    lib, _STATE["reason"] = compiled.load(compiled.DTW_CORE)
                    _STATE["lib"] = _declare(lib)
                except compiled.CoreUnavailable as exc:
                    _STATE["lib"], _STATE["reason"] = None, str(exc)
                    compiled.warn(
                        f"gaitlab: the compiled DTW core is unavailable ({exc}); DTW runs in NumPy, "
                        "about 70x slower (set GAITLAB_DTW_BACKEND=numpy to choose it without this warning)"
                    )
        return _STATE["lib"]  # type: ignore[return-value]


def backend_name() -> str:
    """``"c"`` or ``"numpy"``, with why, e.g. ``"numpy (GAITLAB_DTW_BACKEND=numpy)"``."""
    lib = c_library()
    return "c" if lib is not None else f"numpy ({_STATE['reason']})"


def numpy_dtw(
    x: np.ndarray, y: np.ndarray, lo: np.ndarray, hi: np.ndarray, euclidean: bool, want_steps: bool
) -> tuple[float, int, np.ndarray | None]:
    """Total cost, path length and (optionally) the (n, m) step codes, as the C core computes them.

    The recursion runs along anti-diagonals i + j = k, each vectorised; step codes are 0 for
    (i-1, j-1), 1 for (i-1, j), 2 for (i, j-1) and 3 at the start.
    """
    n, m = len(x), len(y)
    cost = np.einsum("ijk,ijk->ij", x[:, None, :] - y[None, :, :], x[:, None, :] - y[None, :, :])
    if euclidean:
        cost = np.sqrt(cost)
    jj = np.arange(m)[None, :]
    inside = (jj >= lo[:, None]) & (jj <= hi[:, None])
    acc = np.full((n + 1, m + 1), np.inf)  # acc[i + 1, j + 1] is cell (i, j); row and column 0 are the border
    length = np.zeros((n + 1, m + 1))
    steps = np.full((n, m), 3, dtype=np.uint8)
    for k in range(n + m - 1):
        i = np.arange(max(0, k - m + 1), min(n - 1, k) + 1)
        j = k - i
        diag, up, left = acc[i, j], acc[i, j + 1], acc[i + 1, j]
        pick = np.where((diag <= up) & (diag <= left), 0, np.where(up <= left, 1, 2))
        best = np.choose(pick, [diag, up, left])
        best_len = np.choose(pick, [length[i, j], length[i, j + 1], length[i + 1, j]])
        if k == 0:
            best, best_len, pick = np.zeros(1), np.zeros(1), np.full(1, 3)
        ok = inside[i, j] & np.isfinite(best)
        acc[i + 1, j + 1] = np.where(ok, best + cost[i, j], np.inf)
        length[i + 1, j + 1] = np.where(ok, best_len + 1, 0)
        steps[i, j] = pick
    return float(acc[n, m]), int(length[n, m]), steps if want_steps else None
