"""The numbers of a glTF file's JSON, read leniently: a value that is not a finite number (or not enough of them)
gives way to the default, as glTF's defaults stand for an absent property. No GL."""

from __future__ import annotations

import math

import numpy as np


def numbers(value, n: int, default) -> np.ndarray:
    """``n`` finite numbers of the file's JSON, or ``default`` where it gives none that fit."""
    try:
        a = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        return np.asarray(default, dtype=np.float64)
    return a[:n] if len(a) >= n and np.isfinite(a[:n]).all() else np.asarray(default, dtype=np.float64)


def number(value, default: float) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value) else default
