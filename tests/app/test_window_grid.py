"""The occupancy grid and line landmarks in the map, the fitted lines in the slice, their pure helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.window import geometry
from app.window.grid_layer import REFRESH_S, GridLayer, grid_index, grid_palette
from app.window.main_window import MainWindow
from app.window.status import landmark_count
from core.grid import GridMap
from core.records import LineLandmark, frozen_array
from drivers.sim.drive_script import load_drive


def _points(curve) -> int:  # type: ignore[no-untyped-def]
    x, _ = curve.getData()
    return 0 if x is None else int(np.isfinite(x).sum())


def test_grid_image_appears_after_driving_in_world_metres(qtbot, window: MainWindow) -> None:
    window.session.send_autopilot(load_drive("loop", "lab"))
    qtbot.waitUntil(lambda: window.model.latest is not None and window.model.latest.sim_time_s > 2.0,
                    timeout=20_000)
    qtbot.waitUntil(lambda: window.map.grid.refreshes > 0, timeout=5_000)
    grid = window.map.grid._drawn
    assert grid is not None
    shown = window.map.grid.image.image
    assert shown is not None and shown.shape == grid.shape
    assert (shown < 100).sum() > 50 and (shown > 160).sum() > 10  # free floor and occupied walls seen
    rows, cols = grid.shape
    rect = window.map.grid.image.mapRectToParent(window.map.grid.image.boundingRect())
    assert rect.left() == pytest.approx(grid.origin_x_m)
    assert rect.top() == pytest.approx(grid.origin_y_m)  # row 0 is the lowest y: no flip
    assert rect.width() == pytest.approx(cols * grid.resolution_m)
    assert rect.height() == pytest.approx(rows * grid.resolution_m)


def test_line_segments_appear_in_the_featureless_room(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(world="featureless-room")
    window.session.send_autopilot(load_drive("loop", "featureless-room"))
    qtbot.waitUntil(lambda: window.model.latest is not None and len(window.model.latest.result.line_landmarks) >= 2,
                    timeout=20_000)
    with qtbot.waitSignal(window.redrawn, timeout=2_000):
        pass
    assert _points(window.map.line_segments) >= 4  # two ends per line
    assert _points(window.map.line_bands) > 0
    assert "line" in window.status.landmarks.text()
    qtbot.waitUntil(lambda: _points(window.slice_plot.lines) >= 2, timeout=5_000)


def test_opacity_slider_and_view_toggle_drive_the_grid_item(qtbot, make_window) -> None:  # type: ignore[no-untyped-def]
    window = make_window(connect=False)
    window.map.grid_opacity.setValue(30)
    assert window.map.grid.image.opacity() == pytest.approx(0.3)
    window.map.grid_opacity.setValue(100)
    assert window.map.grid.image.opacity() == pytest.approx(1.0)
    window.actions_by_name["grid"].trigger()
    assert not window.map.show_grid.isChecked() and not window.map.grid.image.isVisible()
    assert not window.map.grid_opacity.isEnabled()
    window.actions_by_name["grid"].trigger()
    assert window.map.grid.image.isVisible()


def _grid(value: float) -> GridMap:
    return GridMap(frozen_array(np.full((4, 6), value, dtype=np.float32)), 0.1, -0.3, -0.2)


def test_grid_layer_refreshes_only_new_grids_and_at_most_a_few_times_a_second(qtbot) -> None:  # type: ignore[no-untyped-def]
    import pyqtgraph as pg

    widget = pg.PlotWidget()
    qtbot.addWidget(widget)
    now = [10.0]
    layer = GridLayer(widget.getPlotItem(), clock=lambda: now[0])
    first, second = _grid(1.0), _grid(2.0)
    assert layer.draw(first)
    assert not layer.draw(first)  # the same grid again
    now[0] += 0.5 * REFRESH_S
    assert not layer.draw(second)  # too soon
    now[0] += REFRESH_S
    assert layer.draw(second) and layer.refreshes == 2


def test_grid_palette_unknown_free_occupied() -> None:
    index = grid_index(np.array([[0.0, -6.0, 6.0, 0.01]], dtype=np.float32))
    assert index.tolist() == [[127, 0, 255, 127]]
    lut = grid_palette()
    assert lut[0, :3].mean() > 200 and lut[255, :3].mean() < 40  # free white-ish, occupied dark
    assert lut[127, 3] < lut[0, 3]  # unknown is quieter than anything seen


def _line(var_rho: float = 0.01, cov: float = 0.0, var_alpha: float = 0.0) -> LineLandmark:
    # The wall x = 2 (alpha 0, rho 2), seen from y = -1 to y = 1.
    return LineLandmark(7, 2.0, 0.0, var_rho, cov, var_alpha, 12, 2.0, -1.0, 2.0, 1.0)


def test_line_segment_is_the_seen_extent_on_the_current_line() -> None:
    moved = LineLandmark(7, 2.1, 0.0, 0.01, 0.0, 0.0, 12, 2.0, -1.0, 2.0, 1.0)  # the estimate moved 10 cm
    x, y = geometry.line_segments([moved])
    assert x[:2] == pytest.approx([2.1, 2.1]) and y[:2] == pytest.approx([-1.0, 1.0])
    assert math.isnan(x[2])


def test_line_band_width_follows_the_rho_alpha_covariance() -> None:
    x, y = geometry.line_bands([_line(var_rho=0.01)])
    finite = np.isfinite(x)
    assert x[finite].min() == pytest.approx(1.8) and x[finite].max() == pytest.approx(2.2)  # +-2 sigma, sigma 0.1
    # Angle uncertainty widens the band away from the foot of the normal (y = 0 here).
    sigma = geometry.line_sigma_m(_line(var_rho=0.0001, var_alpha=0.01), np.array([0.0, 1.0]))
    assert sigma == pytest.approx([0.01, math.sqrt(0.0101)])


def test_status_counts_lines() -> None:
    assert landmark_count(23, 4) == "landmarks 23 + 4 lines"
    assert landmark_count(0, 1) == "landmarks 0 + 1 line"


def test_redrawer_draws_one_view_per_tick_and_only_new_frames(qtbot) -> None:  # type: ignore[no-untyped-def]
    from app.window.model import SessionModel
    from app.window.redraw import Redrawer

    model = SessionModel()
    drawn: list[str] = []
    redrawer = Redrawer(model, {name: (lambda n=name: drawn.append(n)) for name in ("depth", "slice", "map")})
    redrawer.stop()  # ticked by hand
    redrawer._tick()
    assert drawn == []  # nothing to draw yet
    model.latest, model.version = object(), 1  # type: ignore[assignment]
    for _ in range(5):
        redrawer._tick()
    assert drawn == ["depth", "slice", "map"] and redrawer.redraws == 1  # each view once per frame
    model.version = 2
    redrawer.draw_all()
    assert drawn[3:] == ["depth", "slice", "map"]
