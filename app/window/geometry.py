"""Pure drawing geometry for the map: circles, rings, covariance ellipses, robot marker, line landmarks.

Every function returns NaN-separated polylines (x, y) so one pyqtgraph curve
draws any number of shapes with `connect="finite"` and is updated in place.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from filterpy.stats import covariance_ellipse
from numpy.typing import NDArray

from core.lines import LineFeature
from core.records import Landmark, LineLandmark, Pose2D

FloatArray = NDArray[np.float64]
EMPTY: tuple[FloatArray, FloatArray] = (np.zeros(0), np.zeros(0))
_SEGMENTS = 28  # enough for a smooth ring at map zoom; every point is drawn 30 times a second
_UNIT = np.exp(1j * np.linspace(0.0, 2.0 * math.pi, _SEGMENTS + 1))


def join(shapes: Sequence[NDArray[Any]]) -> tuple[FloatArray, FloatArray]:
    """Complex-valued closed outlines joined into one NaN-separated (x, y) pair."""
    if not shapes:
        return EMPTY
    gap = np.array([complex(np.nan, np.nan)])
    z = np.concatenate([part for shape in shapes for part in (shape, gap)])
    return z.real.copy(), z.imag.copy()


def circles(centers_xy: FloatArray, radii_m: FloatArray) -> tuple[FloatArray, FloatArray]:
    """One circle per centre; radii broadcast against the centres."""
    centers = np.asarray(centers_xy, dtype=float).reshape(-1, 2)
    if not len(centers):
        return EMPTY
    radii = np.broadcast_to(np.asarray(radii_m, dtype=float), (len(centers),))
    z = (centers[:, 0] + 1j * centers[:, 1])[:, None] + radii[:, None] * _UNIT[None, :]
    z = np.concatenate([z, np.full((len(centers), 1), complex(np.nan, np.nan))], axis=1)
    return z.real.ravel(), z.imag.ravel()


def ring_radii(observations: int, per_ring: int = 5, cap: int = 6,
               base_m: float = 0.06, spacing_m: float = 0.035) -> FloatArray:
    """Concentric re-detection rings (seed 000 Fig. 8): one per `per_ring` sightings, at most `cap`."""
    count = min(cap, max(1, observations // per_ring))
    return base_m + spacing_m * np.arange(count, dtype=float)


def landmark_rings(landmarks: Sequence[Landmark], per_ring: int = 5,
                   cap: int = 6) -> tuple[FloatArray, FloatArray]:
    centers: list[tuple[float, float]] = []
    radii: list[float] = []
    for lm in landmarks:
        for r in ring_radii(lm.observations, per_ring, cap):
            centers.append((lm.x_m, lm.y_m))
            radii.append(float(r))
    return circles(np.array(centers).reshape(-1, 2), np.array(radii))


def ellipse(x_m: float, y_m: float, cov: FloatArray, deviations: float = 2.0) -> FloatArray | None:
    """The `deviations`-sigma ellipse of a 2x2 covariance as a closed complex outline."""
    cov = np.asarray(cov, dtype=float)
    if not np.all(np.isfinite(cov)):
        return None
    sym = 0.5 * (cov + cov.T)  # guard against round-off asymmetry from the filter
    angle, semi_major, semi_minor = covariance_ellipse(sym, deviations=deviations)
    rotation = complex(math.cos(angle), math.sin(angle))
    return complex(x_m, y_m) + rotation * (semi_major * _UNIT.real + 1j * semi_minor * _UNIT.imag)  # type: ignore[no-any-return]


def landmark_ellipses(landmarks: Sequence[Landmark],
                      deviations: float = 2.0) -> tuple[FloatArray, FloatArray]:
    """All landmark ellipses at once, from the closed-form eigen-decomposition of each 2x2 covariance.

    Same outlines as `ellipse` (filterpy's SVD), without a Python-level SVD per landmark at 30 Hz.
    """
    if not landmarks:
        return EMPTY
    values = np.array([(lm.x_m, lm.y_m, lm.cov_xx, lm.cov_xy, lm.cov_yy) for lm in landmarks], dtype=float)
    values = values[np.all(np.isfinite(values), axis=1)]
    if not len(values):
        return EMPTY
    x, y, a, b, c = values.T
    mean, spread = 0.5 * (a + c), np.hypot(0.5 * (a - c), b)
    semi_major = deviations * np.sqrt(np.maximum(mean + spread, 0.0))
    semi_minor = deviations * np.sqrt(np.maximum(mean - spread, 0.0))
    rotation = np.exp(0.5j * np.arctan2(2.0 * b, a - c))
    shape = semi_major[:, None] * _UNIT.real[None, :] + 1j * semi_minor[:, None] * _UNIT.imag[None, :]
    z = (x + 1j * y)[:, None] + rotation[:, None] * shape
    z = np.concatenate([z, np.full((len(z), 1), complex(np.nan, np.nan))], axis=1)
    return z.real.ravel(), z.imag.ravel()


def robot_marker(pose: Pose2D, length_m: float = 0.3) -> tuple[FloatArray, FloatArray]:
    """A disc with a heading line: the Create seen from above (radius about 0.17 m)."""
    body = complex(pose.x_m, pose.y_m) + 0.17 * _UNIT
    heading = complex(math.cos(pose.yaw_rad), math.sin(pose.yaw_rad))
    nose = np.array([complex(pose.x_m, pose.y_m), complex(pose.x_m, pose.y_m) + length_m * heading])
    return join([body, nose])


def pair_lines(starts_xy: FloatArray, ends_xy: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Separate straight lines from each start to its end."""
    starts = np.asarray(starts_xy, dtype=float).reshape(-1, 2)
    ends = np.asarray(ends_xy, dtype=float).reshape(-1, 2)
    if not len(starts):
        return EMPTY
    xy = np.stack([starts, ends, np.full_like(starts, np.nan)], axis=1).reshape(-1, 2)
    return xy[:, 0].copy(), xy[:, 1].copy()


class _LineTable:
    """Line landmarks as arrays (one row per drawable line), so every shape is built in one numpy pass."""

    def __init__(self, lines: Sequence[LineLandmark]) -> None:
        rows = np.array([(lm.rho_m, lm.alpha_rad, lm.x0_m, lm.y0_m, lm.x1_m, lm.y1_m, lm.var_rho,
                          lm.cov_rho_alpha, lm.var_alpha) for lm in lines], dtype=float).reshape(-1, 9)
        rows = rows[np.all(np.isfinite(rows), axis=1)]
        rho, alpha = rows[:, 0], rows[:, 1]
        self.normal = np.stack([np.cos(alpha), np.sin(alpha)], axis=1)
        self.direction = np.stack([-self.normal[:, 1], self.normal[:, 0]], axis=1)
        self.foot = rho[:, None] * self.normal
        # The seen extent as positions along the current estimate (the line may have moved since).
        along0 = np.einsum("ij,ij->i", rows[:, 2:4] - self.foot, self.direction)
        along1 = np.einsum("ij,ij->i", rows[:, 4:6] - self.foot, self.direction)
        self.s0, self.s1 = np.minimum(along0, along1), np.maximum(along0, along1)
        self.var = rows[:, 6:9]

    def __len__(self) -> int:
        return len(self.foot)

    def at(self, along: FloatArray) -> FloatArray:
        """Points at `along` (lines x k) on each line: (lines, k, 2)."""
        return self.foot[:, None, :] + along[:, :, None] * self.direction[:, None, :]  # type: ignore[no-any-return]


def line_segments(lines: Sequence[LineLandmark]) -> tuple[FloatArray, FloatArray]:
    """Each line landmark's seen extent, projected on its current (rho, alpha)."""
    table = _LineTable(lines)
    ends = table.at(np.stack([table.s0, table.s1], axis=1))
    return pair_lines(ends[:, 0], ends[:, 1])


def line_sigma_m(lm: LineLandmark, along_m: FloatArray) -> FloatArray:
    """Standard deviation of the line's position across itself at `along_m` from the normal's foot.

    A point s along the line moves across it by s * d_alpha - d_rho, so its
    variance is var_rho - 2 s cov_rho_alpha + s^2 var_alpha: narrowest near the
    foot, wider where the angle's uncertainty swings the line.
    """
    return _sigma(np.array([[lm.var_rho, lm.cov_rho_alpha, lm.var_alpha]]), np.asarray(along_m)[None, :])[0]


def _sigma(var: FloatArray, along: FloatArray) -> FloatArray:
    v = var[:, :1] - 2.0 * along * var[:, 1:2] + along * along * var[:, 2:3]
    return np.sqrt(np.maximum(v, 0.0))  # type: ignore[no-any-return]


def line_bands(lines: Sequence[LineLandmark], deviations: float = 2.0,
               samples: int = 9) -> tuple[FloatArray, FloatArray]:
    """Closed outlines of +-`deviations` sigma around each segment, for a filled curve."""
    table = _LineTable(lines)
    if not len(table):
        return EMPTY
    t = np.linspace(0.0, 1.0, samples)[None, :]
    along = table.s0[:, None] + t * (table.s1 - table.s0)[:, None]
    half = (deviations * _sigma(table.var, along))[:, :, None] * table.normal[:, None, :]
    centre = table.at(along)
    outline = np.concatenate([centre + half, (centre - half)[:, ::-1], centre[:, :1] + half[:, :1],
                              np.full((len(table), 1, 2), np.nan)], axis=1)
    return outline[..., 0].ravel(), outline[..., 1].ravel()


def robot_segments(features: Sequence[LineFeature]) -> tuple[FloatArray, FloatArray]:
    """Fitted slice lines in the robot frame, from their endpoints."""
    starts = np.array([(f.x0_m, f.y0_m) for f in features]).reshape(-1, 2)
    ends = np.array([(f.x1_m, f.y1_m) for f in features]).reshape(-1, 2)
    return pair_lines(starts, ends)
