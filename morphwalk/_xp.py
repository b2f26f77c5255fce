"""Elementwise maths that works on Python floats (fast, no allocation) and numpy arrays alike.

The equation functions of morphwalk are written once and serve both the single-robot loop, which
runs on plain floats, and batch code, which passes arrays. Each helper dispatches on the type.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

Real = Any  # float or numpy array; kept loose on purpose (elementwise functions)


def is_array(*values: Any) -> bool:
    """True if any value is a numpy array."""
    return any(isinstance(v, np.ndarray) for v in values)


def sqrt(x: Real) -> Real:
    return np.sqrt(x) if isinstance(x, np.ndarray) else math.sqrt(x)


def exp(x: Real) -> Real:
    return np.exp(x) if isinstance(x, np.ndarray) else math.exp(x)


def sin(x: Real) -> Real:
    return np.sin(x) if isinstance(x, np.ndarray) else math.sin(x)


def cos(x: Real) -> Real:
    return np.cos(x) if isinstance(x, np.ndarray) else math.cos(x)


def tan(x: Real) -> Real:
    return np.tan(x) if isinstance(x, np.ndarray) else math.tan(x)


def atan2(y: Real, x: Real) -> Real:
    """``atan2(y, x)`` [rad]: numpy's for arrays, ``math.atan2`` for floats."""
    if isinstance(y, np.ndarray) or isinstance(x, np.ndarray):
        return np.arctan2(y, x)
    return math.atan2(y, x)


def maximum(a: Real, b: Real) -> Real:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.maximum(a, b)
    return a if a > b else b


def minimum(a: Real, b: Real) -> Real:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.minimum(a, b)
    return a if a < b else b


def where(cond: Real, a: Real, b: Real) -> Real:
    if isinstance(cond, np.ndarray) or isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.where(cond, a, b)
    return a if cond else b


def any_true(cond: Real) -> bool:
    return bool(np.any(cond)) if isinstance(cond, np.ndarray) else bool(cond)
