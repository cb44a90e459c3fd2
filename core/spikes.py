"""Spike landmarks: seed 000 Fig. 3-4 on a slice of robot-frame points.

For every good pixel:
- its neighbours are the closest good pixels on each side, bridging bad and
  blanked data (the Kinect loses sharp edges, exactly where spikes are);
- it must be closer to the robot than both neighbours: only the protruding
  side of an object counts, never the wall behind it (Fig. 4). "Closer" means
  by more than the depth noise (a margin growing with range squared), so a
  noisy far wall does not sprout spikes;
- the slope difference between the two sides must exceed a threshold. Slopes
  are the angles at which each neighbour recedes from the pixel's line of
  sight, so a straight wall at any angle gives a difference of 0 (one side
  recedes as much as the other approaches) and a steep wall is no spike.

At pixel spacing the Kinect's depth noise (up to centimetres at 4 m) would
swamp the slopes, so "closest neighbour" is the closest good pixel at least
`neighbor_gap_m` away sideways (a bearing offset of gap / range). Candidates
within that gap of a closer candidate are the same object and are suppressed.
Each pixel is tested once; its neighbours are found by binary search over the
bearings, vectorised over the row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.depth import SlicePoints
from core.params import SpikeParams
from core.records import frozen_array


@dataclass(frozen=True, slots=True)
class Spikes:
    """Detected spikes and rejected candidates of one slice, in the robot frame."""

    columns: NDArray[np.int64]
    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    slope_diff_rad: NDArray[np.float64]
    rejected_x_m: NDArray[np.float64]
    rejected_y_m: NDArray[np.float64]

    @property
    def range_m(self) -> NDArray[np.float64]:
        return np.hypot(self.x_m, self.y_m)  # type: ignore[no-any-return]

    @property
    def bearing_rad(self) -> NDArray[np.float64]:
        return np.arctan2(self.y_m, self.x_m)  # type: ignore[no-any-return]


def slope_differences(px: NDArray[np.float64], py: NDArray[np.float64], centre: NDArray[np.int64],
                      left: NDArray[np.int64], right: NDArray[np.int64]) -> NDArray[np.float64]:
    """Sum of the angles at which the left and right neighbours recede along the line of sight.

    It equals |right slope - left slope| with both slopes measured in the scan
    direction: 0 on any straight surface, pi minus the interior angle at a corner.
    """
    cx, cy = px[centre], py[centre]
    ray = np.stack([cx, cy], axis=1)
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    normal = np.stack([-ray[:, 1], ray[:, 0]], axis=1)

    def recede(j: NDArray[np.int64]) -> NDArray[np.float64]:
        d = np.stack([px[j] - cx, py[j] - cy], axis=1)
        along = np.einsum("ij,ij->i", d, ray)
        across = np.abs(np.einsum("ij,ij->i", d, normal))
        return np.arctan2(along, across)  # type: ignore[no-any-return]

    return recede(left) + recede(right)


def spikes(points: SlicePoints, params: SpikeParams) -> Spikes:
    px_all, py_all = points.x_m, points.y_m
    r_all = np.hypot(px_all, py_all)
    good = np.isfinite(r_all) & (r_all >= params.min_range_m) & (r_all <= params.max_range_m)
    columns = np.flatnonzero(good)
    empty = np.zeros(0)
    if columns.size < 3:
        return Spikes(np.zeros(0, dtype=np.int64), empty, empty, empty, empty, empty)
    px, py, r = px_all[columns], py_all[columns], r_all[columns]
    # A median of three along the row removes the single-pixel outliers of the 1/8-pixel
    # disparity steps (two steps is 7 cm at 3.6 m); a leg is several pixels wide even at 4 m.
    r_med = _median3(r)
    px, py, r = px * (r_med / r), py * (r_med / r), r_med
    # The gap is lateral, at the pixel's own range: a bearing offset of gap / r.
    # (Arc length along the slice would count depth noise as distance.)
    phi = np.arctan2(-py, px)  # increases with the column index
    half_width = params.neighbor_gap_m / r
    left = np.searchsorted(phi, phi - half_width, side="right") - 1
    right = np.searchsorted(phi, phi + half_width, side="left")
    has_both = (left >= 0) & (right < phi.size)
    left_c = np.clip(left, 0, phi.size - 1)
    right_c = np.clip(right, 0, phi.size - 1)
    # Closer than both neighbours by more than the depth noise, which grows with r^2 on a Kinect.
    margin = params.min_protrusion_m + params.protrusion_per_m2 * r * r
    protruding = has_both & (r + margin < r[left_c]) & (r + margin < r[right_c])
    candidates = np.flatnonzero(protruding)
    diff = slope_differences(px, py, candidates, left_c[candidates], right_c[candidates])
    keep = _suppress_neighbours(candidates, r, phi, params.neighbor_gap_m)
    accepted = keep & (diff > params.slope_diff_rad)
    rejected = ~accepted & keep
    acc_idx = candidates[accepted]
    rej_idx = candidates[rejected]
    return Spikes(
        frozen_array(columns[acc_idx]), frozen_array(px[acc_idx]), frozen_array(py[acc_idx]),
        frozen_array(diff[accepted]), frozen_array(px[rej_idx]), frozen_array(py[rej_idx]),
    )


def _median3(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Median of each value and its two neighbours (the ends keep their own value)."""
    if values.size < 3:
        return values.copy()
    out = values.copy()
    a, b, c = values[:-2], values[1:-1], values[2:]
    out[1:-1] = np.maximum(np.minimum(a, b), np.minimum(np.maximum(a, b), c))  # the median of three, sort-free
    return out


def _suppress_neighbours(candidates: NDArray[np.int64], r: NDArray[np.float64], phi: NDArray[np.float64],
                         gap: float) -> NDArray[np.bool_]:
    """Keep a candidate only if no candidate within `gap` sideways (at its range) is closer to the robot.

    Candidates are few (tens), so all pairs are compared at once.
    """
    if candidates.size < 2:
        return np.ones(candidates.size, dtype=bool)
    pc, rc = phi[candidates], r[candidates]
    within = np.abs(pc[None, :] - pc[:, None]) <= (gap / rc)[:, None]  # row i: who is near candidate i
    order = np.arange(candidates.size)
    # A closer neighbour wins; on a tie the one further left does.
    beaten = (rc[None, :] < rc[:, None]) | ((rc[None, :] == rc[:, None]) & (order[None, :] < order[:, None]))
    return ~np.any(within & beaten, axis=1)  # type: ignore[no-any-return]
