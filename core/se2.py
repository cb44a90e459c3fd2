"""Vectorised SE(2) algebra for pose-graph edges: the g2o error and its analytic Jacobians.

Poses are rows `(x, y, yaw)`. For an edge from node i to node j with measurement Z,
the error is the g2o one, e = t2v(Z^-1 (X_i^-1 X_j)), with the angle wrapped:

    e_t     = Rz^T (Ri^T (t_j - t_i) - t_z)
    e_theta = wrap(theta_j - theta_i - theta_z)

Increments are additive on (x, y, yaw), so the Jacobians are those of the formula above.
Every function takes arrays over edges, so a whole graph is one call.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from core.records import wrap_angles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def compose(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise a (+) b: pose `b`, given in the frame of `a`, in the world frame."""
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([a[..., 0] + c * b[..., 0] - s * b[..., 1],
                     a[..., 1] + s * b[..., 0] + c * b[..., 1],
                     wrap_angles(a[..., 2] + b[..., 2])], axis=-1)


def between(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise a^-1 (+) b: pose `b` in the frame of `a`."""
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angles(b[..., 2] - a[..., 2])], axis=-1)


def edge_errors(poses: FloatArray, i: IntArray, j: IntArray, z: FloatArray) -> FloatArray:
    """(E, 3) errors t2v(Z^-1 (X_i^-1 X_j)) of the edges i -> j with measurements z (E, 3)."""
    return between(z, between(poses[i], poses[j]))


def edge_jacobians(poses: FloatArray, i: IntArray, j: IntArray, z: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(A, B): the (E, 3, 3) derivatives of each edge error by pose i and by pose j."""
    xi, xj = poses[i], poses[j]
    ci, si = np.cos(xi[:, 2]), np.sin(xi[:, 2])
    dx, dy = xj[:, 0] - xi[:, 0], xj[:, 1] - xi[:, 1]
    ux, uy = ci * dx + si * dy, -si * dx + ci * dy  # Ri^T (t_j - t_i)
    cz, sz = np.cos(z[:, 2]), np.sin(z[:, 2])
    heading = xi[:, 2] + z[:, 2]
    c, s = np.cos(heading), np.sin(heading)  # Rz^T Ri^T = R(-(theta_i + theta_z))
    n = len(i)
    B = np.zeros((n, 3, 3))
    B[:, 0, 0], B[:, 0, 1], B[:, 1, 0], B[:, 1, 1], B[:, 2, 2] = c, s, -s, c, 1.0
    A = -B
    A[:, 0, 2] = cz * uy - sz * ux  # Rz^T d(Ri^T)/d(theta_i) (t_j - t_i) = Rz^T (uy, -ux)
    A[:, 1, 2] = -sz * uy - cz * ux
    return A, B
