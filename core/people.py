"""People found on depth alone, for cameras that give no player index (libfreenect, OpenNI2 without NiTE2).

The method, in four steps per frame (all at a decimated resolution except the last):

1. Lift the depth image to points: height above the floor from the camera
   height, floor-plane position in the world frame from the camera pose. The
   pose (simulator truth or the SLAM prediction) compensates the robot's own
   motion: a wall stays in the same world cells however the robot drives.
2. Classify against the background model, a world-frame grid of clamped
   log-odds: a cell seen occupied counts up, a cell a camera ray passed
   through (seen free) counts down. A point in a cell that was seen free is
   moving ("dynamic"); a point in or next to a cell that is steadily occupied
   is static background.
3. Group the non-static points into connected components (OpenCV, on the
   image, cut at depth jumps) and keep the person-sized ones: 0.1-1.0 m wide,
   standing on the floor, a top between 1.0 and 2.1 m (or cut off by the top
   of the image), and either enough dynamic points or close to where a
   person was tracked a moment ago (a person walking straight away from the
   camera covers only cells its own body hid).
4. Paint each kept component back at full resolution: its pixels near it in
   the image and in depth, above the floor.

Then the frame's evidence goes into a new model (the old one is never
changed). Everything is a pure function of immutable records; the model is
an explicit state record the caller carries from frame to frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from core.params import PEOPLE_METHODS as METHODS
from core.params import PeopleParams
from core.records import Intrinsics, Pose2D, frozen_array

BoolImage = NDArray[np.bool_]

@dataclass(frozen=True, slots=True)
class Track:
    """A person seen recently, in the world frame: where, how fast, when."""

    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    stamp_s: float

    def predicted(self, stamp_s: float) -> tuple[float, float]:
        dt = stamp_s - self.stamp_s
        return self.x_m + self.vx_mps * dt, self.y_m + self.vy_mps * dt


def _empty_grid() -> NDArray[np.int8]:
    return frozen_array(np.zeros((0, 0), dtype=np.int8))  # type: ignore[no-any-return]


@dataclass(frozen=True, slots=True)
class PeopleModel:
    """The background model: a square world-frame grid of clamped log-odds, and the tracked people.

    An empty model (the default) takes its grid around the first camera pose.
    """

    evidence: NDArray[np.int8] = field(default_factory=_empty_grid)  # + occupied, - free, 0 unknown
    origin_x_m: float = 0.0  # world position of cell (0, 0)'s corner
    origin_y_m: float = 0.0
    cell_m: float = 0.05
    tracks: tuple[Track, ...] = ()
    frames: int = 0

    @property
    def is_empty(self) -> bool:
        return self.evidence.size == 0


@dataclass(frozen=True, slots=True)
class PersonBlob:
    """One person found in a frame, for the window and for tests."""

    x_m: float  # world frame, centroid of the visible surface
    y_m: float
    width_m: float
    top_m: float  # highest visible point (a lower bound when clipped by the image top)
    dynamic_fraction: float
    tracked: bool  # kept because a track was close, not because enough of it moved
    pixels: int  # full resolution


@dataclass(frozen=True, slots=True)
class Segmentation:
    """The human mask of one frame (full resolution) and the people behind it."""

    mask: BoolImage
    people: tuple[PersonBlob, ...]


@dataclass(frozen=True, slots=True)
class MaskScore:
    """Pixel counts of a predicted human mask against a ground truth, summed over frames."""

    tp: int = 0
    fp: int = 0
    fn: int = 0

    def plus(self, tp: int, fp: int, fn: int) -> MaskScore:
        return MaskScore(self.tp + tp, self.fp + fp, self.fn + fn)

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else math.nan

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else math.nan


def human_mask_scores(predicted: BoolImage, truth: BoolImage) -> tuple[int, int, int]:
    """(true positives, false positives, false negatives) in pixels."""
    if predicted.shape != truth.shape:
        raise ValueError(f"mask shapes differ: {predicted.shape} vs {truth.shape}")
    tp = int(np.count_nonzero(predicted & truth))
    return tp, int(np.count_nonzero(predicted)) - tp, int(np.count_nonzero(truth)) - tp


def resolve_method(requested: str, has_player_index: bool) -> str:
    """The method actually used: "sdk", "segment" or "off".

    "auto" takes the camera's player index when it has one. "sdk" on a camera
    without one falls back to segmentation, because people must be blanked
    whatever the backend (the caller should say so in the window).
    """
    if requested not in METHODS:
        raise ValueError(f"people.method: {requested!r} is not one of {', '.join(METHODS)}")
    if requested in ("auto", "sdk"):
        return "sdk" if has_player_index else "segment"
    return requested


@dataclass(frozen=True, slots=True)
class _Lifted:
    """The decimated frame as points: what every later step reads."""

    rows: NDArray[np.int64]  # full-resolution row of each decimated row
    cols: NDArray[np.int64]
    z_m: NDArray[np.float32]  # (h, w) optical depth, 0 where invalid
    height_m: NDArray[np.float32]
    lateral_m: NDArray[np.float32]  # camera-frame left offset
    column_lateral: NDArray[np.float32]  # left offset per metre of depth, per decimated column
    ray_limit_m: NDArray[np.float32]  # per decimated row: depth where the ray rises above a person's least height
    solid: BoolImage  # valid and above the floor
    cell: NDArray[np.int64]  # flat grid index, -1 outside the grid
    wx_m: NDArray[np.float32]
    wy_m: NDArray[np.float32]


def segment_people(model: PeopleModel, depth_mm: NDArray[np.uint16], k: Intrinsics, camera_pose: Pose2D,
                   camera_height_m: float, stamp_s: float, params: PeopleParams) -> tuple[PeopleModel, Segmentation]:
    """Find moving people in one depth frame; returns the updated model and the frame's segmentation.

    `camera_pose` is the camera's floor-plane pose in any fixed world frame
    (x along the optical axis), `camera_height_m` its height above the floor.
    """
    if depth_mm.shape != (k.height_px, k.width_px):
        raise ValueError(f"depth image {depth_mm.shape} does not match the intrinsics {k.height_px}x{k.width_px}")
    if model.is_empty or not math.isclose(model.cell_m, params.cell_m):
        model = _new_model(camera_pose, params)
    model = _recentred(model, camera_pose, params)
    lifted = _lift(depth_mm, k, camera_pose, camera_height_m, model, params)
    dynamic, candidate = _classify(lifted, model, params)
    components = _components(lifted, dynamic, candidate, model, stamp_s, params)
    mask = np.zeros(depth_mm.shape, dtype=bool)
    people = []
    for comp in components:
        pixels = _paint(mask, depth_mm, k, camera_height_m, comp, params)
        people.append(replace(comp.blob, pixels=pixels))
    evidence = _updated_evidence(lifted, model, camera_pose, params)
    tracks = _updated_tracks(model.tracks, people, stamp_s, params)
    new_model = replace(model, evidence=frozen_array(evidence), tracks=tracks, frames=model.frames + 1)
    return new_model, Segmentation(frozen_array(mask), tuple(people))


def _new_model(pose: Pose2D, params: PeopleParams) -> PeopleModel:
    n = int(math.ceil(params.grid_size_m / params.cell_m))
    half = 0.5 * n * params.cell_m
    return PeopleModel(frozen_array(np.zeros((n, n), dtype=np.int8)), pose.x_m - half, pose.y_m - half,
                       params.cell_m)


def _recentred(model: PeopleModel, pose: Pose2D, params: PeopleParams) -> PeopleModel:
    """Shift the grid by whole cells when the camera's view could leave it (a long drive)."""
    n = model.evidence.shape[0]
    size = n * model.cell_m
    margin = params.max_range_m + 0.5
    fx = pose.x_m - model.origin_x_m
    fy = pose.y_m - model.origin_y_m
    if margin <= fx <= size - margin and margin <= fy <= size - margin:
        return model
    shift_x = int(round((fx - 0.5 * size) / model.cell_m))
    shift_y = int(round((fy - 0.5 * size) / model.cell_m))
    moved = np.zeros_like(model.evidence)
    src_y0, src_y1 = max(0, shift_y), min(n, n + shift_y)
    src_x0, src_x1 = max(0, shift_x), min(n, n + shift_x)
    if src_y1 > src_y0 and src_x1 > src_x0:
        moved[src_y0 - shift_y:src_y1 - shift_y, src_x0 - shift_x:src_x1 - shift_x] = \
            model.evidence[src_y0:src_y1, src_x0:src_x1]
    return replace(model, evidence=frozen_array(moved), origin_x_m=model.origin_x_m + shift_x * model.cell_m,
                   origin_y_m=model.origin_y_m + shift_y * model.cell_m)


def _lift(depth_mm: NDArray[np.uint16], k: Intrinsics, pose: Pose2D, camera_height_m: float, model: PeopleModel,
          params: PeopleParams) -> _Lifted:
    s = params.decimation
    rows = np.arange(0, k.height_px, s)
    cols = np.arange(0, k.width_px, s)
    z = depth_mm[::s, ::s].astype(np.float32)
    z *= np.float32(0.001)
    z[z > params.max_range_m] = 0.0
    down = ((rows - k.cy_px) / k.fy_px).astype(np.float32)
    lat = (-(cols - k.cx_px) / k.fx_px).astype(np.float32)
    height = np.float32(camera_height_m) - z * down[:, None]
    valid = z > 0
    solid = valid & (height > params.floor_margin_m) & (height < params.max_height_m + 0.3)
    lateral = z * lat[None, :]
    c, sn = np.float32(math.cos(pose.yaw_rad)), np.float32(math.sin(pose.yaw_rad))
    wx = np.float32(pose.x_m) + c * z - sn * lateral
    wy = np.float32(pose.y_m) + sn * z + c * lateral
    cell = _cells(wx, wy, model)
    cell[~solid] = -1
    with np.errstate(divide="ignore"):
        rise = np.where(down < 0, (np.float32(params.min_height_m) - np.float32(camera_height_m)) / -down, np.inf)
    return _Lifted(rows, cols, z, height, lateral, lat, rise.astype(np.float32), solid, cell, wx, wy)


def _cells(wx: NDArray[np.float32], wy: NDArray[np.float32], model: PeopleModel) -> NDArray[np.int64]:
    n = model.evidence.shape[0]
    ix = np.floor((wx - np.float32(model.origin_x_m)) / np.float32(model.cell_m)).astype(np.int64)
    iy = np.floor((wy - np.float32(model.origin_y_m)) / np.float32(model.cell_m)).astype(np.int64)
    inside = (ix >= 0) & (ix < n) & (iy >= 0) & (iy < n)
    return np.where(inside, iy * n + ix, -1)


def _classify(lifted: _Lifted, model: PeopleModel, params: PeopleParams) -> tuple[BoolImage, BoolImage]:
    """Per decimated pixel: moving (in a cell seen free), and candidate (solid, not static background)."""
    cell = lifted.cell
    used = cell >= 0
    dynamic = np.zeros(cell.shape, dtype=bool)
    candidate = lifted.solid.copy()
    if not np.any(used):
        return dynamic, candidate
    n = model.evidence.shape[0]
    iy, ix = np.divmod(cell[used], n)
    # Only the window of the grid the frame touches: static cells, grown by the pose/depth tolerance.
    pad = params.static_dilate_cells
    y0, y1 = max(0, int(iy.min()) - pad), min(n, int(iy.max()) + pad + 1)
    x0, x1 = max(0, int(ix.min()) - pad), min(n, int(ix.max()) + pad + 1)
    window = model.evidence[y0:y1, x0:x1]
    static: NDArray[np.uint8] = (window >= params.static_above).astype(np.uint8)
    if pad > 0:
        static = ndimage.maximum_filter(static, size=2 * pad + 1, mode="nearest")  # a square dilation
    ly, lx = iy - y0, ix - x0
    is_static = static[ly, lx].astype(bool)
    is_dynamic = (window[ly, lx] <= params.dynamic_below) & ~is_static
    dynamic[used] = is_dynamic
    candidate[used] = ~is_static
    return dynamic, candidate


@dataclass(frozen=True, slots=True)
class _Component:
    blob: PersonBlob
    labels: NDArray[np.int32]  # decimated image of component labels, 0 for none
    label: int
    box: tuple[int, int, int, int]  # decimated left, top, width, height
    z_lo_m: float
    z_hi_m: float


def _components(lifted: _Lifted, dynamic: BoolImage, candidate: BoolImage, model: PeopleModel,
                stamp_s: float, params: PeopleParams) -> list[_Component]:
    """Person-sized connected components of the candidate points, found on the floor plane.

    Grouping in the world frame rather than in the image keeps a person whole
    when a chair in front cuts its image in two, and keeps it apart from the
    wall behind it without a depth-edge rule.
    """
    cell = np.where(candidate, lifted.cell, -1)
    used = cell >= 0
    if not np.any(used):
        return []
    n = model.evidence.shape[0]
    iy, ix = np.divmod(cell[used], n)
    y0, x0 = int(iy.min()) - 1, int(ix.min()) - 1
    grid = np.zeros((int(iy.max()) - y0 + 2, int(ix.max()) - x0 + 2), dtype=np.uint8)
    grid[iy - y0, ix - x0] = 1
    joined = ndimage.maximum_filter(grid, size=3, mode="nearest")  # the visible crescent of a person has gaps
    cell_labels, found = ndimage.label(joined, structure=np.ones((3, 3), dtype=bool))  # 8-connected
    count = found + 1  # the labels and the background 0
    if count <= 1:
        return []
    labels = np.zeros(cell.shape, dtype=np.int32)
    labels[used] = cell_labels[iy - y0, ix - x0]
    lab = labels[used]
    order = np.argsort(lab, kind="stable")
    lab_sorted = lab[order]
    starts = np.flatnonzero(np.r_[True, lab_sorted[1:] != lab_sorted[:-1]])
    ids = lab_sorted[starts]
    sizes = np.diff(np.r_[starts, lab_sorted.size])

    def reduce(values: NDArray[np.generic], op: np.ufunc) -> NDArray[np.float64]:
        return op.reduceat(values[used][order], starts)  # type: ignore[no-any-return]

    h = lifted.z_m.shape[0]
    row_index = np.broadcast_to(np.arange(h)[:, None], cell.shape)
    col_index = np.broadcast_to(np.arange(cell.shape[1])[None, :], cell.shape)
    lat_lo, lat_hi = reduce(lifted.lateral_m, np.minimum), reduce(lifted.lateral_m, np.maximum)
    top, bottom = reduce(lifted.height_m, np.maximum), reduce(lifted.height_m, np.minimum)
    z_lo, z_hi = reduce(lifted.z_m, np.minimum), reduce(lifted.z_m, np.maximum)
    r_lo, r_hi = reduce(row_index, np.minimum), reduce(row_index, np.maximum)
    c_lo, c_hi = reduce(col_index, np.minimum), reduce(col_index, np.maximum)
    dyn = reduce(dynamic.astype(np.int32), np.add)
    wx = reduce(lifted.wx_m.astype(np.float64), np.add) / sizes
    wy = reduce(lifted.wy_m.astype(np.float64), np.add) / sizes
    out = []
    for i, label in enumerate(ids):
        if sizes[i] < params.min_pixels:
            continue
        width_m = float(lat_hi[i] - lat_lo[i])
        tall = (top[i] >= params.min_height_m or r_lo[i] == 0) and top[i] <= params.max_height_m
        standing = bottom[i] <= params.max_bottom_m or r_hi[i] >= h - 1
        if not (params.min_width_m <= width_m <= params.max_width_m and tall and standing):
            continue
        fraction = float(dyn[i] / sizes[i])
        moving = fraction >= params.min_dynamic_fraction and dyn[i] > 0
        tracked = not moving and _near_track(float(wx[i]), float(wy[i]), model.tracks, stamp_s, params)
        if not (moving or tracked):
            continue
        blob = PersonBlob(float(wx[i]), float(wy[i]), width_m, float(top[i]), fraction, tracked, 0)
        box = (int(c_lo[i]), int(r_lo[i]), int(c_hi[i] - c_lo[i] + 1), int(r_hi[i] - r_lo[i] + 1))
        out.append(_Component(blob, labels, int(label), box, float(z_lo[i]), float(z_hi[i])))
    return out


def _near_track(x_m: float, y_m: float, tracks: tuple[Track, ...], stamp_s: float, params: PeopleParams) -> bool:
    for t in tracks:
        px, py = t.predicted(stamp_s)
        if math.hypot(px - x_m, py - y_m) <= params.track_gate_m:
            return True
    return False


def _paint(mask: BoolImage, depth_mm: NDArray[np.uint16], k: Intrinsics, camera_height_m: float, comp: _Component,
           params: PeopleParams) -> int:
    """Mark a component's full-resolution pixels in `mask`; returns how many."""
    s = params.decimation
    left, top, width, height = comp.box
    # The component's decimated pixels, grown by one, at full resolution over its box.
    c0, r0 = max(0, left - 1), max(0, top - 1)
    c1, r1 = left + width + 1, top + height + 1
    sub = (comp.labels[r0:r1, c0:c1] == comp.label).astype(np.uint8)
    sub = ndimage.maximum_filter(sub, size=3, mode="nearest")
    fr0, fc0 = r0 * s, c0 * s
    fr1, fc1 = min(k.height_px, r1 * s), min(k.width_px, c1 * s)
    grown = np.repeat(np.repeat(sub, s, axis=0), s, axis=1)  # nearest-neighbour upscale by the factor s
    near: BoolImage = grown[: fr1 - fr0, : fc1 - fc0].astype(bool)
    tol = params.depth_tolerance_m
    lo_mm, hi_mm = 1000.0 * (comp.z_lo_m - tol), 1000.0 * (comp.z_hi_m + tol)
    patch = depth_mm[fr0:fr1, fc0:fc1]
    in_depth = (patch > 0) & (patch >= lo_mm) & (patch <= hi_mm)
    down = ((np.arange(fr0, fr1) - k.cy_px) / k.fy_px).astype(np.float32)
    z = patch.astype(np.float32) * np.float32(0.001)
    above_floor = (np.float32(camera_height_m) - z * down[:, None]) > params.floor_margin_m
    hit = near & in_depth & above_floor
    mask[fr0:fr1, fc0:fc1] |= hit
    return int(np.count_nonzero(hit))


def _updated_evidence(lifted: _Lifted, model: PeopleModel, pose: Pose2D, params: PeopleParams) -> NDArray[np.int8]:
    """The model's grid with this frame's occupied points and free rays added (a new array)."""
    evidence = model.evidence.copy()
    flat = evidence.reshape(-1)
    clamp = params.evidence_clamp
    occupied = lifted.cell[lifted.cell >= 0]
    before = flat[occupied].astype(np.int16)
    free = _free_cells(lifted, model, pose, params)
    # Repeated indices write the same value, so each cell moves by one step per frame however many rays hit it.
    flat[free] = np.maximum(flat[free].astype(np.int16) - 1, -clamp).astype(np.int8)
    flat[occupied] = np.minimum(before + 1, clamp).astype(np.int8)  # a hit wins over a ray passing beside it
    return evidence


def _free_cells(lifted: _Lifted, model: PeopleModel, pose: Pose2D, params: PeopleParams) -> NDArray[np.int64]:
    """Cells that a column's rays crossed low enough to show that no person stands there."""
    # Every ray of a column shares its floor-plane direction. A ray that crossed a cell below a person's
    # least height shows no person stands there, so the column is free up to its farthest such ray.
    reach = (np.where(lifted.z_m > 0, np.minimum(lifted.z_m, lifted.ray_limit_m[:, None]), np.float32(0.0))
             .max(axis=0) - np.float32(params.free_margin_m))
    t = np.arange(0.3, params.max_range_m, 0.75 * model.cell_m, dtype=np.float32)[:, None]
    c, sn = np.float32(math.cos(pose.yaw_rad)), np.float32(math.sin(pose.yaw_rad))
    lat = lifted.column_lateral[None, :]
    cells = _cells(np.float32(pose.x_m) + t * (c - sn * lat), np.float32(pose.y_m) + t * (sn + c * lat), model)
    cells[t >= reach[None, :]] = -1
    return cells[cells >= 0]


def _updated_tracks(tracks: tuple[Track, ...], people: list[PersonBlob], stamp_s: float,
                    params: PeopleParams) -> tuple[Track, ...]:
    """Match this frame's people to the tracks (nearest first), start new ones, drop stale ones."""
    alive = [t for t in tracks if stamp_s - t.stamp_s <= params.track_ttl_s]
    used: set[int] = set()
    out: list[Track] = []
    for blob in people:
        best, best_d = -1, params.track_gate_m
        for j, t in enumerate(alive):
            if j in used:
                continue
            px, py = t.predicted(stamp_s)
            d = math.hypot(px - blob.x_m, py - blob.y_m)
            if d <= best_d:
                best, best_d = j, d
        if best >= 0:
            used.add(best)
            t = alive[best]
            dt = max(stamp_s - t.stamp_s, 1e-3)
            # A light filter on velocity: the visible surface's centroid jitters with the view.
            vx = 0.7 * t.vx_mps + 0.3 * (blob.x_m - t.x_m) / dt
            vy = 0.7 * t.vy_mps + 0.3 * (blob.y_m - t.y_m) / dt
            speed = math.hypot(vx, vy)
            if speed > 2.0:  # no one walks faster indoors; a jump is a mismatch, not a sprint
                vx, vy = 2.0 * vx / speed, 2.0 * vy / speed
            out.append(Track(blob.x_m, blob.y_m, vx, vy, stamp_s))
        else:
            out.append(Track(blob.x_m, blob.y_m, 0.0, 0.0, stamp_s))
    out.extend(t for j, t in enumerate(alive) if j not in used)
    return tuple(out)
