"""The sparse normal equations H dx = -b of a pose graph, assembled with numpy over all edges.

The sparsity pattern depends only on which nodes the edges join, so `SparsePattern` is built
once per optimisation: it maps every 3x3 block entry of every edge to its slot in the CSC
data array, and each iteration only sums the new values into those slots (`np.bincount`).
Node 0 (the gauge) and nodes that no enabled edge touches are held fixed: they have no
variables. No dense matrix is ever formed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from core import se2
from core.pose_graph_records import EdgeArrays

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
_K = np.arange(3)


@dataclass(frozen=True)
class SparsePattern:
    """Where each edge's Hessian blocks land in the CSC matrix of the free variables."""

    var_of_node: IntArray  # variable block of each node, -1 when the node is held fixed
    size: int  # 3 x free nodes
    slot: IntArray  # CSC data slot of each kept block entry
    keep: NDArray[np.bool_]  # which of the 36 E block entries touch only free variables
    indices: IntArray
    indptr: IntArray
    diagonal: IntArray  # CSC data slot of each diagonal entry


def build_pattern(arrays: EdgeArrays, node_count: int) -> SparsePattern:
    touched = np.zeros(node_count, dtype=bool)
    touched[arrays.i] = touched[arrays.j] = True
    touched[0] = False  # the gauge
    var_of_node = np.full(node_count, -1, dtype=np.intp)
    var_of_node[touched] = np.arange(int(touched.sum()))
    size = 3 * int(touched.sum())
    rows, cols = _block_coordinates(var_of_node[arrays.i], var_of_node[arrays.j])
    keep = (rows >= 0) & (cols >= 0)
    keys = cols[keep].astype(np.int64) * max(size, 1) + rows[keep]  # column-major order, as CSC wants
    unique, slot = np.unique(keys, return_inverse=True)
    indices = (unique % max(size, 1)).astype(np.intp)
    indptr = np.searchsorted(unique // max(size, 1), np.arange(size + 1)).astype(np.intp)
    diag_keys = np.arange(size, dtype=np.int64) * (size + 1)
    diagonal = np.searchsorted(unique, diag_keys).astype(np.intp)
    return SparsePattern(var_of_node, size, slot.astype(np.intp), keep, indices, indptr, diagonal)


def _block_coordinates(vi: IntArray, vj: IntArray) -> tuple[IntArray, IntArray]:
    """Row and column of every entry of the blocks (i,i), (i,j), (j,i), (j,j), flattened."""
    def block(p: IntArray, q: IntArray) -> tuple[IntArray, IntArray]:
        r = np.where(p[:, None, None] >= 0, 3 * p[:, None, None] + _K[None, :, None], -1)
        c = np.where(q[:, None, None] >= 0, 3 * q[:, None, None] + _K[None, None, :], -1)
        r, c = np.broadcast_arrays(r, c)
        return r.ravel(), c.ravel()

    parts = [block(vi, vi), block(vi, vj), block(vj, vi), block(vj, vj)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def linear_system(poses: FloatArray, arrays: EdgeArrays, errors: FloatArray, weights: FloatArray,
                  pattern: SparsePattern) -> tuple[sp.csc_matrix, FloatArray]:
    """H = sum J^T (w Omega) J and b = sum J^T (w Omega) e over the enabled edges, for the free variables."""
    A, B = se2.edge_jacobians(poses, arrays.i, arrays.j, arrays.z)
    W = arrays.info * weights[:, None, None]
    WA, WB = W @ A, W @ B
    At, Bt = A.transpose(0, 2, 1), B.transpose(0, 2, 1)
    blocks = np.concatenate([(At @ WA).ravel(), (At @ WB).ravel(), (Bt @ WA).ravel(), (Bt @ WB).ravel()])
    data = np.bincount(pattern.slot, weights=blocks[pattern.keep], minlength=len(pattern.indices))
    H = sp.csc_matrix((data, pattern.indices, pattern.indptr), shape=(pattern.size, pattern.size))
    We = np.einsum("eij,ej->ei", W, errors)
    b = np.zeros(pattern.size)
    _scatter(b, pattern.var_of_node[arrays.i], np.einsum("eji,ej->ei", A, We))
    _scatter(b, pattern.var_of_node[arrays.j], np.einsum("eji,ej->ei", B, We))
    return H, b


def _scatter(b: FloatArray, var: IntArray, values: FloatArray) -> None:
    free = var >= 0
    idx = (3 * var[free][:, None] + _K[None, :]).ravel()
    b += np.bincount(idx, weights=values[free].ravel(), minlength=len(b))


def apply_step(poses: FloatArray, dx: FloatArray, pattern: SparsePattern) -> FloatArray:
    """The poses moved by the increment `dx` of the free variables (angles wrapped)."""
    out = poses.copy()
    free = pattern.var_of_node >= 0
    out[free] += dx.reshape(-1, 3)[pattern.var_of_node[free]]
    out[:, 2] = np.mod(out[:, 2] + np.pi, 2.0 * np.pi) - np.pi
    return out
