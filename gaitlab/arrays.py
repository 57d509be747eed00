"""Read-only array copies for frozen value types (used by every layer; imports nothing of gaitlab)."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np


def frozen_copy(a: Any, dtype: Any = None, order: Literal["K", "C"] = "K") -> np.ndarray:
    """A copy of ``a`` that cannot be written: what a frozen dataclass stores, so that neither
    the caller's later edits nor its own users can change it."""
    out = np.array(a, dtype=dtype, copy=True, order=order)
    out.setflags(write=False)
    return out
