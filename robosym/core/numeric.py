"""Numeric conventions shared by the whole package: one zero tolerance, one skew matrix.

Pure module (NumPy only).

``ZERO_TOL = 1e-12`` is the one relative tolerance of the package: a sum with
|a + b| <= 1e-12·max(|a|, |b|) is exactly zero (:func:`robosym.core.poly.cancels`), coefficients
within 1e-12 of ±1 are exactly ±1 (:func:`robosym.core.poly.snap_unit`), and rotation entries
within 1e-12 of 0 or ±1 are snapped (:func:`robosym.core.mechanism.snap`).

``skew(a)`` is [a]×, the matrix of u ↦ a × u.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

ZERO_TOL = 1e-12

# A vector of floats: a sequence or a NumPy array.
FloatVector = Sequence[float] | np.ndarray


def skew(a: FloatVector) -> np.ndarray:
    """[a]× = [[0, −a₃, a₂], [a₃, 0, −a₁], [−a₂, a₁, 0]], so that [a]× u = a × u."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
