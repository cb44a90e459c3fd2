"""The occupancy grid on hand-made scans, and the map_server export."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from core.grid import empty_grid, inner_extent_m, integrate, occupied_mask
from core.params import GridParams
from core.records import Pose2D, Scan
from drivers.export import write_map


def wall_scan(distance_m: float, n: int = 200) -> Scan:
    angles = np.linspace(0.5, -0.5, n)
    return Scan(0.0, angles, distance_m / np.cos(angles), 0.8, 4.0)


def test_hits_occupied_ray_free_rest_unknown() -> None:
    params = GridParams(size_m=10.0)
    grid = integrate(empty_grid(params), wall_scan(2.0), Pose2D(0.0, 0.0, 0.0), params)
    row, col = grid.cell_of(np.array([2.02, 1.0, -1.0]), np.array([0.0, 0.0, 0.0]))
    assert grid.logodds[row[0], col[0]] > 0  # the wall
    assert grid.logodds[row[1], col[1]] < 0  # crossed by the rays
    assert grid.logodds[row[2], col[2]] == 0  # behind the robot: never seen


def test_nan_beams_are_never_integrated_and_no_return_clears_only_a_little() -> None:
    params = GridParams(size_m=10.0, beyond_range_free_m=1.0)
    angles = np.zeros(3)
    scan = Scan(0.0, angles, np.array([np.nan, np.nan, np.nan]), 0.8, 4.0)
    grid = integrate(empty_grid(params), scan, Pose2D(0.0, 0.0, 0.0), params)
    assert not np.any(grid.logodds)
    scan = Scan(0.0, angles, np.array([np.inf, np.inf, np.inf]), 0.8, 4.0)
    grid = integrate(empty_grid(params), scan, Pose2D(0.0, 0.0, 0.0), params)
    row, col = grid.cell_of(np.array([0.5, 1.5]), np.array([0.0, 0.0]))
    assert grid.logodds[row[0], col[0]] < 0 and grid.logodds[row[1], col[1]] == 0
    assert not np.any(grid.logodds > 0)


def test_room_extent_from_four_walls(tmp_path: Path) -> None:
    params = GridParams(size_m=10.0)
    grid = empty_grid(params)
    half_w, half_h = 2.25, 1.59
    for yaw in np.linspace(0, 2 * math.pi, 24, endpoint=False):
        angles = np.linspace(-0.5, 0.5, 300)
        world = angles + yaw
        c, s = np.cos(world), np.sin(world)
        with np.errstate(divide="ignore"):
            tx = np.where(np.abs(c) > 1e-9, half_w / np.abs(c), np.inf)
            ty = np.where(np.abs(s) > 1e-9, half_h / np.abs(s), np.inf)
        grid = integrate(grid, Scan(0.0, angles, np.minimum(tx, ty), 0.8, 4.0), Pose2D(0.0, 0.0, yaw), params)
    width, height = inner_extent_m(grid, 0.0, 0.0)
    assert abs(width - 4.5) <= 0.1 and abs(height - 3.18) <= 0.1
    assert occupied_mask(grid).sum() > 100
    write_map(tmp_path / "map", grid)
    header = (tmp_path / "map.pgm").read_bytes()[:2]
    assert header == b"P5"
    yaml = (tmp_path / "map.yaml").read_text()
    assert "resolution: 0.05" in yaml and "origin: [-5.0, -5.0, 0.0]" in yaml and "negate: 0" in yaml
    assert (tmp_path / "map.png").is_file()


def test_png_writer_is_a_valid_greyscale_png(tmp_path: Path) -> None:
    import zlib

    image = (np.arange(30 * 40).reshape(30, 40) % 256).astype(np.uint8)
    from drivers.export import write_png

    write_png(tmp_path / "a.png", image)
    data = (tmp_path / "a.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (40, 30)
    idat_len = int.from_bytes(data[33:37], "big")
    raw = zlib.decompress(data[41: 41 + idat_len])
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(30, 41)
    assert not rows[:, 0].any()  # filter byte 0 on every row
    np.testing.assert_array_equal(rows[:, 1:], image)
