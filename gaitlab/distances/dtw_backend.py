"""The compiled DTW core and its NumPy fallback (dtw.py and cdist.py call this; nothing else does).

``dtw_core.c`` is compiled on first use with the system C compiler (``$CC``, else ``cc``) into
the user cache (``$GAITLAB_CACHE_DIR``, else ``$XDG_CACHE_HOME/gaitlab``, else
``~/.cache/gaitlab``), under a name that hashes the source, so an edit recompiles. It is
loaded with ctypes, which releases the GIL during calls; threads then run pairs in parallel.
Without a compiler (or with ``GAITLAB_DTW_BACKEND=numpy``) the same recursion runs in NumPy
along anti-diagonals, with the same tie-breaking, much more slowly.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

__all__ = ["backend_name", "c_library", "numpy_dtw"]

_SOURCE = Path(__file__).with_name("dtw_core.c")
_LOCK = threading.Lock()
_STATE: dict[str, object] = {}

_DOUBLE_P = np.ctypeslib.ndpointer(np.float64, flags="C_CONTIGUOUS")
_LONG_P = np.ctypeslib.ndpointer(np.int64, flags="C_CONTIGUOUS")
_BYTE_P = np.ctypeslib.ndpointer(np.uint8, flags="C_CONTIGUOUS")
_LONG = ctypes.c_int64


def _cache_dir() -> Path:
    if os.environ.get("GAITLAB_CACHE_DIR"):
        return Path(os.environ["GAITLAB_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "gaitlab"


def _compile() -> ctypes.CDLL | None:
    compiler = os.environ.get("CC", "cc")
    if shutil.which(compiler) is None or sys.platform == "win32":
        _STATE["reason"] = f"no C compiler ({compiler!r} not found)"
        return None
    source = _SOURCE.read_bytes()
    tag = hashlib.sha256(source + platform.machine().encode() + sys.platform.encode()).hexdigest()[:16]
    target = _cache_dir() / f"dtw_core_{tag}.so"
    try:
        if not target.exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
            os.close(fd)
            cmd = [compiler, "-O3", "-shared", "-fPIC", "-o", tmp, str(_SOURCE), "-lm"]
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            if done.returncode != 0:
                os.unlink(tmp)
                _STATE["reason"] = f"compiling {_SOURCE.name} failed: {done.stderr.strip()[:500]}"
                return None
            os.replace(tmp, target)  # atomic, so concurrent first uses do not see half a file
        lib = ctypes.CDLL(str(target))
    except (OSError, subprocess.SubprocessError) as exc:
        _STATE["reason"] = f"building or loading the DTW core failed: {exc}"
        return None
    lib.gl_dtw.restype = ctypes.c_int
    lib.gl_dtw.argtypes = [_DOUBLE_P, _LONG, _DOUBLE_P, _LONG, _LONG, _LONG_P, _LONG_P, ctypes.c_int, _DOUBLE_P,
                           ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]  # fmt: skip
    lib.gl_backtrack.restype = _LONG
    lib.gl_backtrack.argtypes = [_BYTE_P, _LONG, _LONG, _LONG_P, _LONG_P]
    lib.gl_dtw_pairs.restype = None
    lib.gl_dtw_pairs.argtypes = [_DOUBLE_P, _LONG_P, _LONG_P, _LONG, _LONG_P, _LONG_P, _LONG_P, _LONG, _LONG_P,
                                 _LONG_P, ctypes.c_int, _DOUBLE_P, ctypes.c_void_p]  # fmt: skip
    _STATE["reason"] = f"compiled core {target.name}"
    return lib


def c_library() -> ctypes.CDLL | None:
    """The loaded core, compiling it on first call; None when the NumPy fallback is in use."""
    with _LOCK:
        if "lib" not in _STATE:
            forced = os.environ.get("GAITLAB_DTW_BACKEND", "").lower()
            if forced == "numpy":
                _STATE["reason"] = "GAITLAB_DTW_BACKEND=numpy"
                _STATE["lib"] = None
            else:
                _STATE["lib"] = _compile()
        return _STATE["lib"]  # type: ignore[return-value]


def backend_name() -> str:
    """``"c"`` or ``"numpy"``, with why, e.g. ``"numpy (no C compiler ('cc' not found))"``."""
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
