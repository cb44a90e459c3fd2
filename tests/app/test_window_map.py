"""The map after driving: landmarks, rings, ellipses, gates and trajectories are drawn."""

from __future__ import annotations

import numpy as np

from app.window.main_window import MainWindow
from drivers.sim.drive_script import load_drive


def _points(curve) -> int:  # type: ignore[no-untyped-def]
    x, _ = curve.getData()
    return 0 if x is None else int(np.isfinite(x).sum())


def test_landmarks_and_ellipses_appear_after_driving(qtbot, window: MainWindow) -> None:
    window.session.send_autopilot(load_drive("loop"))
    qtbot.waitUntil(lambda: window.model.latest is not None and len(window.model.latest.result.landmarks) >= 3
                    and window.model.latest.sim_time_s > 4.0, timeout=20_000)
    with qtbot.waitSignal(window.redrawn, timeout=2_000):
        pass
    latest = window.model.latest
    assert latest is not None
    shown = window.map.landmarks.getData()[0]
    assert shown is not None and len(shown) == len(latest.result.landmarks)
    assert _points(window.map.lm_ellipses) > 0
    assert _points(window.map.rings) > 0
    assert _points(window.map.robot_ellipse) > 0
    assert _points(window.map.slam) > 10 and _points(window.map.odom) > 10 and _points(window.map.truth) > 10
    assert _points(window.map.walls) > 0


def test_depth_and_slice_views_are_drawn(qtbot, window: MainWindow) -> None:
    with qtbot.waitSignal(window.redrawn, timeout=2_000):
        pass
    image = window.depth_view.image.image
    assert image is not None and image.shape == (240, 320)  # drawn at half resolution
    rect = window.depth_view.image.mapRectToParent(window.depth_view.image.boundingRect())
    assert (round(rect.width()), round(rect.height())) == (640, 480)  # in full-resolution pixels
    assert window.depth_view.slice_line.value() == window.params.params.depth.slice_row
    assert _points(window.slice_plot.points) > 0
