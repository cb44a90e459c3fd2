"""Central finite differences for the Jacobian tests (imported by the test modules beside it)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def numeric_jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """d f / d x by central differences, one column per input."""
    return np.stack([(f(x + d) - f(x - d)) / (2 * eps) for d in np.eye(x.size) * eps], axis=1)
