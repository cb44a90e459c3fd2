"""An unbounded log-odds grid stored as square tiles, shared copy-on-write between maps.

A particle filter keeps one map per particle. After resampling, many
particles descend from one parent and their maps differ only where they
have scanned since. Storing each map as a dictionary of immutable tiles
lets descendants share every tile they have not written: integrating a scan
replaces just the tiles it touched, with new arrays, so the other maps that
hold the old tiles are untouched (and memory grows with what differs, not
with particles x map size). The same structure gives the scan-matching
backends a map that grows as the robot explores, with no size to set.

Matching and ray casting work on a dense `GridMap` patch assembled from
tiles around the scan (`patch`), and the patch is written back (`with_patch`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from core.grid import GridMap
from core.records import frozen_array

TileKey = tuple[int, int]  # (tile row along y, tile column along x)


@dataclass(frozen=True, slots=True)
class TiledGrid:
    resolution_m: float
    tile_cells: int = 64
    tiles: Mapping[TileKey, NDArray[np.float32]] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def tile_m(self) -> float:
        return self.tile_cells * self.resolution_m

    def tile_range(self, x0_m: float, y0_m: float, x1_m: float, y1_m: float) -> tuple[int, int, int, int]:
        """Tile rows [r0, r1) and columns [c0, c1) covering a world box."""
        t = self.tile_m
        return (math.floor(y0_m / t), math.floor(y1_m / t) + 1, math.floor(x0_m / t), math.floor(x1_m / t) + 1)

    def patch(self, x0_m: float, y0_m: float, x1_m: float, y1_m: float) -> GridMap:
        """A dense copy of the map over the tiles covering a box (unknown tiles read 0 log-odds)."""
        r0, r1, c0, c1 = self.tile_range(x0_m, y0_m, x1_m, y1_m)
        n = self.tile_cells
        dense = np.zeros(((r1 - r0) * n, (c1 - c0) * n), dtype=np.float32)
        for (tr, tc), tile in self.tiles.items():
            if r0 <= tr < r1 and c0 <= tc < c1:
                dense[(tr - r0) * n:(tr - r0 + 1) * n, (tc - c0) * n:(tc - c0 + 1) * n] = tile
        return GridMap(frozen_array(dense), self.resolution_m, c0 * self.tile_m, r0 * self.tile_m)

    def with_patch(self, patch: GridMap) -> TiledGrid:
        """This map with a patch (from `patch`, then updated) written back; unchanged tiles stay shared."""
        n = self.tile_cells
        r0 = round(patch.origin_y_m / self.tile_m)
        c0 = round(patch.origin_x_m / self.tile_m)
        rows, cols = patch.shape
        tiles = dict(self.tiles)
        values = np.asarray(patch.logodds)
        for i in range(rows // n):
            for j in range(cols // n):
                block = values[i * n:(i + 1) * n, j * n:(j + 1) * n]
                key = (r0 + i, c0 + j)
                old = tiles.get(key)
                if old is None and not block.any():
                    continue
                if old is not None and np.array_equal(old, block):
                    continue
                tiles[key] = frozen_array(block.copy())
        return TiledGrid(self.resolution_m, self.tile_cells, MappingProxyType(tiles))

    def to_grid(self) -> GridMap | None:
        """The whole map as one dense grid (for drawing and export); None while empty."""
        if not self.tiles:
            return None
        rows = [k[0] for k in self.tiles]
        cols = [k[1] for k in self.tiles]
        t = self.tile_m
        # A point just inside the last tile's far edge, so the range covers it and no more.
        return self.patch(min(cols) * t, min(rows) * t, (max(cols) + 1) * t - 1e-9, (max(rows) + 1) * t - 1e-9)

    def shares_tiles_with(self, other: TiledGrid) -> int:
        """How many tiles this map holds by reference in common with another (memory sharing)."""
        return sum(1 for k, v in self.tiles.items() if other.tiles.get(k) is v)
